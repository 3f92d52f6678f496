"""The point driver, the fit and the roller mill from Python: the same Rust code as the
command line (`breakage point`, `breakage fit`, `breakage mill`), run with the GIL released,
writing the same files; the results come back as a `Run`."""

from __future__ import annotations

import json
import math
import os
import pathlib
import tempfile
from dataclasses import dataclass, field
from typing import Any, Mapping, Optional, Sequence, Union

import numpy as np

from . import _native

SceneLike = Union[None, str, os.PathLike, Mapping[str, Any]]


@dataclass
class Run:
    """What a run wrote and returns: its directory, the text report, `summary.json` as a
    dict, and the time series (`mill.csv`, `point.csv`) as a dict of numpy arrays by column
    name, or a pandas DataFrame where pandas is installed (`series`)."""

    dir: pathlib.Path
    report: str
    summary: dict
    columns: dict = field(default_factory=dict)

    @property
    def series(self):
        try:
            import pandas as pd
        except ImportError:
            return self.columns
        return pd.DataFrame(self.columns)

    def __repr__(self) -> str:
        return f"Run(dir={str(self.dir)!r}, summary keys {sorted(self.summary)[:6]}...)"


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        f = float(v)
        if not math.isfinite(f):
            raise ValueError(f"scene value {f} is not finite")
        return repr(f)
    if isinstance(v, str):
        return json.dumps(v)  # a TOML basic string is a JSON string
    if isinstance(v, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} {v!r} into a scene")


def to_toml(scene: Mapping[str, Any], _prefix: str = "") -> str:
    """A scene dict as TOML: plain keys first, then tables (dicts) and arrays of tables
    (lists of dicts, as the point driver's `[[stage]]`)."""
    lines, tables = [], []
    for k, v in scene.items():
        if isinstance(v, Mapping):
            tables.append((k, v, False))
        elif isinstance(v, (list, tuple)) and v and all(isinstance(x, Mapping) for x in v):
            tables.append((k, v, True))
        else:
            lines.append(f"{k} = {_toml_value(v)}")
    out = "\n".join(lines) + ("\n" if lines else "")
    for k, v, many in tables:
        name = f"{_prefix}{k}"
        for t in v if many else [v]:
            out += f"\n[[{name}]]\n" if many else f"\n[{name}]\n"
            out += to_toml(t, name + ".")
    return out


def _scene_text(scene: SceneLike) -> Optional[str]:
    if scene is None:
        return None
    if isinstance(scene, Mapping):
        return to_toml(scene)
    return pathlib.Path(scene).read_text()


def _overrides(overrides) -> list:
    if overrides is None:
        return []
    if isinstance(overrides, Mapping):
        items = overrides.items()
    else:
        items = (s.split("=", 1) for s in overrides)
    out = []
    for k, v in items:
        out.append((str(k), v if isinstance(v, str) else _toml_value(v)))
    return out


def _out_dir(out, name: str) -> pathlib.Path:
    if out is None:
        return pathlib.Path(tempfile.mkdtemp(prefix=f"breakage-{name}-"))
    return pathlib.Path(out)


def read_csv(path: os.PathLike) -> dict:
    """A CSV the drivers write (a header row, `#` comment lines) as numpy arrays by column."""
    with open(path) as f:
        rows = [line.rstrip("\n") for line in f if line.strip() and not line.startswith("#")]
    names = [n.strip() for n in rows[0].split(",")]
    while names and names[-1] == "":
        names.pop()
    data = np.array(
        [[float(x) if x.strip() else math.nan for x in r.split(",")[: len(names)]] for r in rows[1:]],
        dtype=float,
    ).reshape(-1, len(names))
    return {n: data[:, j] for j, n in enumerate(names)}


def mill(
    scene: SceneLike = None,
    set: Union[None, Mapping[str, Any], Sequence[str]] = None,  # noqa: A002 (the CLI's name)
    out: Optional[os.PathLike] = None,
    plots: bool = False,
) -> Run:
    """Runs a roller-mill scene as `breakage mill` does: `scene` a TOML file, a dict of the
    scene's tables, or None for the built-in default; `set` overrides as `--set` takes them
    (`{"mill.gap": 0.8e-3}` or `["mill.gap=0.8e-3"]`); `out` the output directory (default: a
    new temporary one); `plots` the SVG pictures. The GIL is released during the run."""
    d = _out_dir(out, "mill")
    report = _native.run_mill(str(d), _scene_text(scene), _overrides(set), plots)
    summary = json.loads((d / "summary.json").read_text())
    return Run(d, report, summary, read_csv(d / "mill.csv"))


def point(scene: SceneLike = None, out: Optional[os.PathLike] = None, plots: bool = False) -> Run:
    """Runs a material-point scene as `breakage point` does (`scene` a TOML file, a dict, or
    None for the built-in default; `out` the output directory, default a new temporary one;
    `plots` the SVG pictures), with the GIL released."""
    d = _out_dir(out, "point")
    report = _native.run_point(str(d), _scene_text(scene), plots)
    summary = json.loads((d / "summary.json").read_text())
    return Run(d, report, summary, read_csv(d / "point.csv"))


def fit(config: Union[str, os.PathLike, Mapping[str, Any]], out: Optional[os.PathLike] = None,
        base: Optional[os.PathLike] = None) -> Run:
    """Calibrates the material as `breakage fit` does: `config` a fit TOML file or a dict
    (its data files relative to `base`, default the file's folder or the working
    directory). `summary` holds the parameters with their standard errors and the PROPS."""
    if isinstance(config, Mapping):
        text, where = to_toml(config), pathlib.Path(base or ".")
    else:
        p = pathlib.Path(config)
        text, where = p.read_text(), pathlib.Path(base or p.parent)
    d = _out_dir(out, "fit")
    report = _native.run_fit(text, str(where), str(d))
    summary = json.loads((d / "summary.json").read_text())
    return Run(d, report, summary)


def default_scene(which: str = "mill") -> str:
    """The built-in default scene's TOML text (`"mill"` or `"point"`), as `--print-default`."""
    return _native.default_scene(which)

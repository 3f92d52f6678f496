"""The point driver, the fit and the mill from Python against the command line on the same
scene: the same `summary.json` figures (all but the wall times) and the same CSV, byte for
byte. The command line is $BREAKAGE_BIN, or target/release/breakage of the repository."""

import json
import os
import pathlib
import subprocess

import numpy as np
import pytest

import breakage
from conftest import ticks_during

ROOT = pathlib.Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
# A short mill run: the start-up's first 0.3 ms, one thread.
SHORT = {"run.end_time": 3e-4, "solver.threads": 1}


@pytest.fixture(scope="module")
def cli():
    path = os.environ.get("BREAKAGE_BIN", str(ROOT / "target" / "release" / "breakage"))
    if not os.path.exists(path):
        pytest.fail(f"{path} is missing: run `cargo build --release` first")
    return path


def without_wall_times(summary):
    """summary.json with the wall-clock figures removed (they differ from run to run)."""
    drop = {"wall_s", "element_updates_per_s"}
    if isinstance(summary, dict):
        return {k: without_wall_times(v) for k, v in summary.items() if k not in drop}
    if isinstance(summary, list):
        return [without_wall_times(v) for v in summary]
    return summary


def test_the_mill_from_python_is_the_command_line(cli, tmp_path):
    sets = [f"{k}={v}" for k, v in SHORT.items()]
    args = [cli, "mill", "--no-plots", "--out", str(tmp_path / "cli")]
    for s in sets:
        args += ["--set", s]
    subprocess.run(args, check=True, capture_output=True)
    r = breakage.mill(set=SHORT, out=tmp_path / "py")
    cli_summary = json.loads((tmp_path / "cli" / "summary.json").read_text())
    assert without_wall_times(r.summary) == without_wall_times(cli_summary)
    assert (tmp_path / "py" / "mill.csv").read_bytes() == (tmp_path / "cli" / "mill.csv").read_bytes()
    # The series are the CSV's columns; the run reached its end time.
    assert r.columns["time_s"][-1] == pytest.approx(SHORT["run.end_time"], rel=0.05)
    assert r.summary["moment_work_j_per_m"] > 0
    # The overrides as --set strings give the same run.
    again = breakage.mill(set=sets, out=tmp_path / "py2")
    assert without_wall_times(again.summary) == without_wall_times(r.summary)


def test_the_point_driver_from_python_is_the_command_line(cli, tmp_path):
    scene = EXAMPLES / "point_triaxial_drained.toml"
    subprocess.run([cli, "point", str(scene), "--no-plots", "--out", str(tmp_path / "cli")],
                   check=True, capture_output=True)
    r = breakage.point(scene, out=tmp_path / "py")
    cli_summary = json.loads((tmp_path / "cli" / "summary.json").read_text())
    assert without_wall_times(r.summary) == without_wall_times(cli_summary)
    assert (tmp_path / "py" / "point.csv").read_bytes() == (tmp_path / "cli" / "point.csv").read_bytes()
    assert r.summary["end"]["B"] > 0 and len(r.columns["B"]) == r.summary["rows"]


def test_a_scene_dict_is_its_toml(tmp_path):
    """The built-in oedometric scene written as a dict runs as the built-in default."""
    scene = {
        "title": "oedometric compression",
        "convention": "abaqus",
        "material": {"K": 3.0e8, "G": 2.0e8, "Ec": 3.0e5, "M": 1.3, "omega": 70.0},
        "gsd": {"sieve_sizes": [0.6e-3, 1.18e-3], "passing": [0.0, 1.0], "d_min": 1.0e-6,
                "d_max": 1.18e-3, "fractal_dimension": 3.0, "solid_density": 2650.0},
        "stage": [
            {"name": "loading", "preset": "oedometric", "axial_strain": 0.20, "increments": 200},
            {"name": "unloading", "preset": "oedometric", "axial_strain": -0.01,
             "increments": 20},
        ],
    }
    builtin = breakage.point(out=tmp_path / "default")
    from_dict = breakage.point(scene, out=tmp_path / "dict")
    assert "[[stage]]" in breakage.to_toml(scene)
    assert without_wall_times(from_dict.summary) == without_wall_times(builtin.summary)


def test_the_fit_from_python_is_the_command_line(cli, tmp_path):
    config = EXAMPLES / "fit" / "quartz_sand_synthetic.toml"
    subprocess.run([cli, "fit", str(config), "--out", str(tmp_path / "cli")],
                   check=True, capture_output=True)
    r = breakage.fit(config, out=tmp_path / "py")
    cli_summary = json.loads((tmp_path / "cli" / "summary.json").read_text())
    assert r.summary == cli_summary
    assert (tmp_path / "py" / "props.inp").read_text() == (tmp_path / "cli" / "props.inp").read_text()
    assert set(r.summary["parameters"]) and len(r.summary["props"]) >= 6


def test_bad_scenes_raise():
    with pytest.raises(ValueError, match="mill.gap"):
        breakage.mill(set={"mill.gap": -1.0})
    with pytest.raises(ValueError):
        breakage.mill(set=["no.such.key=1"])
    with pytest.raises(ValueError, match="no built-in scene"):
        breakage.default_scene("kiln")
    assert "[mill]" in breakage.default_scene("mill")


def test_the_gil_is_released_during_a_mill_run(tmp_path):
    r, seconds, during = ticks_during(lambda: breakage.mill(set=SHORT, out=tmp_path))
    # The other thread ticks through the run (every 2 ms when it is free).
    assert seconds > 0.5 and len(during) > 0.3 * seconds / 0.002, (len(during), seconds)
    assert r.summary["steps"] > 0
    assert isinstance(r.columns["moment_N_m_per_m"], np.ndarray)

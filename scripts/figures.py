#!/usr/bin/env python3
"""The figures several pages quote, from the runs' own summary.json: docs/figures.json.

    cargo run --release --bin breakage -- mill --out out/figures/default
    cargo run --release --bin breakage -- mill --set solver.element=reduced \
        --set mesh.across=6 --set mesh.along=48 --out out/figures/coarse
    cargo run --release --bin breakage -- mill --set mill.frame=window --out out/figures/window
    scripts/figures.py out/figures            # writes docs/figures.json

A page quotes a figure as <!--fig:KEY-->VALUE, KEY a dotted path into docs/figures.json
(runs.default.wall_s, derived.coarse_error_percent.max, ...); tests/docs.rs fails when
a page's VALUE is not the file's, rounded as the page writes it. Run the three scenes with
nothing else on the machine: their wall times are figures too.
"""

import argparse
import datetime
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from pairs import commit, machine  # noqa: E402  (the same machine and commit lines as the pair tables)

# The eight steady figures (summary.json's sampling_error, over the steady stretch), with the
# whole run's where a run has no steady stretch, in the units the pages write them.
COMPARED = [
    # name, sampling_error's figure, whole-run path, factor
    ("specific_energy_kwh_per_t", "specific_energy", ("headline", "specific_energy_kwh_per_t"), 1 / 3600.0),
    ("new_surface_per_work_cm2_per_j", "new_surface_per_work", ("headline", "new_surface_per_work_m2_per_j"), 1e4),
    ("product_b", "product_b", ("headline", "product_b"), 1.0),
    ("d50_um", "d50", ("headline", "d50_m"), 1e6),
    ("d80_um", "d80", ("headline", "d80_m"), 1e6),
    ("moment_n_m_per_m", "moment", ("mean_moment_n_m_per_m",), 1.0),
    ("separating_force_kn_per_m", "separating_force", ("mean_separating_force_n_per_m",), 1e-3),
    ("throughput_kg_per_s_per_m", "throughput", ("throughput_kg_per_s_per_m",), 1.0),
]


def value(summary, path):
    v = summary
    for p in path:
        v = v[p]
    return v


def run_figures(summary):
    out = {
        "wall_s": summary["wall_s"],
        "wall_min": summary["wall_s"] / 60.0,
        "time_s": summary["time_s"],
        "steps": summary["steps"],
        "element_updates": summary["element_updates"],
        "balance_error": summary["balance_error"],
        "steady": bool(summary["headline"]["steady"]),
    }
    steady = {e["figure"]: e["value"] for e in summary.get("sampling_error", [])}
    for name, figure, path, factor in COMPARED:
        if figure in steady:
            v = steady[figure]
            # The steady energy is in J/kg; the whole run's headline already in kWh/t.
        else:
            v = value(summary, path)
            if name == "specific_energy_kwh_per_t":
                factor = 1.0
        out[name] = v * factor
    return out


def percent_off(run, reference):
    """Each compared figure's distance from the reference's (%), and the least and most."""
    offs = {
        name: 100.0 * abs(run[name] / reference[name] - 1.0)
        for name, *_ in COMPARED
        if reference[name]
    }
    return {"min": min(offs.values()), "max": max(offs.values()), **offs}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", help="directory holding default/, coarse/ and window/ run directories")
    ap.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "..", "docs", "figures.json"))
    a = ap.parse_args()
    runs = {}
    for name in ("default", "coarse", "window"):
        p = os.path.join(a.runs, name, "summary.json")
        try:
            with open(p) as f:
                runs[name] = run_figures(json.load(f))
        except (OSError, KeyError, ValueError) as e:
            sys.exit(f"figures.py: {p}: {e}")
    d = runs["default"]
    derived = {
        "coarse_error_percent": percent_off(runs["coarse"], d),
        "window_error_percent": percent_off(runs["window"], d),
        "default_over_window_wall": d["wall_s"] / runs["window"]["wall_s"],
        "default_over_coarse_wall": d["wall_s"] / runs["coarse"]["wall_s"],
    }
    doc = {
        "about": "The figures several pages quote, from the runs' summary.json by "
        "scripts/figures.py; do not edit (a page quotes one as <!--fig:KEY-->VALUE, "
        "checked by tests/docs.rs).",
        "date": datetime.date.today().isoformat(),
        "commit": commit(),
        "machine": machine(),
        "runs": runs,
        "derived": derived,
    }
    with open(a.out, "w") as f:
        json.dump(doc, f, indent=2, sort_keys=False)
        f.write("\n")
    print(f"wrote {os.path.normpath(a.out)}")


if __name__ == "__main__":
    main()

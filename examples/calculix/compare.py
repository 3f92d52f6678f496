#!/usr/bin/env python3
"""Compares a CalculiX oedometer run of the breakage UMAT with the point driver's run of the
same path.

Usage: compare.py CCX.dat POINT.csv AXIS [TOLERANCE]
  AXIS is the compressed direction in the deck: z (C3D8) or y (CPE4).

Every time CalculiX printed (*EL PRINT S, SDV) is compared with the point driver's row at
that time: the axial and lateral stresses, relative to the largest stress, and the state
variables B (absolute) and DB, DV, DQ (relative to the largest). Prints the worst
differences and exits non-zero if one exceeds TOLERANCE (default 1e-6: CalculiX prints seven
significant digits, so that is what the comparison can resolve).
"""
import csv
import sys


def blocks(path):
    """{time: (stresses, state)} averaged over the integration points."""
    out, kind, time = {}, None, None
    for line in open(path):
        words = line.split()
        if line.strip().startswith("stresses"):
            kind, time = "S", float(words[-1])
            continue
        if line.strip().startswith("internal state variables"):
            kind, time = "SDV", float(words[-1])
            continue
        if kind and len(words) > 2 and words[0].isdigit():
            values = [float(v) for v in words[2:]]
            rec = out.setdefault(time, {}).setdefault(kind, [])
            rec.append(values)
        elif words and not words[0].isdigit():
            kind = None
    mean = lambda rows: [sum(c) / len(c) for c in zip(*rows)]
    return {t: (mean(v["S"]), mean(v["SDV"])) for t, v in out.items() if "S" in v and "SDV" in v}


def main():
    dat, point, axis = sys.argv[1], sys.argv[2], sys.argv[3]
    tol = float(sys.argv[4]) if len(sys.argv) > 4 else 1e-6
    axial = {"x": 0, "y": 1, "z": 2}[axis]
    lateral = [i for i in range(3) if i != axial]
    rows = {round(float(r["time_s"]), 9): r for r in csv.DictReader(open(point))}
    ccx = blocks(dat)
    if not ccx:
        sys.exit(f"compare: no stresses and state variables in {dat}")
    worst = {"stress": 0.0, "B": 0.0, "dissipations": 0.0}
    scale = max(abs(float(r["s11_Pa"])) for r in rows.values())
    diss = ("diss_breakage_J_m3", "diss_compaction_J_m3", "diss_friction_J_m3")
    dscale = max(max(abs(float(r[k])) for k in diss) for r in rows.values())
    for t, (s, sdv) in sorted(ccx.items()):
        r = rows.get(round(t, 9))
        if r is None:
            sys.exit(f"compare: the point driver has no row at t = {t}")
        ds = max(
            abs(s[axial] - float(r["s11_Pa"])),
            abs(s[lateral[0]] - float(r["s22_Pa"])),
            abs(s[lateral[1]] - float(r["s33_Pa"])),
        )
        worst["stress"] = max(worst["stress"], ds / scale)
        worst["B"] = max(worst["B"], abs(sdv[0] - float(r["B"])))
        for k, col in zip((3, 4, 5), diss):
            worst["dissipations"] = max(worst["dissipations"],
                                        abs(sdv[k] - float(r[col])) / dscale)
    last = max(ccx)
    s = ccx[last][0]
    print(f"compare: {len(ccx)} times up to t = {last}; at the end CalculiX sigma_axial = "
          f"{s[axial]:.6e} Pa, B = {ccx[last][1][0]:.6f}")
    for k, v in worst.items():
        print(f"compare: worst {k} difference {v:.2e}")
    bad = {k: v for k, v in worst.items() if not v <= tol}
    if bad:
        sys.exit(f"compare: FAILED, above {tol}: {bad}")
    print(f"compare: OK (all within {tol})")


if __name__ == "__main__":
    main()

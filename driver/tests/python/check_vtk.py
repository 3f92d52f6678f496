#!/usr/bin/env python3
"""Checks a `breakage mill --vtk` output directory with VTK's own readers (the `vtk` package
from PyPI) and with meshio, against the run's summary.json.

Usage: check_vtk.py OUT_DIR   (OUT_DIR holds summary.json and vtk/mill.pvd)

Exits non-zero with a message on the first failed check; prints what it checked otherwise.
"""
import json
import math
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import meshio
from vtkmodules.vtkCommonCore import vtkCommand, vtkObject
from vtkmodules.vtkIOXML import vtkXMLPolyDataReader, vtkXMLUnstructuredGridReader
from vtkmodules.util.numpy_support import vtk_to_numpy


def fail(msg):
    print(f"check_vtk: FAILED: {msg}")
    sys.exit(1)


class Errors:
    """Collects the errors and warnings a VTK reader reports (it does not raise)."""

    def __init__(self):
        self.messages = []

    def __call__(self, obj, event):
        self.messages.append(f"{event} from {obj.GetClassName()}")


def read(reader_class, path):
    vtkObject.GlobalWarningDisplayOff()
    r = reader_class()
    errors = Errors()
    r.AddObserver(vtkCommand.ErrorEvent, errors)
    r.AddObserver(vtkCommand.WarningEvent, errors)
    r.SetFileName(str(path))
    r.Update()
    if errors.messages:
        fail(f"{path}: the VTK reader reported {errors.messages}")
    return r.GetOutput()


def main():
    out = Path(sys.argv[1])
    summary = json.loads((out / "summary.json").read_text())
    pvd = out / "vtk" / "mill.pvd"
    root = ET.parse(pvd).getroot()
    if root.get("type") != "Collection":
        fail(f"{pvd} is not a VTK collection")
    parts = {}
    for ds in root.iter("DataSet"):
        parts.setdefault(ds.get("part"), []).append((float(ds.get("timestep")), ds.get("file")))
    if sorted(parts) != ["0", "1", "2"]:
        fail(f"{pvd}: parts {sorted(parts)}, expected 0 (sand), 1 (roller), 2 (wall)")
    times = [t for t, _ in parts["0"]]
    if any(b <= a for a, b in zip(times, times[1:])):
        fail("frame times are not increasing")
    if abs(times[-1] - summary["time_s"]) > 1e-12 * summary["time_s"]:
        fail(f"last frame at {times[-1]} s, the run ended at {summary['time_s']} s")

    for t, f in parts["1"] + parts["2"]:
        poly = read(vtkXMLPolyDataReader, pvd.parent / f)
        if poly.GetNumberOfLines() < 1:
            fail(f"{f}: no lines")

    cells = None
    for t, f in parts["0"]:
        grid = read(vtkXMLUnstructuredGridReader, pvd.parent / f)
        n = grid.GetNumberOfCells()
        if cells is not None and n != cells:
            fail(f"{f}: {n} cells, the first frame had {cells}")
        cells = n
        if any(grid.GetCellType(i) != 9 for i in range(n)):  # VTK_QUAD
            fail(f"{f}: not all cells are quadrilaterals")
        for name in ["velocity", "contact_force"]:
            a = grid.GetPointData().GetArray(name)
            if a is None or a.GetNumberOfComponents() != 3:
                fail(f"{f}: point field {name} missing or not a vector")
    last = pvd.parent / parts["0"][-1][1]

    # The last frame, read by meshio (an independent reader), against summary.json.
    m = meshio.read(last)
    data = {k: v[0] for k, v in m.cell_data.items()}
    for name in ["p", "q", "eps_v", "mass", "passed", "frozen"]:
        if name not in data:
            fail(f"{last}: cell field {name} missing")
    for name, values in data.items():
        if not all(math.isfinite(v) for v in values):
            fail(f"{last}: cell field {name} is not finite")
    # VTK and meshio read the same numbers.
    grid = read(vtkXMLUnstructuredGridReader, last)
    for name, values in data.items():
        v = vtk_to_numpy(grid.GetCellData().GetArray(name))
        if list(v) != list(values):
            fail(f"{last}: {name} differs between the VTK reader and meshio")

    mass = data["mass"].sum()
    checked = [f"{len(times)} frames", f"{cells} cells"]
    if summary.get("rows_born", 0) == 0:
        if abs(mass - summary["initial_mass_kg_per_m"]) > 1e-9 * mass:
            fail(f"cell masses add up to {mass} kg/m, summary.json says "
                 f"{summary['initial_mass_kg_per_m']}")
        checked.append(f"mass {mass:.6g} kg/m")
        if "B" in data and "product_b" in summary:
            passed = data["passed"] > 0.5
            b = (data["B"][passed] * data["mass"][passed]).sum() / data["mass"][passed].sum()
            if abs(b - summary["product_b"]) > 1e-9:
                fail(f"mass-weighted B of the passed cells {b}, summary.json product_b "
                     f"{summary['product_b']}")
            checked.append(f"product B {b:.6f}")
    print("check_vtk: OK (" + ", ".join(checked) + ")")


if __name__ == "__main__":
    main()

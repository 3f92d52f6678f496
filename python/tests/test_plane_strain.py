"""The point driver's plane-strain presets (`biaxial`, then `plane_strain`) against the FE
solution of the same homogeneous sample: one bilinear quad in scikit-fem, Newton on the
material's consistent tangent (examples/python/skfem_breakage.py's `plane_strain`)."""

import importlib.util
import pathlib

import numpy as np

EXAMPLE = pathlib.Path(__file__).parents[2] / "examples" / "python" / "skfem_breakage.py"


def example():
    spec = importlib.util.spec_from_file_location("skfem_breakage", EXAMPLE)
    m = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(m)
    return m


def test_the_plane_strain_presets_are_the_one_element_fe_solution(tmp_path):
    m = example()
    rel = m.plane_strain(tmp_path)
    # Both solve the same equations (the stress-controlled components by Newton on the
    # same tangent): they agree to the solvers' tolerances.
    assert rel < 1e-9, rel
    cols = m.breakage.read_csv(tmp_path / "plane_strain_point" / "point.csv")
    n1, n2 = m.PLANE_STRAIN_N
    assert len(cols["s11_Pa"]) == n1 + n2 + 1
    # Plane strain throughout; the lateral stress held at P while the sample crushes.
    assert np.abs(cols["e33"]).max() == 0.0
    p = m.PLANE_STRAIN_P
    assert np.allclose(cols["s22_Pa"][n1:], -p, rtol=1e-8)
    assert np.allclose(cols["s11_Pa"][n1], -p, rtol=1e-8)
    assert abs(cols["e11"][-1] - cols["e11"][n1] + m.PLANE_STRAIN_E) < 1e-12
    assert cols["B"][-1] > 0.1

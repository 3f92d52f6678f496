"""The Python material against the Rust library's C API (the real exported symbols of
libbreakage.so, through ctypes): the same code runs, so the results must be the same bit
for bit, and bad input must be refused with the same messages.

The library is found at $BREAKAGE_LIB, or at target/release/libbreakage.so of the repository
(`cargo build --release` builds it).
"""

import ctypes
import os
import pathlib
import re
import numpy as np

import pytest

import breakage
from conftest import ticks_during

SAND = dict(K=3.0e8, G=2.0e8, Ec=3.0e5, M=1.3, omega=70.0, theta=0.871)
SAND_PROPS = [3.0e8, 2.0e8, 3.0e5, 1.3, 70.0, 0.871]
ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def lib():
    path = os.environ.get("BREAKAGE_LIB", str(ROOT / "target" / "release" / "libbreakage.so"))
    if not os.path.exists(path):
        pytest.fail(f"{path} is missing: run `cargo build --release` first")
    so = ctypes.CDLL(path)
    dp = ctypes.POINTER(ctypes.c_double)
    so.breakage_integrate.restype = ctypes.c_int
    so.breakage_integrate.argtypes = [
        dp, ctypes.c_int, ctypes.c_int, ctypes.c_int, dp, dp, ctypes.c_int, dp, dp, dp, dp,
        ctypes.c_char_p, ctypes.c_size_t,
    ]
    so.breakage_integrate_nonlocal.restype = ctypes.c_int
    so.breakage_integrate_nonlocal.argtypes = [
        dp, ctypes.c_int, ctypes.c_int, ctypes.c_int, dp, dp, ctypes.c_int, dp,
        ctypes.c_double, dp, dp, dp, ctypes.c_char_p, ctypes.c_size_t,
    ]
    return so


def c_integrate(lib, props, stress, statev, dstrain, average=None):
    """One point through breakage_integrate(_nonlocal): (status, stress, statev, ddsdde
    (column-major), free energy, dissipation, message)."""
    arr = lambda v: (ctypes.c_double * len(v))(*v)  # noqa: E731
    ntens = len(dstrain)
    ndi, nshr = {6: (3, 3), 4: (3, 1), 3: (2, 1)}[ntens]
    p, s, v, d = arr(props), arr(stress), arr(statev), arr(dstrain)
    t = (ctypes.c_double * (ntens * ntens))()
    psi, diss = ctypes.c_double(0.0), ctypes.c_double(0.0)
    msg = ctypes.create_string_buffer(512)
    args = [p, len(props), ndi, nshr, s, v, len(statev), d]
    if average is None:
        st = lib.breakage_integrate(*args, t, ctypes.byref(psi), ctypes.byref(diss), msg, 512)
    else:
        st = lib.breakage_integrate_nonlocal(
            *args, average, t, ctypes.byref(psi), ctypes.byref(diss), msg, 512
        )
    return st, list(s), list(v), list(t), psi.value, diss.value, msg.value.decode()


def random_path(rng, n, ntens, steps):
    """Compressive strain increments with shear, some large enough to crush in one step."""
    d = rng.normal(0.0, 4e-4, size=(steps, n, ntens))
    d[:, :, :3] -= rng.uniform(0.0, 4e-3, size=(steps, n, 1))
    return d


@pytest.mark.parametrize("ntens", [6, 4])
def test_the_python_integrator_is_the_c_api_bit_for_bit(lib, ntens):
    rng = np.random.default_rng(7)
    n, steps = 16, 12
    sand = breakage.Material(**SAND)
    stress = np.zeros((n, ntens))
    statev = np.zeros((n, sand.nstatv))
    c_state = [(list(stress[k]), list(statev[k])) for k in range(n)]
    crushed = 0
    for d in random_path(rng, n, ntens, steps):
        out = sand.integrate(d, stress, statev)
        for k in range(n):
            st, s, v, t, psi, diss, msg = c_integrate(lib, SAND_PROPS, *c_state[k], list(d[k]))
            assert st == 0 and out["ok"][k], msg
            assert out["stress"][k].tolist() == s
            assert out["statev"][k].tolist() == v
            # tangent[k, i, j] = dstress_i / dstrain_j; DDSDDE is column-major.
            assert out["tangent"][k].T.ravel().tolist() == t
            assert out["free_energy"][k] == psi and out["dissipation"][k] == diss
            assert out["dissipations"][k].sum() == pytest.approx(diss, rel=1e-12)
            c_state[k] = (s, v)
        stress, statev = out["stress"], out["statev"]
        crushed = int((statev[:, 0] > 0).sum())
    assert crushed >= n // 2, f"{crushed} of {n} points crushed on the way"


def test_the_non_local_material_is_the_c_api_bit_for_bit(lib):
    rng = np.random.default_rng(11)
    n = 8
    sand = breakage.Material(**SAND, radius=1e-3, m=1.0)
    assert sand.nonlocal_ and sand.nstatv == 10
    stress, statev = np.zeros((n, 6)), np.zeros((n, 10))
    for d in random_path(rng, n, 6, 8):
        average = statev[:, 9] * rng.uniform(0.5, 2.0, size=n)
        out = sand.integrate(d, stress, statev, average=average)
        for k in range(n):
            st, s, v, *_ = c_integrate(
                lib, list(sand.props), stress[k].tolist(), statev[k].tolist(), list(d[k]),
                average=float(average[k]),
            )
            assert st == 0
            assert out["stress"][k].tolist() == s and out["statev"][k].tolist() == v
        stress, statev = out["stress"], out["statev"]
    assert (statev[:, 0] > 0).all()
    with pytest.raises(ValueError, match="non-local: pass average="):
        sand.integrate(np.zeros((1, 6)))


@pytest.mark.parametrize(
    "change, index",
    [({"K": -1.0}, 0), ({"G": 0.0}, 1), ({"Ec": float("nan")}, 2), ({"M": 0.0}, 3),
     ({"omega": 95.0}, 4), ({"theta": 1.5}, 5), ({"accuracy": 0.5}, 6),
     ({"radius": -1e-3}, 7), ({"radius": 1e-3, "m": 3.0}, 8)],
)
def test_bad_props_raise_in_pythons_words(lib, change, index):
    kw = dict(SAND, **change)
    with pytest.raises(ValueError) as e:
        breakage.Material(**kw)
    name = ("K", "G", "Ec", "M", "omega", "theta", "accuracy", "radius", "m", "field")[index]
    text = str(e.value)
    # The keyword, not the host's PROPS(n), and no element or point a host would fill in.
    assert text.startswith(f"{name} "), text
    assert "PROPS" not in text and "element ?" not in text and "UMAT" not in text, text
    props = [kw[k] for k in ("K", "G", "Ec", "M", "omega", "theta")]
    props += [kw.get("accuracy") or 0.0, kw.get("radius", 0.0), kw.get("m", 1.0), 1.0]
    if "radius" not in change:
        props = props[:7] if "accuracy" in change else props[:6]
    st, *_, msg = c_integrate(
        lib, props, [0.0] * 6, [0.0] * 10, [0.0] * 6, average=0.0 if "radius" in change else None
    )
    # The same check as the C API's, which names PROPS(n): only the words differ.
    assert st != 0
    assert f"PROPS({index + 1})" in msg
    if index < 6:
        valid = re.search(r" must (?:be|satisfy) (.*?)(?: \(|$)", text).group(1)
        assert f"valid is {valid}" in msg, (text, msg)
    else:
        assert text.split("out of range: ", 1)[1] in msg, (text, msg)
    with pytest.raises(ValueError, match=r"^props\[1\] \(G\) = -2e8 Pa must satisfy 0 < G <= 1e12"):
        breakage.Material.from_props([3e8, -2e8, 3e5, 1.3, 70.0, 0.871])
    with pytest.raises(ValueError, match=r"^G = -2e8 Pa must satisfy 0 < G <= 1e12 \(no granular"):
        breakage.Material(**dict(SAND, G=-2e8))
    with pytest.raises(ValueError, match=r"^Ec = -1 J/m\^3 must be > 0$"):
        breakage.Material(**dict(SAND, Ec=-1.0))
    with pytest.raises(ValueError, match="props has 5 values; the material needs at least 6: K, G, Ec, M, omega, theta"):
        breakage.Material.from_props([3e8, 2e8, 3e5, 1.3, 70.0])


def test_bad_state_raises_naming_the_array_and_point_and_nan_increments_fail_per_point():
    sand = breakage.Material(**SAND)
    statev = np.zeros((3, 10))
    statev[2, 0] = 1.2
    with pytest.raises(ValueError, match=r"^statev\[2, 0\] \(B\) = 1.2 must lie in \[0, 1\)"):
        sand.integrate(np.zeros((3, 6)), statev=statev)
    stress = np.zeros((3, 6))
    stress[1, 3] = np.inf
    with pytest.raises(ValueError, match=r"^stress\[1, 3\] = inf is not finite"):
        sand.integrate(np.zeros((3, 6)), stress=stress)
    with pytest.raises(ValueError, match="components per point"):
        sand.integrate(np.zeros((3, 5)))
    with pytest.raises(ValueError, match=r"NSTATV = 4 is too small"):
        sand.integrate(np.zeros((3, 6)), statev=np.zeros((3, 4)))
    d = np.tile([-1e-3, -1e-3, -1e-3, 0.0, 0.0, 0.0], (3, 1))
    d[1, 4] = np.nan
    start = np.full((3, 6), -1e4)
    out = sand.integrate(d, stress=start)
    assert out["ok"].tolist() == [True, False, True]
    assert out["messages"][1].startswith("dstrain[1, 4] is NaN: the point keeps its stress"), out[
        "messages"
    ][1]
    assert "DSTRAN" not in out["messages"][1] and "element ?" not in out["messages"][1]
    assert out["messages"][0] is None
    # The failed point keeps its stress: never a NaN.
    assert np.isfinite(out["stress"]).all() and out["stress"][1].tolist() == start[1].tolist()
    assert (out["tangent"][1] == 0).all()


def test_the_gil_is_released_while_points_integrate():
    sand = breakage.Material(**SAND)
    n = 200_000
    d = np.tile([-3e-3, -2e-3, -2.5e-3, 1e-3, 0.0, 0.0], (n, 1))
    out, seconds, during = ticks_during(lambda: sand.integrate(d, tangent=False))
    assert out["ok"].all() and out["tangent"] is None
    assert seconds > 0.05, "the call is long enough to see the other thread"
    # The other thread ticks through the call (every 2 ms when it is free).
    assert len(during) > 0.3 * seconds / 0.002, (len(during), seconds)


def test_grading_is_the_c_apis():
    g = breakage.Grading([0.6e-3, 1.18e-3], [0.0, 1.0], d_min=1e-6, fractal_dimension=3.0)
    feed = breakage.Grading.mill_feed()
    assert g.theta == feed.theta
    assert abs(g.theta - 0.871) < 1e-3
    d10, d50, d80 = g.d10_d50_d80(0.0)
    assert 0.6e-3 < d10 < d50 < d80 < 1.18e-3
    assert g.passing(d50, 0.0) == pytest.approx(0.5, abs=1e-12)
    # Breakage refines: D50 falls and the surface grows with B.
    assert g.size(50.0, 0.5) < d50
    assert g.new_surface(0.0) == 0.0 and g.new_surface(0.5) > 0.0
    assert g.specific_surface(0.5) - g.specific_surface(0.0) == pytest.approx(g.new_surface(0.5))
    with pytest.raises(ValueError):
        breakage.Grading([1e-3, 0.5e-3], [0.0, 1.0], d_min=1e-6)


def test_names_and_units():
    props = breakage.props_names()
    assert props[0] == ("K", "Pa") and len(props) >= 6
    statev = breakage.statev_names()
    assert statev[0][0] == "B" and statev[9][0] == "EB"
    assert breakage.__version__ == breakage.version()

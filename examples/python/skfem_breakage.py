"""The breakage material in a Python FE code: scikit-fem (PyPI), plane strain, Newton's
method on the material's consistent tangent.

Three problems:

1. An oedometric column (bilinear quads, rollers on three sides, the end pushed to 20 %
   axial strain in 200 increments). Homogeneous, so every point must follow the path of
   `breakage point`'s built-in oedometric scene: checked to 1e-8 of the largest stress.
2. One element in plane strain: in-plane isotropic compression to 2 MPa, then 10 % axial
   strain at that lateral stress, against `breakage point`'s `biaxial` and `plane_strain`
   presets of the same path (stress controlled where the element carries a traction).
3. A strip footing on crushable sand (half model, 10 x 5 mm, isotropic initial stress
   p0 = 2 MPa held by a surcharge on the free surface, a rough rigid footing 2 mm wide
   pushed 0.2 mm down). Newton's residual per iteration is printed and written, and the
   breakage field B is drawn.

Run: `python examples/python/skfem_breakage.py --out DIR` (writes oedometer.txt,
plane_strain.txt, footing_newton.csv, footing_load.csv and footing_B.png into DIR). Conventions are the
UMAT's: tension positive, components 11, 22, 33, 12, engineering shear, SI units.
"""

from __future__ import annotations

import argparse
import pathlib
import sys

import numpy as np
from skfem import Basis, BilinearForm, ElementQuad1, ElementVector, LinearForm, MeshQuad, asm, solve
from skfem.helpers import sym_grad

import breakage

# The built-in scenes' sand: theta from the mill feed's GSDs (0.871038...).
SAND = breakage.Material(K=3.0e8, G=2.0e8, Ec=3.0e5, M=1.3, omega=70.0,
                         theta=breakage.Grading.mill_feed().theta)
# In-plane components of the plane-strain (4-component) vectors: 11, 22, 12.
PLANE = [0, 1, 3]


class Body:
    """A plane-strain body of the material: the mesh, its basis, and the state of every
    integration point (stress, state variables), element by element, point by point."""

    def __init__(self, mesh: MeshQuad):
        self.mesh = mesh
        self.basis = Basis(mesh, ElementVector(ElementQuad1()), intorder=2)
        self.nel, self.nqp = self.basis.nelems, self.basis.X.shape[-1]
        n = self.nel * self.nqp
        self.stress = np.zeros((n, 4))
        self.statev = np.zeros((n, SAND.nstatv))
        self.u = np.zeros(self.basis.N)

    def strains(self, du: np.ndarray) -> np.ndarray:
        """Strain increments (n, 4) of the displacement increment du at every point."""
        g = self.basis.interpolate(du).grad  # (2, 2, nel, nqp)
        d = np.zeros((self.nel, self.nqp, 4))
        d[..., 0] = g[0, 0]
        d[..., 1] = g[1, 1]
        d[..., 3] = g[0, 1] + g[1, 0]
        return d.reshape(-1, 4)

    def field(self, a: np.ndarray) -> np.ndarray:
        return a.reshape(self.nel, self.nqp)

    def assemble(self, stress: np.ndarray, tangent: np.ndarray):
        """The tangent stiffness and the internal force vector of the points' stresses and
        tangents."""
        t = {f"D{i}{j}": self.field(tangent[:, PLANE[i], PLANE[j]]) for i in range(3) for j in range(3)}
        s = {f"s{i}": self.field(stress[:, PLANE[i]]) for i in range(3)}

        @BilinearForm
        def stiffness(u, v, w):
            eu, ev = sym_grad(u), sym_grad(v)
            a = [eu[0, 0], eu[1, 1], 2.0 * eu[0, 1]]
            b = [ev[0, 0], ev[1, 1], 2.0 * ev[0, 1]]
            return sum(b[i] * w[f"D{i}{j}"] * a[j] for i in range(3) for j in range(3))

        @LinearForm
        def internal(v, w):
            ev = sym_grad(v)
            return w["s0"] * ev[0, 0] + w["s1"] * ev[1, 1] + 2.0 * w["s2"] * ev[0, 1]

        return asm(stiffness, self.basis, **t), asm(internal, self.basis, **s)

    def increment(self, fixed: np.ndarray, du_fixed: np.ndarray, external: np.ndarray,
                  tol: float = 1e-9, max_iter: int = 25, log=None):
        """One load increment by Newton's method: the displacement increment with the fixed
        dofs prescribed, every point integrated from the converged state of the last
        increment, until the out-of-balance force is `tol` of the force scale. Returns the
        iteration count, or None where a point asked for a smaller increment or Newton did
        not converge (the state is left as it was)."""
        du = np.zeros(self.basis.N)
        du[fixed] = du_fixed
        free = np.setdiff1d(np.arange(self.basis.N), fixed)
        for it in range(max_iter + 1):
            out = SAND.integrate(self.strains(du), self.stress, self.statev)
            if not out["ok"].all():
                return None
            k, f_int = self.assemble(out["stress"], out["tangent"])
            r = external - f_int
            scale = max(np.abs(f_int).max(), np.abs(external).max(), 1e-30)
            res = np.abs(r[free]).max() / scale
            if log is not None:
                log(it, res)
            if res < tol:
                self.stress, self.statev = out["stress"], out["statev"]
                self.u += du
                return it
            du += solve(*self._condense(k, r, free))
        return None

    @staticmethod
    def _condense(k, r, free):
        from skfem import condense

        x = np.zeros(k.shape[0])
        return condense(k, r, x=x, I=free)


def oedometer(out: pathlib.Path) -> float:
    """The oedometric column against `breakage point`'s built-in scene: the largest
    difference in stress over the loading, relative to the largest stress."""
    mesh = MeshQuad.init_tensor(np.linspace(0.0, 4e-3, 5), np.linspace(0.0, 1e-3, 3))
    body = Body(mesh)
    b = body.basis
    left = b.get_dofs(lambda x: np.isclose(x[0], 0.0)).all()
    right_x = b.get_dofs(lambda x: np.isclose(x[0], 4e-3)).nodal["u^1"]
    y_all = np.concatenate([b.get_dofs(lambda x: np.isclose(x[1], 0.0)).nodal["u^2"],
                            b.get_dofs(lambda x: np.isclose(x[1], 1e-3)).nodal["u^2"]])
    fixed = np.unique(np.concatenate([left, right_x, y_all]))
    du_fixed = np.zeros(b.N)
    du_fixed[right_x] = -4e-3 * 0.2 / 200  # 1e-3 axial strain an increment, compression
    ref = breakage.point()  # the built-in oedometric scene: 200 increments to 20 %
    worst, smax = 0.0, 0.0
    for k in range(200):
        it = body.increment(fixed, du_fixed[fixed], np.zeros(b.N))
        assert it is not None, f"increment {k}"
        s = body.stress
        want = np.array([ref.columns[c][k + 1] for c in ("s11_Pa", "s22_Pa", "s33_Pa")])
        smax = max(smax, np.abs(want).max())
        worst = max(worst, np.abs(s[:, :3] - want).max())
    title = "oedometric column, 4 x 2 bilinear quads, 200 increments to 20 % axial strain"
    return compared(out / "oedometer.txt", title, body, ref, 200, worst / smax)


def compared(path: pathlib.Path, title: str, body: Body, ref, row: int, rel: float) -> float:
    """Writes (and prints) how an FE run ended against the point driver's row `row`, and the
    largest relative stress difference `rel`; returns `rel`."""
    text = (
        f"{title}\n"
        f"final B {body.statev[:, 0].mean():.6f} (breakage point: {ref.columns['B'][row]:.6f})\n"
        f"final s11 {body.stress[:, 0].mean():.6e} Pa (breakage point: {ref.columns['s11_Pa'][row]:.6e} Pa)\n"
        f"largest stress difference over the path, relative to the largest stress: {rel:.3e}\n"
    )
    path.write_text(text)
    print(text, end="")
    return rel


# The point driver's plane-strain path that `plane_strain` solves as an FE problem: in-plane
# isotropic compression to P (the `biaxial` preset), then compression along 11 by E at the
# lateral stress P (the `plane_strain` preset), e33 = 0 throughout.
PLANE_STRAIN_P, PLANE_STRAIN_E, PLANE_STRAIN_N = (2.0e6, 0.1, (20, 100))


def plane_strain_scene() -> str:
    """The built-in point scene's material with the two plane-strain preset stages."""
    text = (pathlib.Path(__file__).parents[1] / "point_oedometric.toml").read_text()
    n1, n2 = PLANE_STRAIN_N
    return text[: text.index("[[stage]]")] + (
        f'[[stage]]\npreset = "biaxial"\npressure = {PLANE_STRAIN_P}\nincrements = {n1}\n'
        f'[[stage]]\npreset = "plane_strain"\naxial_strain = {PLANE_STRAIN_E}\n'
        f"cell_pressure = {PLANE_STRAIN_P}\nincrements = {n2}\n"
    )


def plane_strain(out: pathlib.Path) -> float:
    """One bilinear quad in plane strain (rollers on its left and bottom): the tractions on
    its right and top raised to P, then its right end pushed to E axial strain at the top's
    P, against the point driver's `biaxial` and `plane_strain` presets of the same path. The
    largest difference in stress over the path, relative to the largest stress."""
    side = 1e-3
    mesh = MeshQuad.init_tensor(np.array([0.0, side]), np.array([0.0, side]))
    body = Body(mesh)
    b = body.basis
    left_x = b.get_dofs(lambda x: np.isclose(x[0], 0.0)).nodal["u^1"]
    bottom_y = b.get_dofs(lambda x: np.isclose(x[1], 0.0)).nodal["u^2"]
    right_x = b.get_dofs(lambda x: np.isclose(x[0], side)).nodal["u^1"]
    top_y = b.get_dofs(lambda x: np.isclose(x[1], side)).nodal["u^2"]
    # A uniform pressure on an edge: half the edge's force on each of its two nodes.
    def traction(p_right, p_top):
        f = np.zeros(b.N)
        f[right_x] = -p_right * side / 2.0
        f[top_y] = -p_top * side / 2.0
        return f

    scene = out / "plane_strain_scene.toml"
    scene.write_text(plane_strain_scene())
    ref = breakage.point(scene, out=out / "plane_strain_point")
    n1, n2 = PLANE_STRAIN_N
    worst, smax, row = 0.0, 0.0, 0
    for k in range(n1 + n2):
        if k < n1:  # both tractions raised linearly, no dof prescribed but the rollers
            fixed = np.unique(np.concatenate([left_x, bottom_y]))
            p = PLANE_STRAIN_P * (k + 1) / n1
            it = body.increment(fixed, np.zeros(len(fixed)), traction(p, p))
        else:  # the right end pushed, the top held at P
            fixed = np.unique(np.concatenate([left_x, bottom_y, right_x]))
            du = np.zeros(b.N)
            du[right_x] = -side * PLANE_STRAIN_E / n2
            it = body.increment(fixed, du[fixed], traction(0.0, PLANE_STRAIN_P))
        assert it is not None, f"increment {k}"
        row += 1
        want = np.array([ref.columns[c][row] for c in ("s11_Pa", "s22_Pa", "s33_Pa")])
        smax = max(smax, np.abs(want).max())
        worst = max(worst, np.abs(body.stress[:, :3] - want).max())
    title = (
        f"plane strain, one bilinear quad: biaxial to {PLANE_STRAIN_P / 1e6:g} MPa in {n1} "
        f"increments, then {100 * PLANE_STRAIN_E:g} % axial strain at that lateral stress in {n2}"
    )
    return compared(out / "plane_strain.txt", title, body, ref, row, worst / smax)


def footing(out: pathlib.Path, nx: int = 20, ny: int = 10, steps: int = 40):
    """The strip footing: Newton's residuals per iteration and the load-settlement curve
    written, the B field drawn. Returns the iterations per increment."""
    W, H, B0, p0, settle = 10e-3, 5e-3, 1.0e-3, 2.0e6, 0.2e-3
    # Grade the mesh towards the footing and the surface.
    xs = W * np.linspace(0.0, 1.0, nx + 1) ** 1.5
    ys = H - H * np.linspace(0.0, 1.0, ny + 1)[::-1] ** 1.5
    body = Body(MeshQuad.init_tensor(xs, ys))
    b = body.basis
    body.stress[:, :3] = -p0
    # Rollers: the symmetry line and the far side fixed in x, the base in y.
    sides = np.concatenate([b.get_dofs(lambda x: np.isclose(x[0], 0.0)).nodal["u^1"],
                            b.get_dofs(lambda x: np.isclose(x[0], W)).nodal["u^1"]])
    base = b.get_dofs(lambda x: np.isclose(x[1], 0.0)).nodal["u^2"]
    under = b.get_dofs(lambda x: np.isclose(x[1], H) & (x[0] <= B0 + 1e-12))
    fx, fy = under.nodal["u^1"], under.nodal["u^2"]
    fixed = np.unique(np.concatenate([sides, base, fx, fy]))
    # The surcharge p0 on the free surface beside the footing, and beneath the footing the
    # force the initial stress carries (so that the initial state is in equilibrium).
    _, f0 = body.assemble(body.stress, np.zeros((body.stress.shape[0], 4, 4)))
    external = np.zeros(b.N)
    free_surface = np.setdiff1d(np.arange(b.N), fixed)
    external[free_surface] = f0[free_surface]
    log_rows, load_rows, iters = [], [], []
    settled = 0.0
    step = settle / steps
    k = 0
    while settled < settle - 1e-15:
        h = min(step, settle - settled)
        du = np.zeros(b.N)
        du[fy] = -h
        lines = []
        it = body.increment(fixed, du[fixed], external,
                            log=lambda i, r: lines.append((k, i, r)))
        if it is None:
            step *= 0.5
            assert step > settle * 1e-6, "the increments became too small"
            continue
        settled += h
        step = min(2.0 * step, settle / steps)  # back to the nominal step after a cut
        log_rows += lines
        iters.append(it)
        _, f_int = body.assemble(body.stress, np.zeros((body.stress.shape[0], 4, 4)))
        load = -f_int[fy].sum() * 2.0  # both halves, N per m of footing
        load_rows.append((settled, load, load / (2 * B0), body.statev[:, 0].max()))
        print(f"increment {k:3d}: settlement {settled * 1e3:.3f} mm, {it} Newton iterations, "
              f"residuals " + ", ".join(f"{r:.1e}" for _, _, r in lines)
              + f"; footing pressure {load / (2 * B0) / 1e6:.2f} MPa, B max {body.statev[:, 0].max():.4f}")
        k += 1
    with open(out / "footing_newton.csv", "w") as f:
        f.write("increment,iteration,relative_residual\n")
        for row in log_rows:
            f.write(f"{row[0]},{row[1]},{row[2]:.6e}\n")
    with open(out / "footing_load.csv", "w") as f:
        f.write("settlement_m,load_N_per_m,pressure_Pa,B_max\n")
        for row in load_rows:
            f.write(",".join(f"{v:.9e}" for v in row) + "\n")
    draw_b(body, out / "footing_B.png", B0, H - settle)
    return iters, body


def draw_b(body: Body, path: pathlib.Path, half_width: float, level: float):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection

    m = body.mesh
    x = m.p + body.u[body.basis.nodal_dofs]
    polys = [x[:, m.t[:, e]].T * 1e3 for e in range(m.t.shape[1])]
    b_el = body.statev[:, 0].reshape(body.nel, body.nqp).mean(axis=1)
    fig, ax = plt.subplots(figsize=(8, 4.5))
    pc = PolyCollection(polys, array=b_el, cmap="viridis", edgecolors="face")
    ax.add_collection(pc)
    ax.autoscale()
    ax.set_aspect("equal")
    ax.plot([0, half_width * 1e3], [level * 1e3] * 2, "r-", lw=4, label="footing (half)")
    ax.set_xlabel("x [mm] (symmetry line at 0)")
    ax.set_ylabel("y [mm]")
    ax.set_title("Strip footing on crushable sand: breakage B (deformed mesh)")
    fig.colorbar(pc, ax=ax, label="B [-]")
    ax.legend(loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default="out/skfem", help="output directory")
    args = ap.parse_args(argv)
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rel = oedometer(out)
    rel_ps = plane_strain(out)
    iters, body = footing(out)
    print(f"wrote {out}/oedometer.txt, plane_strain.txt, footing_newton.csv, footing_load.csv, footing_B.png")
    return 0 if rel < 1e-8 and rel_ps < 1e-6 and body.statev[:, 0].max() > 0 else 1


if __name__ == "__main__":
    sys.exit(main())

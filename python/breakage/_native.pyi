"""Type stubs of the native module (PyO3): the material, its GSDs and the command line's runs.

Conventions are the UMAT's: tension positive, components 11, 22, 33, 12, 13, 23 (6 in 3D,
4 in plane strain, 3 in plane stress), engineering shear strains, SI units.
"""

from os import PathLike
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

_Array = npt.NDArray[np.float64]
_ArrayLike = npt.ArrayLike

class Material:
    """The breakage material: its PROPS, checked as the UMAT checks them.

    ``Material(K, G, Ec, M, omega, theta, accuracy=None, radius=0.0, m=1.0, field=1)``: bulk
    and shear moduli (Pa), critical breakage energy (J/m^3), critical state stress ratio (-),
    coupling angle (degrees), grading index (-); PROPS(7) the integration accuracy (None or
    0: the default scheme, (0, 0.1]: the error-controlled scheme's accuracy, < 0: plain
    backward Euler); PROPS(8) to PROPS(10) the non-local interaction radius R (m; 0: local),
    the over-non-local factor m and the field variable of the average. A value out of range
    raises ``ValueError`` naming the keyword (``G = -2e8 Pa must satisfy 0 < G <= 1e12 ...``).
    """

    def __init__(
        self,
        K: float,
        G: float,
        Ec: float,
        M: float,
        omega: float,
        theta: float,
        accuracy: Optional[float] = None,
        radius: float = 0.0,
        m: float = 1.0,
        field: int = 1,
    ) -> None: ...
    @staticmethod
    def from_props(props: Sequence[float]) -> "Material":
        """The material of a PROPS vector (6 to 10 values, as ``*USER MATERIAL, CONSTANTS=``);
        a bad value raises ``ValueError`` naming its index (``props[1] (G) = ...``)."""
        ...
    @property
    def props(self) -> _Array:
        """The PROPS vector (6 to 10 values)."""
        ...
    @property
    def nonlocal_(self) -> bool:
        """Whether the material is non-local (PROPS(8) = R > 0)."""
        ...
    @property
    def nstatv(self) -> int:
        """The state variables a point needs (NSTATV): 9, or 10 for a non-local material."""
        ...
    @property
    def crushing_pressure(self) -> float:
        """The isotropic comminution (crushing) pressure p_cr of the unbroken material (Pa)."""
        ...
    def integrate(
        self,
        dstrain: _ArrayLike,
        stress: Optional[_ArrayLike] = None,
        statev: Optional[_ArrayLike] = None,
        average: Optional[_ArrayLike] = None,
        tangent: bool = True,
    ) -> Dict[str, Any]:
        """Integrates n points over one strain increment each, as the UMAT does, with the GIL
        released.

        ``dstrain`` (n, ntens); ``stress`` (n, ntens, Pa) and ``statev`` (n, nstatv) at the
        start (zeros where omitted: unbroken, stress free); ``average`` (n,), the averaged
        breakage energy of a non-local material (J/m^3).

        Returns a dict: ``stress`` (n, ntens, Pa) and ``statev`` (n, nstatv) at the end (a
        failed point keeps its start values); ``tangent`` (n, ntens, ntens:
        ``tangent[k, i, j] = dstress_i / dstrain_j``, Pa; zero for a failed point; None with
        ``tangent=False``); ``free_energy`` and ``dissipation`` (n,: J/m^3 at the end);
        ``dissipations`` (n, 4: breakage, compaction, friction and opening, J/m^3); ``ok``
        (n,: False where the local solve failed or the increment is not finite) and
        ``messages`` (the reason per failed point, None elsewhere). Bad input raises
        ``ValueError`` naming the array, point and component (``statev[1, 0] (B) = 1 must
        lie in [0, 1)``).
        """
        ...

class Grading:
    """The grading of a sand: its initial GSD (a sieve table: sizes in m, passing fractions
    0..1, both increasing) and its ultimate GSD (fractal from ``d_min`` to ``d_max``, default
    the largest sieve size, with ``fractal_dimension``, default 3), as the scenes' ``[gsd]``
    table gives them. Between them lie the GSDs of breakage B."""

    def __init__(
        self,
        sieve_sizes: Sequence[float],
        passing: Sequence[float],
        d_min: float,
        d_max: Optional[float] = None,
        fractal_dimension: float = 3.0,
    ) -> None: ...
    @staticmethod
    def mill_feed() -> "Grading":
        """The mill's feed (0.6 to 1.18 mm, fractal ultimate GSD from 1 um, dimension 3)."""
        ...
    @property
    def theta(self) -> float:
        """The grading index theta (PROPS(6)) of these GSDs (-)."""
        ...
    def passing(self, d: float, b: float = 0.0) -> float:
        """The passing fraction (0..1) at size ``d`` (m) at breakage ``b``."""
        ...
    def size(self, percent: float, b: float = 0.0) -> float:
        """The size (m) that ``percent`` % passes at breakage ``b`` (D10: 10, D50: 50)."""
        ...
    def d10_d50_d80(self, b: float = 0.0) -> Tuple[float, float, float]:
        """(D10, D50, D80) in m at breakage ``b``."""
        ...
    def specific_surface(self, b: float, rho_s: float = 2650.0) -> float:
        """The specific surface (m^2/kg) at breakage ``b`` for solid density ``rho_s``
        (kg/m^3, default quartz)."""
        ...
    def new_surface(self, b: float, rho_s: float = 2650.0) -> float:
        """The new surface (m^2/kg) created from B = 0 to breakage ``b``."""
        ...

def version() -> str:
    """The library's version."""
    ...

def statev_names() -> List[Tuple[str, str]]:
    """Names and units of the state variables (STATEV), in order."""
    ...

def props_names() -> List[Tuple[str, str]]:
    """Names and units of the properties (PROPS), in order."""
    ...

def run_mill(
    out: Union[str, PathLike], scene: Optional[str] = None, set: Sequence[Tuple[str, str]] = ...,
    plots: bool = False,
) -> str: ...
def run_point(out: Union[str, PathLike], scene: Optional[str] = None, plots: bool = False) -> str: ...
def run_fit(config: str, base: Union[str, PathLike], out: Union[str, PathLike]) -> str: ...
def default_scene(which: str) -> str: ...

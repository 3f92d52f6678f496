"""Continuum breakage mechanics for crushable granular materials, from Python.

The material is the library's own code (the UMAT's update, called through PyO3), so a Python
host gets what ABAQUS gets, bit for bit. Conventions are the UMAT's: tension positive,
components 11, 22, 33, 12, 13, 23 (6 in 3D, 4 in plane strain, 3 in plane stress),
engineering shear strains, SI units.

    >>> import numpy as np, breakage
    >>> sand = breakage.Material(K=3e8, G=2e8, Ec=3e5, M=1.3, omega=70.0, theta=0.871)
    >>> d = np.tile([-1e-3, -1e-3, -1e-3, 0, 0, 0], (4, 1))   # 4 points, isotropic
    >>> out = sand.integrate(d)
    >>> out["stress"][0, 0]   # Pa, compression negative
    -900000.0

``Material``
    the material's PROPS, checked as the UMAT checks them (``ValueError`` names the
    parameter and its valid range), and ``Material.integrate``: n points over one increment
    each, with the GIL released, failed points reported per point.
``Grading``
    the grain size distributions: sieve table, ultimate GSD, theta, D10/D50/D80, specific and
    new surface.
``mill``, ``point``, ``fit``
    the command line's roller mill, point driver and calibration (the same code, the same
    files), run with the GIL released; each returns a ``Run`` with the report, the
    ``summary.json`` as a dict and the time series as numpy arrays (or a pandas DataFrame).
"""

from ._native import Grading, Material, props_names, statev_names, version
from ._runs import Run, default_scene, fit, mill, point, read_csv, to_toml

__all__ = [
    "Material", "Grading", "Run", "mill", "point", "fit", "default_scene", "read_csv",
    "to_toml", "props_names", "statev_names", "version",
]
__version__ = version()

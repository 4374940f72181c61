"""Coupling layer between the SPH fluid and mesh solvers (filled by the interface issue).

``interface.schemes``: the iteration logic of a coupling window (explicit, fixed-point with constant, Aitken or
IQN-ILS relaxation), independent of any solver; see docs/coupling.md.
"""
from .schemes import (AitkenRelaxation, ConstantRelaxation, CouplingNotConverged, ExplicitCoupling,
                      FixedPointCoupling, IQNILS, make_scheme)

__all__ = ["ExplicitCoupling", "FixedPointCoupling", "ConstantRelaxation", "AitkenRelaxation", "IQNILS",
           "CouplingNotConverged", "make_scheme"]
from .structure_coupling import StructureCoupling  # noqa: E402

__all__ += ["StructureCoupling"]

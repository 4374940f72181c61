"""Optional physics terms a scene can name. Absent means off: its branch is compiled out of the pair loops.

Each effect is a small component object holding its parameters and validating them when the scene is built
(TrixiParticles-style components, PySPH-style early rejection of bad options).
"""
import math

import numpy as np


def _positive(owner, name, value, allow_zero=False):
    ok = isinstance(value, (int, float)) and math.isfinite(value) and (value >= 0 if allow_zero else value > 0)
    if not ok:
        bound = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{owner}: {name} must be a finite number {bound}, got {value!r}")
    return float(value)


class Gravity:
    """Body force g (m/s^2): dv/dt += g. `g` has one component per dimension, e.g. (0, -9.81)."""

    def __init__(self, g=(0.0, -9.81)):
        g = tuple(float(x) for x in g)
        if len(g) not in (2, 3) or not all(math.isfinite(x) for x in g):
            raise ValueError(f"Gravity: g must have 2 or 3 finite components, got {g!r}")
        self.g = g

    def vector(self):
        """g padded to 3 components."""
        return tuple(self.g) + (0.0,) * (3 - len(self.g))

    def __repr__(self):
        return f"Gravity(g={self.g})"


class LaminarViscosity:
    """Laminar viscosity nu (m^2/s) with Morris' Laplacian: dv/dt += (mu/rho) L{v}, mu = rho0 nu."""

    def __init__(self, nu):
        self.nu = _positive("LaminarViscosity", "nu", nu)

    def __repr__(self):
        return f"LaminarViscosity(nu={self.nu:g})"


class DensityDiffusion:
    """delta-SPH density diffusion of Antuono et al. (2010): drho/dt += delta h c0 sum psi . grad w V.

    `delta` (default 0.1) is the dimensionless coefficient; `det_min` the determinant below which the
    renormalisation matrix is not inverted (free-surface particles keep the plain gradient).
    """

    def __init__(self, delta=0.1, det_min=0.05):
        self.delta = _positive("DensityDiffusion", "delta", delta)
        self.det_min = _positive("DensityDiffusion", "det_min", det_min)

    def __repr__(self):
        return f"DensityDiffusion(delta={self.delta:g})"


class ParticleShifting:
    """Fickian particle shifting (Lind et al. 2012, J. Comput. Phys. 231:1499) after each drift.

    dr_a = -C h^2 sum_b V_b (1 + R (w_ab / w(dx))^n) grad w_ab, clipped to `max_fraction` of dx; skipped for
    particles whose Shepard sum is below `surface_threshold` (free-surface guard). Defaults C = 0.5, R = 0.2,
    n = 4 (Monaghan's tensile correction form).

    With walls the shift is dr_a = -C h^2 R_a with the packing residual R_a = sum_b V_b grad w_ab - grad gamma_a
    (b: fluid and vertex particles; `sphcouple.packing`; the fluid sum where no wall meets the support) and no
    tensile term (R and n unused: its fixed point is not force-free under a uniform pressure next to walls), and a
    particle is at a free surface when sum_b V_b w_ab + (1 - gamma_a) < `surface_threshold` (a wall's share of the
    support is no free surface): `walls.shifting`. Without walls it is the form above.
    """

    def __init__(self, coefficient=0.5, R=0.2, n=4, max_fraction=0.1, surface_threshold=0.9):
        self.coefficient = _positive("ParticleShifting", "coefficient", coefficient)
        self.R = _positive("ParticleShifting", "R", R, allow_zero=True)
        self.n = int(n)
        self.max_fraction = _positive("ParticleShifting", "max_fraction", max_fraction)
        self.surface_threshold = _positive("ParticleShifting", "surface_threshold", surface_threshold)

    def __repr__(self):
        return f"ParticleShifting(coefficient={self.coefficient:g}, R={self.R:g}, n={self.n})"


class DampingZone:
    """An absorbing zone (a numerical beach): dv/dt += -sigma(x) v, integrated exactly over each step,
    v <- v exp(-sigma dt), after the step's last kick.

    sigma = `rate` s^2 with s = (x_axis - start) / (end - start) clipped to [0, 1]: nothing before `start`, the full
    rate (1/s) from `end` on, smooth in between, so that a wave entering it is damped rather than reflected by a
    jump. `end` < `start` turns the zone the other way. `axis` (0 = x) is the coordinate it runs along.
    """

    def __init__(self, start, end, rate, axis=0):
        start, end = float(start), float(end)
        if not (math.isfinite(start) and math.isfinite(end) and start != end):
            raise ValueError(f"DampingZone: start and end must be finite and differ, got {start!r}, {end!r}")
        self.start, self.end = start, end
        self.rate = _positive("DampingZone", "rate", rate)
        if axis not in (0, 1, 2):
            raise ValueError(f"DampingZone: axis must be 0, 1 or 2, got {axis!r}")
        self.axis = int(axis)

    def sigma(self, x):
        """The damping rate (1/s) at coordinate x along the axis (a float or an array)."""
        s = np.clip((np.asarray(x, dtype=float) - self.start) / (self.end - self.start), 0.0, 1.0)
        return self.rate * s * s

    def __repr__(self):
        return f"DampingZone(start={self.start:g}, end={self.end:g}, rate={self.rate:g}, axis={self.axis})"


EFFECTS = {"gravity": Gravity, "viscosity": LaminarViscosity, "density_diffusion": DensityDiffusion,
           "shifting": ParticleShifting, "damping": DampingZone}

"""The damping zone (effects.DampingZone): dv/dt = -sigma(x) v, integrated exactly, only inside the zone."""
import math

import numpy as np
import pytest

from sphcouple import Box, DampingZone, Scene


def _shear_box(damping, u0=1e-3, n=20):
    """A periodic unit square at rest in x, moving at u0 along y: on the square lattice every pair (dx, dy) has its
    mirror (dx, -dy), so a velocity that varies with x alone changes no density and makes no pressure gradient
    while the lattice stays square; only the damping acts. The damped columns drift apart by (u0 - v) t, which
    shears the lattice: its pressure then changes v by about (that shift / dx)^2 (relative 5e-5 at u0 = 0.2 over
    0.3 s, 3e-8 at 1e-3)."""
    scene = Scene(2, 1.0 / n, rho0=1.0, u_max=1.0, periodic=Box((0, 0), (1, 1)), damping=damping)
    scene.add_fluid(Box((0, 0), (1, 1)), velocity=lambda x: np.column_stack([0 * x[:, 0], u0 + 0 * x[:, 0]]))
    return scene.build()


def test_velocity_decays_as_exp_of_sigma_t_inside_the_zone():
    """After t = 0.3 s: v_y = u0 exp(-sigma(x) t) with sigma = rate ((x - start)/(end - start))^2 clipped, to 1e-6
    relative (the zone's rate is exact per step and the steps add up to t; the rest is the lattice's shear,
    `_shear_box`); before `start` v is u0; v_x, from the same shear, stays below 1e-4 u0 (2.5e-5 measured)."""
    zone = DampingZone(0.4, 0.8, rate=6.0)
    sim = _shear_box(zone)
    t_end, u0 = 0.3, 1e-3
    sim.run(t_end, progress=False)
    assert sim.t == pytest.approx(t_end, abs=1e-12)
    x, v = sim.positions[:, 0], sim.fluid.vel[: sim.fluid.n]
    expected = u0 * np.exp(-zone.sigma(x) * sim.t)
    assert np.allclose(v[:, 1], expected, rtol=1e-6, atol=0.0)
    assert np.abs(v[:, 0]).max() <= 1e-4 * u0
    assert np.any(expected < 0.5 * u0) and np.any(x < 0.4)  # damped hard at the far end, untouched before it


def test_no_zone_no_damping_and_bad_zones():
    """Without the effect the shear box keeps u0 (to round-off); bad zones are refused."""
    sim = _shear_box(None)
    sim.run(0.1, progress=False)
    assert np.allclose(sim.fluid.vel[: sim.fluid.n, 1], 1e-3, rtol=1e-12)
    assert DampingZone(1.0, 0.0, 2.0).sigma(0.25) == pytest.approx(2.0 * 0.75**2)   # a zone facing -x
    for args, match in (((0.5, 0.5, 1.0), "differ"), ((0.0, 1.0, 0.0), "rate"), ((0.0, math.inf, 1.0), "finite")):
        with pytest.raises(ValueError, match=match):
            DampingZone(*args)
    with pytest.raises(ValueError, match="axis"):
        DampingZone(0.0, 1.0, 1.0, axis=3)
    with pytest.raises(ValueError, match="2-D"):
        Scene(2, 0.1, rho0=1.0, u_max=1.0, damping=DampingZone(0.0, 1.0, 1.0, axis=2))
    with pytest.raises(TypeError, match="DampingZone"):
        Scene(2, 0.1, rho0=1.0, u_max=1.0, damping=(0.0, 1.0))

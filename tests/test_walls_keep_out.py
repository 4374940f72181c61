"""`walls.keep_out`: a particle about to come within min_distance of a wall loses its normal velocity relative to
it, the element takes the impulse, and nothing else changes."""
import numpy as np
import pytest

from sphcouple import Box, Gravity, Scene, SurfaceGeometry, WallGeometry, WallSystem

DX = 0.05


def _scene(dim, min_distance=0.25):
    if dim == 3:
        geo = SurfaceGeometry().add_open_tank((0, 0, 0), (0.5, 0.3, 0.5), DX).finish()
        upper = (0.5 - DX / 2, 0.3 - DX / 2, 0.3)
    else:
        geo = WallGeometry().add_open_tank((0, 0), (0.5, 0.5), DX).finish()
        upper = (0.5 - DX / 2, 0.3)
    scene = Scene(dim, DX, rho0=1000.0, u_max=2.0, gravity=Gravity((0, 0, -9.81)[-dim:]),
                  walls=WallSystem(geo, min_distance=min_distance), packing=None)
    scene.add_fluid(Box((DX / 2,) * dim, upper), lattice="square")
    return scene.build()


@pytest.mark.parametrize("dim", [2, 3])
def test_a_particle_about_to_reach_the_floor_stops_and_the_floor_takes_the_impulse(dim):
    sim = _scene(dim)
    f, w = sim.fluid, sim.fluid.walls
    up = dim - 1
    a = int(np.argmin(f.pos[:, up] + 1e-3 * np.abs(f.pos[:, 0] - 0.25)))  # a first-row particle mid-tank
    f.pos[a, up] = 0.2 * DX
    f.vel[:] = 0.0
    f.vel[a, 0], f.vel[a, up] = 0.3, -1.0
    f.sort()
    w.prepare(f, f.pos, f.rho, pressures=False)
    a = int(np.flatnonzero(f.vel[:, up] < 0)[0])
    before = f.vel.copy()
    dt = 1e-4
    assert w.keep_out(f, dt) >= 1
    assert f.vel[a, up] == pytest.approx(0.0, abs=1e-15)
    assert f.vel[a, 0] == pytest.approx(0.3, rel=1e-15)
    others = np.arange(f.n) != a
    assert np.array_equal(f.vel[others], before[others])
    impulse = w.impulse.sum(axis=0)
    assert impulse[up] == pytest.approx(-f.mass[a] * 1.0 / dt, rel=1e-12)
    assert np.abs(impulse[:up]).max() <= 1e-12 * abs(impulse[up])


@pytest.mark.parametrize("dim", [2, 3])
def test_particles_at_rest_moving_away_or_far_are_left_alone(dim):
    sim = _scene(dim)
    f, w = sim.fluid, sim.fluid.walls
    up = dim - 1
    rng = np.random.default_rng(1)
    f.vel[:, :dim] = rng.uniform(-0.5, 0.5, (f.n, dim))
    f.vel[f.pos[:, up] < DX, up] = 0.2  # the first row moves away from the floor
    before = f.vel.copy()
    f.sort()
    w.prepare(f, f.pos, f.rho, pressures=False)
    before = f.vel.copy()
    assert w.keep_out(f, 1e-4) == 0  # the lattice sits dx/2 off the walls, and the first row moves up
    assert np.array_equal(f.vel, before)
    assert not w.impulse.any()


def test_off_by_default_and_bad_values_are_refused():
    geo = SurfaceGeometry().add_open_tank((0, 0, 0), (0.5, 0.3, 0.5), DX)
    assert WallSystem(geo).min_distance == 0.0
    with pytest.raises(ValueError, match="min_distance"):
        WallSystem(geo, min_distance=0.6)


@pytest.mark.slow
def test_dam_break_3d_keeps_its_water_through_the_first_impacts():
    """The 3-D dam break at its default dx = 1/18 (cases/dam_break_3d.py, min_distance dx/4) to t = 0.85 s, past the
    impact on the box and the sheets along the side walls: no particle has left the tank (the case's domain, its
    footprint, removes and logs any that does) nor entered the box, and the rule acted (without it one left
    through the side wall y = 0 at t = 0.72 s; docs/walls.md). About 5 min on two threads, with packing."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "cases"))
    import dam_break_3d

    scene, _ = dam_break_3d.build()
    sim = scene.build()
    while sim.t < 0.85:
        sim.step()
    x = sim.positions
    assert sim.domain.removed == 0 and not np.any((x < 0) | (x > np.array(dam_break_3d.TANK)))
    assert dam_break_3d.escapes(sim) == (0, 0)
    assert sim.fluid.walls.stops[0] > 0

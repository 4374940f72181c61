"""Walls sliding with different velocities (`walls.motion.SlidingWalls`): every element at its own wall's velocity,
a vertex shared by two walls at the velocity that keeps both impermeable; and the lid-driven cavity at Re 100.

With vertex velocities only (elements the mean of their two vertices) a lid corner vertex at the lid's speed U
gives the side wall's corner element U/2 along its normal: without shifting, particles left through the right wall
just below the lid (1 by step 500, 6 by step 2000, 20 x 20 box); with it at rest they left at the top-left corner (2
by step 500), as they did with the rule here: there it is the suction corner's disorder, which wall-aware
shifting removes (tests/test_walls_shifting.py, docs/walls.md "Moving corners")."""
import numpy as np
import pytest

from sphcouple import Box, DensityDiffusion, LaminarViscosity, ParticleShifting, Scene
from sphcouple.interpolate import interpolate
from sphcouple.walls.geometry2d import WallGeometry
from sphcouple.walls.motion import SlidingWalls
from sphcouple.walls.surface import SurfaceGeometry
from sphcouple.walls.system import WallSystem

DX = 0.05  # 20 x 20 particles

# Ghia, Ghia & Shin (1982), J. Comput. Phys. 48:387, Re = 100: u(0.5, y) (Table I) and v(x, 0.5) (Table II), the
# points more than dx from the walls
GHIA_Y = np.array([0.8516, 0.7344, 0.6172, 0.5000, 0.4531, 0.2813, 0.1719, 0.1016, 0.0703, 0.0625])
GHIA_U = np.array([0.23151, 0.00332, -0.13641, -0.20581, -0.21090, -0.15662, -0.10150, -0.06434, -0.04775, -0.04192])
GHIA_X = np.array([0.9063, 0.8594, 0.8047, 0.5000, 0.2344, 0.2266, 0.1563, 0.0938, 0.0781, 0.0703, 0.0625])
GHIA_V = np.array([-0.16914, -0.22445, -0.24533, 0.05454, 0.17527, 0.17507, 0.16077, 0.12317, 0.10890, 0.10091,
                   0.09233])


def _lid_box():
    """The unit box and its lid's elements (the top wall, corners included)."""
    geo = WallGeometry().add_box((0, 0), (1, 1), DX).finish()
    return geo, geo.centres[:, 1] > 1.0 - 1e-9


def test_sliding_lid_corners():
    """Lid at U = (1, 0) on fixed side walls: every lid element slides at U (the corner ones too), every other
    element rests, no element moves along its normal, the lid's inner vertices move at U and its two corners rest.
    (The vertex mean with the corners at U gives the side walls' top elements U/2 along their normals; with the
    corners at rest the lid's corner elements U/2.)"""
    geo, lid = _lid_box()
    walls = WallSystem(geo, motion=SlidingWalls(geo, [(lid, (1.0, 0.0))]))
    walls.move_to(0.0)
    ev, vv = walls.evel[:, :2], walls.vvel[:, :2]
    assert np.array_equal(ev[lid], np.tile([1.0, 0.0], (lid.sum(), 1)))
    assert np.all(ev[~lid] == 0.0)
    assert np.abs(np.einsum("ij,ij->i", ev, geo.normals)).max() == 0.0
    top = geo.vertices[:, 1] > 1.0 - 1e-9
    corner = top & ((geo.vertices[:, 0] < 1e-9) | (geo.vertices[:, 0] > 1.0 - 1e-9))
    assert corner.sum() == 2 and np.all(vv[corner] == 0.0)
    assert np.allclose(vv[top & ~corner], [1.0, 0.0], rtol=0.0, atol=1e-15)
    assert np.all(vv[~top] == 0.0)


def test_flat_junction_and_rejections():
    """A belt in a flat floor: the vertex where it meets the resting floor moves at the mean of the two (the
    normals are parallel: only the normal components are fixed); at its corner with the side wall it rests. A part
    moving across its own elements, or two parts sharing an element, is refused."""
    geo = WallGeometry().add_box((0, 0), (1, 1), 0.25).finish()
    belt = (geo.centres[:, 1] < 1e-9) & (geo.centres[:, 0] < 0.5)
    _, vv, ev = SlidingWalls(geo, [(belt, (2.0, 0.0))])(0.0)
    at = {tuple(np.round(x, 9)): v for x, v in zip(geo.vertices, vv)}
    assert np.allclose(at[(0.25, 0.0)], [2.0, 0.0]) and np.allclose(at[(0.5, 0.0)], [1.0, 0.0])
    assert np.allclose(at[(0.0, 0.0)], [0.0, 0.0]) and np.allclose(at[(0.75, 0.0)], [0.0, 0.0])
    with pytest.raises(ValueError, match="moves across its own elements"):
        SlidingWalls(geo, [(belt, (1.0, 1.0))])
    with pytest.raises(ValueError, match="shares elements"):
        SlidingWalls(geo, [(belt, (1.0, 0.0)), (belt, (2.0, 0.0))])


def test_vertex_velocities_without_element_velocities_unchanged():
    """A motion that gives vertex velocities only keeps the elements at the mean of their two vertices."""
    geo, _ = _lid_box()
    vel = np.zeros_like(geo.vertices)
    vel[geo.vertices[:, 1] > 1.0 - 1e-9, 0] = 1.0
    walls = WallSystem(geo, motion=lambda t: (geo.vertices, vel))
    walls.move_to(0.0)
    assert np.array_equal(walls.evel[:, :2], 0.5 * (vel[geo.elements[:, 0]] + vel[geo.elements[:, 1]]))


def _centrelines(sim):
    """u(0.5, y) at GHIA_Y and v(x, 0.5) at GHIA_X (`interpolate`)."""
    u = interpolate(sim, np.stack([np.full(len(GHIA_Y), 0.5), GHIA_Y], axis=1))["velocity"][:, 0]
    v = interpolate(sim, np.stack([GHIA_X, np.full(len(GHIA_X), 0.5)], axis=1))["velocity"][:, 1]
    return u, v


def _cavity():
    """The Re = 100 lid-driven cavity, 20 x 20, wall-aware shifting, the lid's corners by `SlidingWalls`."""
    geo, lid = _lid_box()
    scene = Scene(2, DX, rho0=1.0, u_max=1.0, viscosity=LaminarViscosity(0.01),
                  density_diffusion=DensityDiffusion(0.1), shifting=ParticleShifting(),
                  walls=WallSystem(geo, motion=SlidingWalls(geo, [(lid, (1.0, 0.0))])))
    scene.add_fluid(Box((0.5 * DX, 0.5 * DX), (1 - 0.5 * DX, 1 - 0.5 * DX)), lattice="hexagonal")
    return scene.build()


@pytest.mark.slow  # with the compile of walled shifting, about 60 s of the default suite's 15 minutes
def test_lid_driven_cavity_short():
    """The cavity's first 1,000 steps keep every particle inside (wall-blind shifting: 11 outside by step 500):
    a short guard beside the 10,000-step run with the Ghia comparison (both `-m slow`)."""
    sim = _cavity()
    for _ in range(1000):
        sim.step()
    assert not ((sim.positions < 0.0) | (sim.positions > 1.0)).any()


@pytest.mark.slow
def test_lid_driven_cavity_re100():
    """10,000 steps (t = 15.2): 0 particles outside at every 500 steps (wall-blind shifting: 11 by step 500, 56 by
    step 10,000; no shifting: 2 by step 500, 16 by step 10,000); the centrelines averaged over the last 1,000 steps
    within 0.1 U of Ghia et al. (1982) (max |du| 0.071, |dv| 0.077 measured, the largest at the peaks nearest the
    walls: 20 particles across), the primary vortex turning clockwise on both (u > 0 under the lid, < 0 at
    mid-height; v < 0 near the right wall, > 0 near the left one); mean pressure within 3 rho0 U^2 of 0 (1.6
    measured: a shifting that pumped pressure at the walls reached 21). 44 s on one thread (load average 2 on 2
    cores)."""
    sim = _cavity()
    outside, profiles = [], []
    for step in range(1, 10001):
        sim.step()
        if step % 500 == 0:
            outside.append(int(np.count_nonzero(((sim.positions < 0.0) | (sim.positions > 1.0)).any(axis=1))))
        if step > 9000 and step % 100 == 0:
            profiles.append(_centrelines(sim))
    u = np.mean([q[0] for q in profiles], axis=0)
    v = np.mean([q[1] for q in profiles], axis=0)
    p = float(sim.pressure.mean())
    print(f"outside every 500 steps {outside}; max |u - Ghia| {np.abs(u - GHIA_U).max():.3f}, "
          f"max |v - Ghia| {np.abs(v - GHIA_V).max():.3f}, mean p {p:.3f}")
    assert max(outside) == 0
    assert np.abs(u - GHIA_U).max() < 0.1 and np.abs(v - GHIA_V).max() < 0.1
    assert u[0] > 0.1 and u[3] < -0.1 and v[0] < -0.1 and v[4] > 0.1
    assert abs(p) < 3.0


@pytest.mark.slow
def test_lid_driven_cube_keeps_its_particles():
    """The 3-D cavity: a unit cube of walls whose lid (z = 1) slides at U = (1, 0, 0) by `SlidingWalls` (its edge
    vertices, shared with the fixed side walls, at the velocity that keeps both impermeable), Re 100, wall-aware
    shifting, 800 particles (dx = 0.1): 0 particles outside at every 1,000 steps to 10,000 (t = 31), density
    within 5% of rho0 (1.7% measured). 19-24 minutes on one thread (111-142 ms a step)."""
    dx = 0.1
    geo = SurfaceGeometry().add_box((0, 0, 0), (1, 1, 1), dx).finish()
    lid = geo.centres[:, 2] > 1.0 - 1e-9
    scene = Scene(3, dx, rho0=1.0, u_max=1.0, viscosity=LaminarViscosity(0.01),
                  density_diffusion=DensityDiffusion(0.1), shifting=ParticleShifting(),
                  walls=WallSystem(geo, motion=SlidingWalls(geo, [(lid, (1.0, 0.0, 0.0))])))
    scene.add_fluid(Box((0.5 * dx,) * 3, (1 - 0.5 * dx,) * 3), lattice="hexagonal")
    sim = scene.build()
    outside = []
    for step in range(1, 10001):
        sim.step()
        if step % 1000 == 0:
            outside.append(int(np.count_nonzero(((sim.positions < 0.0) | (sim.positions > 1.0)).any(axis=1))))
    print(f"outside every 1000 steps {outside}; max |rho - 1| {np.abs(sim.density - 1.0).max():.4f}")
    assert max(outside) == 0
    assert np.abs(sim.density - 1.0).max() < 0.05

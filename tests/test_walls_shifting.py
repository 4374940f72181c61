"""Particle shifting with walls (`walls.shifting`): near a wall the shift is -C h^2 R_a with the packing residual
R_a = sum_b V_b grad w_ab - grad gamma_a, and the walls' kernel mass is no free surface.

Wall-blind (the fluid-only sum of Lind et al. 2012 everywhere) the first rows' truncated sum pushed particles into
the walls: a sloshing tank lost 6 particles by step 1000 and 11 by step 4000, a dam break 90 by t = 0.36 s
(docs/walls.md "Shifting at walls")."""
import numpy as np
import pytest

import sphcouple.fluid as fluid_module
from sphcouple import Box, DensityDiffusion, Gravity, LaminarViscosity, ParticleShifting, Scene
from sphcouple.packing import Packing
from sphcouple.walls.geometry2d import WallGeometry
from sphcouple.walls.surface import SurfaceGeometry
from sphcouple.walls.system import WallSystem

DX = 0.05  # 20 x 20 particles in the unit box
DX_3D = 0.1  # about 10 x 10 x 10 in the unit cube


def _box(depth=1.0, velocity=None, pressure=None, dim=2, **options):
    """A closed unit box (square, or cube: dim 3) of walls holding water up to `depth` on a hexagonal lattice
    (rho0 = 1, c0 = 10); velocity, pressure as in `Scene.add_fluid`, options go to `Scene`."""
    dx = DX if dim == 2 else DX_3D
    geo = (WallGeometry() if dim == 2 else SurfaceGeometry()).add_box((0,) * dim, (1,) * dim, dx).finish()
    scene = Scene(dim, dx, rho0=1.0, c0=10.0, walls=WallSystem(geo), **options)
    scene.add_fluid(Box((0.5 * dx,) * dim, (1 - 0.5 * dx,) * (dim - 1) + (min(depth, 1 - 0.5 * dx),)),
                    lattice="hexagonal", velocity=velocity, pressure=pressure)
    return scene


def _outside(sim):
    """Fluid particles outside the box's interior."""
    x = sim.positions
    return int(np.count_nonzero(((x < 0.0) | (x > 1.0)).any(axis=1)))


@pytest.mark.slow  # compiles walled shifting (about 25 s)
def test_packed_lattice_is_a_fixed_point_at_the_walls():
    """A lattice packed against its walls (max |R_a| h < 1e-4) is not moved there: every particle whose support a
    wall meets is shifted by less than 1e-3 dx (6.4e-5 dx measured; the wall-blind shift moves them up to 0.055 dx
    towards the walls, every step)."""
    sim = _box(shifting=ParticleShifting(), packing=Packing()).build()
    f = sim.fluid
    f.sort()
    f.apply_shifting()
    near = f.walls.gamma < 1.0
    assert near.sum() > 100
    assert np.linalg.norm(f.shift[near], axis=1).max() < 1e-3 * DX


def test_wall_is_no_free_surface():
    """Half-filled box, lattice as built: every particle of the bottom row is shifted (the wall-blind Shepard test
    took all 18 for a free surface and left them), no particle of the top row is (the free surface, the contact
    lines with the side walls included)."""
    sim = _box(depth=0.5, shifting=ParticleShifting()).build()
    f = sim.fluid
    f.sort()
    y = f.pos[:, 1].copy()
    f.apply_shifting()
    moved = np.linalg.norm(f.shift, axis=1)
    bottom, top = y < y.min() + 0.1 * DX, y > y.max() - 0.1 * DX
    assert bottom.sum() == top.sum() == 18
    assert (f.walls.gamma[top] < 1.0).sum() >= 2  # the contact lines are in the top row
    assert np.all(moved[bottom] > 0.0)
    assert np.all(moved[top] == 0.0)


def test_walled_scene_without_shifting_never_runs_it(monkeypatch):
    """No shifting named: its pass (and the walls' part of it, inlined there) is never called, so never compiled."""
    def forbidden(*args):
        raise AssertionError("the shifting pass was called in a scene without shifting")

    monkeypatch.setattr(fluid_module, "shifting_displacement", forbidden)
    sim = _box(depth=0.5, gravity=Gravity((0.0, -1.0)), viscosity=LaminarViscosity(1e-3),
               density_diffusion=DensityDiffusion(0.1)).build()
    for _ in range(3):
        sim.step()
    assert sim.fluid.shift is None


@pytest.mark.slow
@pytest.mark.parametrize("dim", [2, 3])
def test_sloshing_tank_keeps_its_particles(dim):
    """Half-filled closed box (hydrostatic at rest), g = 1, nu 1e-3, delta-SPH 0.1, the water thrown at the
    x = 1 wall at 0.5 (Froude 0.7 on the depth): it runs up to the lid and back. With shifting on, 0 particles
    outside after 10,000 steps (2-D: t = 15.5, 180 particles; 3-D: t = 31.8, 320 particles, 9 across), and
    no density more than 3% off rho0 (a pressure pump at the walls would compress the fluid; 0.5% measured in
    3-D). Wall-blind shifting (2-D): 6 outside by step 1000. About 30 s (2-D) and 7 minutes (3-D, 42 ms a
    step) on one shared thread."""
    up = np.eye(dim)[-1]
    scene = _box(depth=0.5, velocity=0.5 * np.eye(dim)[0], pressure=lambda x: 0.5 - x[:, -1], dim=dim,
                 gravity=Gravity(tuple(-up)), viscosity=LaminarViscosity(1e-3),
                 density_diffusion=DensityDiffusion(0.1), shifting=ParticleShifting())
    sim = scene.build()
    for _ in range(10000):
        sim.step()
    assert _outside(sim) == 0
    assert np.abs(sim.density - 1.0).max() < 0.03

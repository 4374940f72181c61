"""Shared set-up of the walled cases: a block of water at rest with hydrostatic pressure in a USAW tank."""
from sphcouple import Box, DensityDiffusion, Gravity, LaminarViscosity, Scene
from sphcouple.packing import Packing
from sphcouple.walls.system import WallSystem

RHO0, G = 1000.0, 9.81


def aligned(length, dx):
    """(rows, effective length) of a lattice aligned with the wall vertices: rows at dx, 2dx, ..., n dx own the
    strip up to (n + 1/2) dx, with n = round(length/dx - 1/2); ValueError for fewer than 2 rows (the length is
    never stretched to fit dx)."""
    n = int(round(length / dx - 0.5))
    if n < 2:
        raise ValueError(f"dx = {dx:g} leaves {n} particle rows in a length of {length:g} m; use dx <= {length / 2.5:g}")
    return n, (n + 0.5) * dx


def water_scene(geometry, dx, width, height, probes, u_max, nu=1e-6, delta=0.1, h_over_dx=1.3, packing="default",
                lattice=None, lower=None, coupling=None, periodic=None, periodic_axes=None, damping=None,
                motion=None, velocity=None, exclude=None):
    """Scene of the water block [dx/2, width] x [dx/2, height] (rows from dx; `width`, `height` from `aligned`;
    `lower` replaces the corner (dx/2, dx/2)) at rest with p = rho0 g (height - y), gravity, laminar viscosity nu,
    delta-SPH (None if delta is 0), the walls of `geometry` (finished), c0 = 10 u_max and an optional structure
    `coupling`. The block is a hexagonal lattice in 2-D (stable under pressure at h/dx 1.3) and a cubic one in 3-D
    (the close-packed layers of `Box.lattice` carried 0.59 of the hydrostatic force to a slab's face against 0.70
    on the cubic lattice, tests/test_interface_3d.py), packed against the walls (`sphcouple.packing.Packing()`
    unless `packing` says otherwise). In 3-D (`geometry.dim`)
    `width` is (x, y) of the block's upper corner and the vertical is z. `periodic`, `periodic_axes`, `damping` (a
    `DampingZone`): as `Scene`'s; `motion`: the walls' prescribed motion (`WallSystem`'s); `velocity`: the block's
    initial velocity (`Scene.add_fluid`'s; None: at rest); `exclude`: lattice points to leave out (an obstacle in
    the block, `Scene.add_fluid`'s)."""
    dim = geometry.dim
    if lattice is None:
        lattice = "hexagonal" if dim == 2 else "square"
    if packing == "default":
        packing = Packing()
    gravity = (0.0, -G) if dim == 2 else (0.0, 0.0, -G)
    scene = Scene(dim, dx, h_over_dx=h_over_dx, rho0=RHO0, u_max=u_max,
                  gravity=Gravity(gravity), viscosity=LaminarViscosity(nu),
                  density_diffusion=DensityDiffusion(delta) if delta else None,
                  walls=WallSystem(geometry, motion=motion),
                  packing=packing, coupling=coupling, probes=probes, periodic=periodic, periodic_axes=periodic_axes,
                  damping=damping)
    upper = (width, height) if dim == 2 else (*width, height)
    scene.add_fluid(Box(lower if lower is not None else (0.5 * dx,) * dim, upper),
                    velocity=velocity, pressure=lambda x: RHO0 * G * (height - x[:, -1]), lattice=lattice,
                    exclude=exclude)
    return scene

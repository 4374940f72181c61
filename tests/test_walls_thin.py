"""Thin walls: the far face of a structure thinner than the kernel support does not act through it
(`sphcouple.walls.visibility`), while the fluid round a convex corner of a thick body is still seen."""
import math

import numpy as np
import pytest
from test_walls_gamma2d import gamma_ref

from sphcouple import Box, DensityDiffusion, Gravity, LaminarViscosity, Scene
from sphcouple.eos import Tait
from sphcouple.fluid import FluidSystem
from sphcouple.kernels import KERNELS, make_kernel
from sphcouple.walls import gamma2d as g2
from sphcouple.walls.geometry2d import WallGeometry
from sphcouple.walls.system import WallSystem

DX, H_OVER_DX = 1.0, 1.3
PLATE_HALF = 12.0  # the plate spans y in [-12, 12] dx
END_MARGIN = 6.0  # particles within 4h of an end see vertices that see the end (vertex gamma, Shepard p)
COLUMNS = (0.5, 1.0, 1.75, 2.5, 3.5, 4.5)  # distances of the particle columns from a face, dx


def _evaluate(geometry, points, kernel):
    """gamma, acceleration, density rate, packing residual R_a = m_a - grad gamma_a and wall-shear factor of
    fluid particles at `points` (in their given order) next to `geometry`: the full wall machinery, gravity,
    viscosity, a linear pressure field and a shear flow."""
    eos = Tait(1.0, 20.0)
    n = len(points)
    x, y = points[:, 0], points[:, 1]
    p = 5.0 + 0.3 * x + 0.2 * y
    vel = np.stack([0.2 * y + 0.05 * np.sin(3.1 * x + 1.7 * y), 0.1 * np.sin(x) + 0.05 * np.cos(2.3 * y)], axis=1)
    rho = eos.density(p)
    walls = WallSystem(geometry.finish())
    f = FluidSystem(2, DX, H_OVER_DX * DX, make_kernel(kernel), eos, points, vel, rho, rho * DX**2,
                    (False, False), np.zeros(2), np.ones(2), gravity=Gravity((0.0, -9.81)),
                    viscosity=LaminarViscosity(0.05), walls=walls)
    f.sort()
    f.compute_acceleration(f.vel, f.rho)
    f.compute_density_rate(f.pos, f.vel, f.rho)
    R = np.zeros((n, 2))
    walls.packing_residual(f, f.mass / f.rho, R)
    order = np.argsort(f.ids)
    return {"gamma": walls.gamma[order], "acc": f.acc[order, :2], "drho": f.drho[order], "R": R[order],
            "shear": walls.shear[order]}, walls


def _columns(x_face, side, ys):
    xs = [x_face + side * d for d in COLUMNS]
    return np.array([(x, y) for x in xs for y in ys])


@pytest.mark.parametrize("kernel", sorted(KERNELS))
@pytest.mark.parametrize("thickness, sides", [(2.0, ("left", "right")), (1.0, ("left",)), (0.5, ("left",))])
def test_thin_plate_faces_act_alone(kernel, thickness, sides):
    """A plate (closed rectangle) 2 dx thick with fluid on both sides, or 1 and 0.5 dx thick with fluid on the
    left (thinner than 2h - dx, fluid on both sides would interact directly): next to each wetted face, gamma,
    R_a = m_a - grad gamma_a (vertex and element first moments), the wall-shear factor, dv/dt and drho/dt equal,
    to 1e-12, those of the same particles next to that face alone (an open polyline reaching 6 dx beyond the
    plate's ends), more than 4h from the plate's ends; the all-element gamma (straight-ray divergence theorem,
    far face included) would not."""
    t = thickness * DX
    ys = np.arange(-PLATE_HALF + 0.5, PLATE_HALF, 1.0) * DX
    pts = {"left": _columns(0.0, -1.0, ys), "right": _columns(t, 1.0, ys)}
    both, w = _evaluate(WallGeometry().add_box((0.0, -PLATE_HALF), (t, PLATE_HALF), DX, fluid_inside=False),
                        np.concatenate([pts[k] for k in sides]), kernel)
    reach = PLATE_HALF + 6.0
    faces = {"left": [(0.0, -reach), (0.0, reach)], "right": [(t, reach), (t, -reach)]}
    segs = np.stack([w.ep0[:, :2], w.ep1[:, :2]], axis=1)
    start = 0
    for name in sides:
        alone, _ = _evaluate(WallGeometry().add_polyline(faces[name], DX), pts[name], kernel)
        mine = slice(start, start + len(pts[name]))
        start += len(pts[name])
        mid = np.abs(pts[name][:, 1]) < PLATE_HALF - END_MARGIN
        for key, ref in alone.items():
            got, ref = both[key][mine][mid], ref[mid]
            scale = max(1.0, np.abs(ref).max())
            assert np.abs(got - ref).max() <= 1e-12 * scale, (name, key, np.abs(got - ref).max(), scale)
        first = mid & np.isclose(np.abs(pts[name][:, 0] - (t if name == "right" else 0.0)), 0.5 * DX)
        unfiltered = g2.gamma(make_kernel(kernel).kind, H_OVER_DX * DX, pts[name][first], segs, w.enorm[:, :2])
        assert np.abs(unfiltered - alone["gamma"][first]).min() > 1e-10 * (2.0 / thickness) ** 8


def _connected_mass(a, h, fluid, n=1201):
    """Kernel mass (Wendland C2) of the fluid that r_a reaches inside its support without crossing a wall:
    flood fill of a raster of the disc, midpoint cubature (error ~5e-4)."""
    from scipy import ndimage

    from sphcouple.kernels import kernel_values

    kernel = make_kernel("wendland_c2")
    x = np.linspace(-2 * h, 2 * h, n)
    X, Y = np.meshgrid(x + a[0], x + a[1], indexing="ij")
    r = np.hypot(X - a[0], Y - a[1])
    wet = fluid(X, Y) & (r < 2 * h)
    label, _ = ndimage.label(wet)
    mine = label == label[np.unravel_index(np.argmin(np.where(wet, r, np.inf)), r.shape)]
    w = kernel.norm(2, h) * kernel_values(kernel.kind, (r / h).ravel()).reshape(r.shape)
    return (w * mine).sum() * (x[1] - x[0]) ** 2, (w * wet).sum() * (x[1] - x[0]) ** 2


def test_gamma_is_the_connected_kernel_mass_near_a_plate_end():
    """Near the end of a plate 1 dx thick, gamma is the kernel mass of the fluid connected to r_a inside the
    support: the far side is left out until the plate's far corner enters the support (y > 9.88 dx here; the far
    side is then reached round the end and counted), on the left face, above the end cap and by the far face."""
    t, top, h = 1.0, PLATE_HALF, H_OVER_DX * DX
    pts = np.array([(-0.5, 9.5), (-0.5, 9.8), (-0.5, 10.0), (-0.5, 11.0), (-0.3, 12.3), (0.5, 12.4), (2.3, 11.0)])
    got, _ = _evaluate(WallGeometry().add_box((0.0, -top), (t, top), DX, fluid_inside=False), pts, "wendland_c2")
    outside_plate = lambda X, Y: ~((X > 0) & (X < t) & (np.abs(Y) < top))  # noqa: E731
    hidden_some = False
    for a, g in zip(pts, got["gamma"]):
        connected, every = _connected_mass(a, h, outside_plate)
        assert abs(g - connected) < 1.5e-3, (a, g, connected, every)
        hidden_some |= every - connected > 1e-2
    assert hidden_some


@pytest.mark.parametrize("body", ["step", "box"])
def test_convex_corner_hides_nothing(body):
    """Round the convex corner of a thick body (a step: body x > 0, y < 0; or a 10 dx box obstacle) nothing is
    hidden: every fluid particle's gamma is the all-element value, and at (0.5, 0.5) dx -- behind the step's left
    face, whose fluid is reached round the corner -- it equals the ray cubature of the kernel over the fluid."""
    L = 10.0 * DX
    geo = WallGeometry()
    if body == "step":
        geo.add_polyline([(0.0, -L), (0.0, 0.0), (L, 0.0)], DX)
    else:
        geo.add_box((0.0, -L), (L, 0.0), DX, fluid_inside=False)
    scene = Scene(2, DX, rho0=1.0, c0=10.0, walls=WallSystem(geo.finish()))
    scene.add_fluid(Box((-L + 3 * DX, -L + 3 * DX), (0.0, L - 3 * DX)))
    scene.add_fluid(Box((0.0, 0.0), (L - 3 * DX, L - 3 * DX)))
    sim = scene.build()
    f, w = sim.fluid, sim.fluid.walls
    segs = np.stack([w.ep0[:, :2], w.ep1[:, :2]], axis=1)
    kind, h = f.kernel.kind, f.h
    assert np.abs(w.gamma - g2.gamma(kind, h, f.pos[:, :2], segs, w.enorm[:, :2])).max() <= 1e-14
    a = int(np.flatnonzero(np.all(np.isclose(f.pos[:, :2], 0.5 * DX), axis=1))[0])
    assert w.flags[a] == 1  # behind the left face: the rule ran, and kept it
    ref = gamma_ref(kind, h, f.pos[a, :2], segs, lambda x: not (x[0] > 0 and x[1] < 0))
    assert abs(w.gamma[a] - ref) <= 1e-10 * ref


def _fin_tank(thickness, dx=0.01):
    """A tank whose floor carries a fin (one polyline: left wall, floor, fin up and down, floor, right wall),
    water on both sides of the fin, both columns thrown at it."""
    W, fin_x, fin_h, g = 0.3, 0.14, 0.2, 9.81
    x1 = fin_x + thickness
    geo = WallGeometry().add_polyline([(0.0, 0.3), (0.0, 0.0), (fin_x, 0.0), (fin_x, fin_h), (x1, fin_h),
                                       (x1, 0.0), (W, 0.0), (W, 0.3)], dx).finish()
    scene = Scene(2, dx, rho0=1000.0, u_max=math.sqrt(2 * g * 0.15) + 0.5, gravity=Gravity((0.0, -g)),
                  viscosity=LaminarViscosity(1e-6), density_diffusion=DensityDiffusion(), walls=WallSystem(geo))
    for lo, hi, level, u in (((0.0, 0.0), (fin_x, 0.15), 0.15, 0.5), ((x1, 0.0), (W, 0.08), 0.08, -0.5)):
        scene.add_fluid(Box(lo, hi), velocity=(u, 0.0), pressure=lambda x, H=level: 1000.0 * g * (H - x[:, 1]))
    return scene, fin_x + 0.5 * thickness


def test_fluid_stays_on_its_side_of_a_thin_fin():
    """Water thrown at both faces of a fin 2 dx thick for 300 steps: no particle crosses it, and the forces on the
    walls balance the fluid's momentum change, sum_s F_s = -sum_a m_a (dv_a/dt - g), to 1e-12 of sum |F_s|."""
    scene, middle = _fin_tank(2 * 0.01)
    sim = scene.build()
    f = sim.fluid
    side0 = np.empty(f.n, dtype=bool)
    side0[f.ids] = f.pos[:, 0] < middle
    assert f.walls.flags.sum() > 0  # particles next to the fin see its far face: the visibility test runs
    for _ in range(300):
        sim.step()
        assert f.pos[:, 1].min() > 0.0
    side = np.empty(f.n, dtype=bool)
    side[f.ids] = f.pos[:, 0] < middle
    assert np.count_nonzero(side != side0) == 0
    forces = f.walls.force[:, :2]
    momentum = (f.mass[:, None] * (f.acc[:, :2] - np.array(f.gravity.g))).sum(axis=0)
    assert np.abs(forces.sum(axis=0) + momentum).max() <= 1e-12 * np.abs(forces).sum()


def test_wall_thinner_than_the_fluid_reach_is_rejected():
    """A fin 1 dx thick with water on both sides: fluid particles 2 dx apart across it would interact (the
    fluid-fluid sums reach 2h = 2.6 dx): the scene says so when it is built."""
    scene, _ = _fin_tank(0.01)
    with pytest.raises(ValueError, match="thinner than"):
        scene.build()

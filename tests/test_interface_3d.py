"""The SPH-structure interface in 3-D: the maps between a hexahedral or tetrahedral mesh's wetted boundary and the
vertex particles and triangles the walls lay on it (`SurfaceGeometry.add_mesh_boundary`), alone, then an elastic
slab standing in a small tank of water at rest, coupled (interface.StructureCoupling, the same code as in 2-D)."""
import functools
import sys
from pathlib import Path

import numpy as np
import pytest
import skfem

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "cases"))
from _water_column import G, RHO0, water_scene  # noqa: E402
from fem import GeneralizedAlpha, LinearElastic, Structure  # noqa: E402
from interface import StructureCoupling  # noqa: E402
from interface.structure_coupling import _surface_in_walls  # noqa: E402
from sphcouple.probes import MaxSpeed  # noqa: E402
from sphcouple.walls.surface import SurfaceGeometry  # noqa: E402

MAT = LinearElastic.from_young(rho=1100.0, E=1e7, nu=0.3)


# --- the maps alone --------------------------------------------------------------------------------------------
def _body(kind, warp):
    """A 0.3 x 0.2 x 0.25 box of 2 x 2 x 2 hexahedra (or their tetrahedra), sheared (an affine map: flat
    parallelogram faces) or also warped (bilinear, non-planar hexahedron faces); boundary "wet" all but the base."""
    m = skfem.MeshHex.init_tensor(np.linspace(0, 0.3, 3), np.linspace(0, 0.2, 3), np.linspace(0, 0.25, 3))
    if kind == "tet":
        m = m.to_meshtet()
    p = m.p.copy()
    p[0] += 0.2 * p[2] + 0.1 * p[1]
    if warp:
        p[1] += 0.3 * p[0] * p[2]
    return type(m)(p, m.t).with_boundaries({"wet": lambda x: x[2] > 1e-9, "base": lambda x: x[2] < 1e-9})


@functools.lru_cache(maxsize=None)
def _laid_once(kind, order, warp):
    s = Structure(_body(kind, warp), MAT, order=order, clamps="base")
    geo = SurfaceGeometry().add_mesh_boundary(s.mesh, "wet", 0.07).finish()
    return s, geo, _surface_in_walls(s.wetted("wet"), "wet", geo, 1e-9)[2]


def _laid(kind, order, warp=False):
    """(structure at rest, geometry, map): the walls' triangles (dx 0.07) on the body's wet boundary and their
    InterfaceMap (built once per body: the Q2 structures take seconds to assemble)."""
    s, geo, m = _laid_once(kind, order, warp)
    s.u, s.v = np.zeros(s.N), np.zeros(s.N)
    return s, geo, m


def _node_positions(s):
    """(N,) the coordinate of every dof's node along that dof's own direction, and each dof's direction."""
    comp = np.zeros(s.N, dtype=np.int64)
    b = s.basis
    for dofs in (b.nodal_dofs, b.edge_dofs, b.facet_dofs, b.interior_dofs):
        if dofs.size:
            comp[dofs.reshape(3, -1)] = np.arange(3)[:, None]
    return b.doflocs[comp, np.arange(s.N)], comp


CASES = [("hex", 1), ("hex", 2), ("tet", 1), ("tet", 2)]


@pytest.mark.parametrize("kind, order", CASES)
def test_conservative_loads_sum_and_moment(kind, order):
    """Random forces on the walls' triangles: the nodal loads sum to sum F_s to 1e-12 and their moment about a
    point equals that of F_s at the triangles' centroids (affine faces) to 1e-12, relative."""
    s, geo, m = _laid(kind, order)
    wall = np.flatnonzero(geo.wall_id == 0)
    assert m.n_elements == len(wall) > 4 * s.wetted("wet").n_facets  # the walls split every facet
    rng = np.random.default_rng(order)
    F = rng.standard_normal((len(wall), 3)) + np.array([3.0, -1.0, 2.0])
    f = m.nodal_loads(F)
    x, comp = _node_positions(s)
    total = np.bincount(comp, weights=f, minlength=3)
    assert np.abs(total - F.sum(axis=0)).max() <= 1e-12 * np.abs(F).sum()
    about = np.array([0.7, -0.4, 1.1])
    arms = geo.corners()[wall].mean(axis=1) - about
    expected = np.cross(arms, F).sum(axis=0)
    assert np.abs(s.wetted("wet").load_moment(f, about) - expected).max() <= 1e-12 * np.abs(expected).max()
    # the same identity with the nodes displaced, forces at the mean points of the deformed sub-elements
    s.u = 1e-2 * rng.standard_normal(s.N)
    moved = np.cross(m.moment_points() - about, F).sum(axis=0)
    assert np.abs(s.wetted("wet").load_moment(f, about) - moved).max() <= 1e-12 * np.abs(moved).max()
    assert np.abs(moved - expected).max() > 1e-6 * np.abs(expected).max()  # the displacement mattered


@pytest.mark.parametrize("kind, order", CASES)
@pytest.mark.parametrize("warp", [False, True], ids=["affine", "warped"])
def test_consistent_positions_follow_a_rigid_motion_exactly(kind, order, warp):
    """u = (R - I) X + c at the nodes: the vertex particles land on R x_v + c, v = w x X + c' gives w x x_v + c',
    to 1e-12 of the motion (also on warped bilinear faces, and the map finds the walls' vertices where they are)."""
    s, geo, m = _laid(kind, order, warp)
    fw = geo.facet_weights("wet")
    xv = geo.vertices[fw.vertices]
    assert np.abs(m.reference - xv).max() <= 1e-12
    a = 0.4
    R = np.array([[np.cos(a), -np.sin(a), 0.0], [np.sin(a), np.cos(a), 0.0], [0.0, 0.0, 1.0]])
    R = R @ np.array([[1.0, 0.0, 0.0], [0.0, np.cos(0.3), -np.sin(0.3)], [0.0, np.sin(0.3), np.cos(0.3)]])
    c, w, c2 = np.array([0.05, -0.02, 0.1]), np.array([0.3, -1.0, 0.7]), np.array([1.0, 2.0, -0.5])
    X, comp = s.basis.doflocs.T, _node_positions(s)[1]
    s.u = ((X @ (R - np.eye(3)).T) + c)[np.arange(s.N), comp]
    s.v = (np.cross(w, X) + c2)[np.arange(s.N), comp]
    assert np.abs(m.reference + m.values(s.u) - (xv @ R.T + c)).max() <= 1e-12
    assert np.abs(m.values(s.v) - (np.cross(w, xv) + c2)).max() <= 1e-12


@pytest.mark.parametrize("kind", ["hex", "tet"])
def test_one_force_per_facet_and_its_moment(kind):
    """WettedBoundary.apply_facet_forces in 3-D (a force per whole facet, `layout(1)`): loads sum to the forces and
    carry their moment at the facets' centroids (affine faces), to 1e-12."""
    s = Structure(_body(kind, False), MAT, order=1, clamps="base")
    w = s.wetted("wet")
    F = np.random.default_rng(5).standard_normal((w.n_facets, 3))
    w.apply_facet_forces(F)
    total = np.bincount(_node_positions(s)[1], weights=s.f_facets, minlength=3)
    assert np.abs(total - F.sum(axis=0)).max() <= 1e-12 * np.abs(F).sum()
    centroids = w.reference_coordinates(1).mean(axis=1)  # the corners' mean: the centroid of a parallelogram too
    expected = np.cross(centroids, F).sum(axis=0)
    assert np.abs(w.load_moment(s.f_facets, np.zeros(3)) - expected).max() <= 1e-12 * np.abs(expected).max()


def test_walls_of_another_boundary_are_refused():
    """A wall laid on other facets than the wetted boundary's is not taken for it."""
    s = Structure(_body("hex", False), MAT, order=1, clamps="base")
    geo = SurfaceGeometry().add_mesh_boundary(s.mesh, "base", 0.07, name="wet").finish()
    with pytest.raises(ValueError, match="is not the wetted boundary 'wet'"):
        _surface_in_walls(s.wetted("wet"), "wet", geo, 1e-9)
    with pytest.raises(ValueError, match="no mesh boundary named 'slab'"):
        _surface_in_walls(s.wetted("wet"), "slab", geo, 1e-9)


# --- a slab standing in a tank of water ------------------------------------------------------------------------
WATER, THICK, WIDTH, HEIGHT, DEPTH = 0.2, 0.1, 0.3, 0.3, 0.2  # water length (x), slab thickness, width, height (m)


def slab_in_tank(dx, E=1e7, scheme="explicit", order=2, lattice="square", packing=None, motion=None, damping=None,
                 **options):
    """(scene, coupling, water depth): a slab [0.2, 0.3] x [0, 0.3] x [0, 0.3] (Q`order` hexahedra, 2 x 3 x 3, linear
    elastic, rho 1100, nu 0.3, clamped at its base, its weight on) across an open tank [0, 0.4] x [0, 0.3] x [0, 0.35]
    (its ends against the tank's side walls), water at rest on one side up to the lattice row nearest 0.2 m (a cubic
    lattice aligned with the walls' vertices, unpacked unless `packing` is "default" or a `Packing`); the slab's
    faces but its base and ends are the wetted boundary
    (`SurfaceGeometry.add_mesh_boundary`). Window: about three fluid steps, generalised-alpha (rho_inf 0.5).
    `motion(geometry)` makes the walls' own motion (a piston); `damping` a damping zone."""
    x0, x1, tol = WATER, WATER + THICK, 1e-9
    mesh = skfem.MeshHex.init_tensor(np.linspace(x0, x1, 3), np.linspace(0.0, WIDTH, 4), np.linspace(0.0, HEIGHT, 4))
    mesh = mesh.with_boundaries({"wet": lambda x: (x[2] > tol) & (x[1] > tol) & (x[1] < WIDTH - tol),
                                 "base": lambda x: x[2] < tol})
    slab = Structure(mesh, LinearElastic.from_young(1100.0, E, 0.3), order=order, clamps="base", gravity=(0.0, 0.0, -G))
    u_max = np.sqrt(2 * G * DEPTH)
    window = 3 * 0.25 * 1.3 * dx / (10 * u_max)
    link = StructureCoupling(slab.wetted("wet"), dx, window, integrator=GeneralizedAlpha(slab, window, 0.5),
                             scheme=scheme, **options)
    geo = (SurfaceGeometry().add_open_tank((0.0, 0.0, 0.0), (x1 + 0.1, WIDTH, 0.35), dx, name="tank")
           .add_mesh_boundary(mesh, "wet", dx).finish())
    depth = (round(DEPTH / dx - 0.5) + 0.5) * dx
    scene = water_scene(geo, dx, (x0 - 0.5 * dx, WIDTH - 0.5 * dx), depth, [MaxSpeed()], u_max=u_max, packing=packing,
                        lattice=lattice, coupling=link, motion=motion(geo) if motion else None, damping=damping)
    return scene, link, depth


def _run(dx, duration, **options):
    """Build `slab_in_tank` and run it `duration` seconds (a negative duration: that many windows)."""
    scene, link, depth = slab_in_tank(dx, **options)
    sim = scene.build()
    sim.run(duration if duration > 0 else -duration * link.window, probe_every=link.window)
    return sim, link, depth, {k: np.asarray(v) for k, v in sim.probe_history.items()}


@pytest.mark.parametrize("scheme", ["explicit", "iqn-ils"])
def test_slab_balance_every_window(scheme):
    """Every window: nodal loads = sum of mean F_s = -(force of the slab's elements on the fluid, from the fluid's
    momentum) to 1e-12 of the force scale, component by component; the moments of the loads and of F_s about the
    clamp agree to 1e-12; implicit windows iterate; the walls ride on the mesh."""
    options = {} if scheme == "explicit" else {"tolerance": 1e-6, "max_iterations": 30}
    sim, link, _, h = _run(0.0333, -3, E=1e6, scheme=scheme, **options)
    assert len(h["t"]) == 4
    scale = np.abs(np.stack([h[f"fluid_force_{d}"] for d in "xyz"])).max()
    assert scale > 30.0  # the water's push on the slab: rho g H^2 W / 2 = 69 N, 0.64 of it at the start here
    for d in "xyz":
        assert np.abs(h[f"mesh_load_{d}"] - h[f"fluid_force_{d}"]).max() <= 1e-12 * scale
        assert np.abs(h[f"fluid_force_{d}"] + h[f"wall_force_on_fluid_{d}"]).max() <= 1e-12 * scale
    moments = np.stack([h[f"moment_fluid_{d}"] for d in "xyz"])
    assert np.abs(np.stack([h[f"moment_mesh_{d}"] for d in "xyz"]) - moments).max() <= 1e-12 * np.abs(moments).max()
    walls = sim.fluid.walls
    if scheme == "iqn-ils":
        assert h["coupling_iterations"][1:].min() >= 2
        m = link._map
        end = m.reference + m.values(link.structure.u)
        moved = np.abs(end - m.reference).max()
        assert moved > 1e-7  # the slab has moved
        assert np.abs(walls.vpos[link._vertices] - end).max() <= 1e-5 * moved  # to the coupling tolerance
    others = np.setdiff1d(np.arange(len(walls.vpos)), link._vertices)
    assert np.array_equal(walls.vpos[others], walls.geometry.vertices[others])


def test_slab_balance_beside_a_piston_and_a_damping_zone():
    """A piston at the tank's far end (its floor and side walls moving with it up to x = 0.1) and a damping zone over
    the water beside the coupled slab: the walls' motion keeps moving the vertex particles off the slab (exactly
    as `Piston` gives them), the slab's follow their path over the window, and the balance holds every window to
    1e-12 with the momentum the damping zone took out left aside (`FluidSystem.damping_impulse`, which is not
    zero)."""
    from sphcouple import DampingZone, Piston
    from sphcouple.waves import paddle_signal

    signal = paddle_signal(0.02, 0.2)
    sim, link, _, h = _run(0.0333, -3, E=1e6, motion=lambda geo: Piston(geo, 0.1, signal),
                           damping=DampingZone(0.05, 0.15, rate=20.0))
    scale = np.abs(np.stack([h[f"fluid_force_{d}"] for d in "xyz"])).max()
    for d in "xyz":
        assert np.abs(h[f"mesh_load_{d}"] - h[f"fluid_force_{d}"]).max() <= 1e-12 * scale
        assert np.abs(h[f"fluid_force_{d}"] + h[f"wall_force_on_fluid_{d}"]).max() <= 1e-12 * scale
    assert np.abs(sim.fluid.damping_impulse).max() > 1e-3 * scale * sim.t
    walls = sim.fluid.walls
    others = np.setdiff1d(np.arange(len(walls.vpos)), link._vertices)
    expected = Piston(walls.geometry, 0.1, signal)(sim.t)[0]
    assert np.abs(walls.vpos[others] - expected[others]).max() <= 1e-15
    assert np.abs(walls.vpos[others, 0] - walls.geometry.vertices[others, 0]).max() > 1e-4
    assert np.abs(walls.vpos[link._vertices] - link._end[0]).max() <= 1e-15  # the slab's: at its path's end


def test_a_wall_motion_that_moves_the_structure_is_refused():
    """A piston whose floor motion runs under the slab (x_far beyond it) would move the structure's vertex
    particles, which the coupling sets: attach refuses it when it moves them at the start, and the first step
    that moves them does when a ramp holds it still at the start; a scene built a second time is refused."""
    from sphcouple import Piston
    from sphcouple.waves import paddle_signal

    scene, _, _ = slab_in_tank(0.0333, motion=lambda geo: Piston(geo, 0.4, lambda t: (0.01, 0.0)))
    with pytest.raises(ValueError, match="moves the structure's vertex particles"):
        scene.build()
    scene, _, _ = slab_in_tank(0.0333, motion=lambda geo: Piston(geo, 0.4, paddle_signal(0.02, 0.2, ramp=0.4)))
    sim = scene.build()
    with pytest.raises(ValueError, match=r"moves the structure's vertex particles \(at t = "):
        sim.step()
    with pytest.raises(ValueError, match="already follow this structure coupling"):
        scene.build()


def test_slab_snapshot(tmp_path):
    """The coupled slab writes its deformed surface (the 42 boundary quads of its 2 x 3 x 3 hexahedra, at X + u)."""
    import h5py

    from sphcouple.output import ResultWriter

    _, link, _ = slab_in_tank(0.0333, order=1)
    link.structure.u[:] = 1e-3
    with ResultWriter(tmp_path, "slab", {}, dim=3) as writer:
        link.write_snapshot(writer, 0.0)
    with h5py.File(tmp_path / "fields" / "mesh_000000.h5") as f:
        assert f["cells_quad"].shape == (2 * (2 * 3 + 3 * 3 + 2 * 3), 4)
        assert np.allclose(f["points"][:], link.structure.mesh.p.T + 1e-3)


def _hydrostatic_run(dx, duration):
    """A stiff slab (E = 1e10, Q1) in the tank at rest, packed, for `duration`: the mean x loads over the second
    half on the slab and on the tank's wall x = 0 opposite it (a rigid wall of the same area and corners), both over
    rho g H^2 W / 2, the same ratio for the particle layer's force rho g (H - dx/2)^2 (W - dx) / 2 (the fluid fills
    [dx/2, H] above the floor and [dx/2, W - dx/2] between the tank's side walls: the traction the 3-D side walls
    carry, docs/walls.md), the slab's largest displacement and the water's largest speed."""
    scene, link, depth = slab_in_tank(dx, E=1e10, order=1, packing="default")
    sim = scene.build()
    geo = sim.fluid.walls.geometry
    sim.probes.append(_WallForce(np.flatnonzero((geo.wall_id == 0) & (geo.normals[:, 0] > 0.9))))
    sim.run(duration, probe_every=link.window)
    h = {k: np.asarray(v) for k, v in sim.probe_history.items()}
    late, hydro = h["t"] > duration / 2, RHO0 * G * depth ** 2 / 2 * WIDTH
    layer = (depth - 0.5 * dx) ** 2 / depth ** 2 * (WIDTH - dx) / WIDTH
    slab, wall = h["fluid_force_x"][late].mean() / hydro, -h["wall_x"][late].mean() / hydro
    return slab, wall, layer, np.abs(link.structure.u).max(), h["umax"].max()


class _WallForce:
    """Probe `wall_x`: the x force the fluid puts on the given wall elements."""

    def __init__(self, elements):
        self.elements = elements

    def sample(self, sim):
        """The x component of the sum of their F_s."""
        return {"wall_x": float(sim.fluid.walls.force[self.elements, 0].sum())}


@pytest.mark.slow
def test_stiff_slab_takes_the_hydrostatic_load_coarse():
    """Water at rest against a stiff slab, H/dx = 6.5 (240 particles), packed, 0.1 s: the mean load on the slab over
    the second half is 0.708 of rho g H^2 W / 2 and 0.935 of the particle layer's force (the rigid wall opposite
    0.998 of it; measured 2026-12-17): within 10% of the layer's force at this coarse resolution. The slab stays
    put (below 1e-5 m) and the water at rest (below 0.1 m/s)."""
    slab, _, layer, u, speed = _hydrostatic_run(0.0333, 0.1)
    assert abs(slab / layer - 1.0) <= 0.1
    assert u < 1e-5 and speed < 0.1


@pytest.mark.slow
def test_stiff_slab_takes_the_hydrostatic_load():
    """The same at H/dx = 16.5 (5,520 particles, packed, about 5 min on one thread): the slab's load is within 2% of
    the particle layer's hydrostatic force rho g (H - dx/2)^2 (W - dx) / 2 (0.993 measured, 2026-12-17; the rigid
    wall opposite 0.994) and within 1% of the rigid wall's: the coupled stiff slab takes what a rigid wall of the
    3-D walls takes. Against rho g H^2 W / 2 it is 0.895: the strips [0, dx/2] above the floor and along the side
    walls carry no force, the first-order deficit in dx/H the side walls have (docs/walls.md). Unpacked the slab
    took 0.921 of the layer's force. The water's largest speed stays below 0.2 m/s (0.16 measured: the 3-D tank at
    rest is not still yet, docs/walls.md)."""
    slab, wall, layer, u, speed = _hydrostatic_run(0.0125, 0.1)
    assert abs(slab / layer - 1.0) <= 0.02
    assert abs(slab - wall) <= 0.01
    assert u < 1e-5 and speed < 0.2

"""3-D wall geometry (sphcouple.walls.surface) and its set-up checks (sphcouple.walls.surface_fit)."""
import math

import meshio
import numpy as np
import pytest
import skfem

from sphcouple.walls import surface_fit as sf
from sphcouple.walls.surface import SurfaceGeometry

LOWER, UPPER = (0.0, 0.0, 0.0), (1.0, 0.7, 0.45)


def edge_table(g):
    """(undirected edges (E, 2), their element count (E,), all element edge lengths (3M,))."""
    e = g.elements
    keys = np.sort(np.concatenate([e[:, [0, 1]], e[:, [1, 2]], e[:, [2, 0]]]), axis=1)
    edges, counts = np.unique(keys, axis=0, return_counts=True)
    c = g.corners()
    lengths = np.linalg.norm(c - np.roll(c, -1, axis=1), axis=2).ravel()
    return edges, counts, lengths


def assert_closed(g, volume=None):
    """Every edge in exactly two elements, once each way; sum of A n = 0; the divergence-theorem volume (normals
    into the fluid: positive for an obstacle) = volume, if given."""
    e = g.elements
    directed = np.concatenate([e[:, [0, 1]], e[:, [1, 2]], e[:, [2, 0]]])
    _, counts, _ = edge_table(g)
    assert np.all(counts == 2)
    assert len(np.unique(directed, axis=0)) == len(directed)
    assert np.abs((g.areas[:, None] * g.normals).sum(axis=0)).max() < 1e-12
    if volume is not None:
        v = np.sum(g.areas * np.einsum("ij,ij->i", g.centres, g.normals)) / 3.0
        assert v == pytest.approx(volume, rel=1e-12, abs=1e-12)


def lattice(lower, upper, dx):
    axes = [np.arange(lo + dx / 2, hi, dx) for lo, hi in zip(lower, upper)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)


def min_angles(g):
    c = g.corners()
    out = []
    for j in range(3):
        u, w = c[:, (j + 1) % 3] - c[:, j], c[:, (j + 2) % 3] - c[:, j]
        out.append(np.degrees(np.arccos(np.einsum("ij,ij->i", u, w)
                                        / (np.linalg.norm(u, axis=1) * np.linalg.norm(w, axis=1)))))
    return np.min(out, axis=0)


# --- structured surfaces ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("fluid_inside", [True, False])
def test_box_closed_conforming_with_normals_into_the_fluid(fluid_inside):
    dx = 0.1
    g = SurfaceGeometry().add_box(LOWER, UPPER, dx, fluid_inside=fluid_inside).finish()
    volume = 1.0 * 0.7 * 0.45
    assert_closed(g, -volume if fluid_inside else volume)
    assert g.areas.sum() == pytest.approx(2 * (0.7 + 0.45 + 0.7 * 0.45), rel=1e-14)
    assert np.array_equal(g.measures, g.areas)
    inward = np.einsum("ij,ij->i", g.normals, np.array([0.5, 0.35, 0.225]) - g.centres)
    assert np.all(inward > 0) if fluid_inside else np.all(inward < 0)
    assert np.allclose(np.linalg.norm(g.normals, axis=1), 1.0)
    assert np.all(np.einsum("ij,ij->i", g.vertex_normals, g.vertex_normals) == pytest.approx(1.0))
    # grid sides in (dx/2, dx], diagonals <= sqrt(2) dx: the two shorter edges of each element are sides
    lengths = np.sort(np.linalg.norm(g.corners() - np.roll(g.corners(), -1, axis=1), axis=2), axis=1)
    assert lengths[:, :2].min() > dx / 2 and lengths[:, :2].max() <= dx * (1 + 1e-12)
    assert lengths[:, 2].max() <= math.sqrt(2) * dx * (1 + 1e-12)
    assert g.max_corner_distance <= math.sqrt(5) / 3 * dx * (1 + 1e-12)
    assert g.dim == 3 and g.elements.dtype == np.int64 and not np.any(g.corner_shift)
    assert np.all(g.source_facet == -1) and g.n_vertices == len(g.vertices)


def test_open_tank_rim_is_its_only_free_edge():
    g = SurfaceGeometry().add_open_tank(LOWER, UPPER, 0.1, name="tank").finish()
    assert g.closed_surfaces() == []
    segments, names = g.open_edges()
    assert np.all(segments[:, :, 2] == 0.45) and set(names) == {"tank"}
    assert np.linalg.norm(segments[:, 1] - segments[:, 0], axis=1).sum() == pytest.approx(2 * (1.0 + 0.7))
    assert np.all(np.einsum("ij,ij->i", g.normals, np.array([0.5, 0.35, 0.3]) - g.centres) > 0)
    assert g.areas.sum() == pytest.approx(0.7 + 2 * (0.45 + 0.7 * 0.45))


def test_cylinder_with_caps_closed_faceted_area_and_volume():
    r, z0, z1, dx = 0.5, 0.2, 1.2, 0.1
    g = SurfaceGeometry().add_cylinder((0.3, -0.1), r, z0, z1, dx, top=True, bottom=True).finish()
    n = math.ceil(2 * math.pi * r / dx)
    disc = 0.5 * n * r ** 2 * math.sin(2 * math.pi / n)
    lateral = 2 * n * r * math.sin(math.pi / n) * (z1 - z0)
    assert_closed(g, disc * (z1 - z0))
    assert g.areas.sum() == pytest.approx(lateral + 2 * disc, rel=1e-12)
    # within the stated faceting errors of the true cylinder
    assert 0 < 1 - disc / (math.pi * r ** 2) < (2 * math.pi / n) ** 2 / 6 <= (dx / r) ** 2 / 6
    assert 0 < 1 - lateral / (2 * math.pi * r * (z1 - z0)) < (math.pi / n) ** 2 / 6
    radial = g.centres[:, :2] - (0.3, -0.1)
    cap = np.abs(g.normals[:, 2]) > 0.5
    assert np.all(np.einsum("ij,ij->i", g.normals[~cap, :2], radial[~cap]) > 0)  # fluid outside
    assert np.all(np.sign(g.normals[cap, 2]) == np.sign(g.centres[cap, 2] - 0.7))
    c = g.corners()
    cap_lengths = np.linalg.norm(c[cap] - np.roll(c[cap], -1, axis=1), axis=2)
    assert cap_lengths.max() <= dx * (1 + 1e-9)
    assert np.linalg.norm(c[~cap] - np.roll(c[~cap], -1, axis=1), axis=2).max() <= math.sqrt(2) * dx
    inside = SurfaceGeometry().add_cylinder((0.3, -0.1), r, z0, z1, dx, fluid_outside=False, top=True).finish()
    assert np.all(np.einsum("ij,ij->i", inside.normals[inside.normals[:, 2] == 0, :2],
                            inside.centres[inside.normals[:, 2] == 0, :2] - (0.3, -0.1)) < 0)


def test_pile_foot_on_the_floor_is_not_a_free_edge():
    g = (SurfaceGeometry().add_open_tank((-1, -1, 0), (1, 1, 1), 0.1, name="tank")
         .add_cylinder((0.0, 0.0), 0.2, 0.0, 1.0, 0.1, name="pile").finish())
    segments, names = g.open_edges()
    pile = np.array(names) == "pile"
    assert pile.sum() == math.ceil(2 * math.pi * 0.2 / 0.1) and np.all(segments[pile, :, 2] == 1.0)
    assert np.all(segments[~pile, :, 2] == 1.0)


def _pile_foot(dx, radius=0.2, centre=(1.0, 0.5)):
    """A pile's wall (`add_cylinder`) and its foot's rim, the vertices at z = 0 in angular order."""
    pile = SurfaceGeometry().add_cylinder(centre, radius, 0.0, 1.0, dx, name="pile").finish()
    foot = pile.vertices[np.abs(pile.vertices[:, 2]) < 1e-12]
    return foot[np.argsort(np.arctan2(foot[:, 1] - centre[1], foot[:, 0] - centre[0]))]


def test_a_floor_with_a_hole_is_the_rectangle_less_the_polygon():
    """add_rectangle(holes=) round a pile's foot: its area is the rectangle's less the rim polygon's to 1e-12, no
    element lies inside the rim, every rim chord is an element edge, every edge <= a cell's diagonal (as on the
    grid without a hole), the triangles more than a cell from the rim are the grid's own, the normals are +z; a
    pile standing in the hole closes the foot (the pile's rim is no free edge)."""
    dx = 0.1
    rim = _pile_foot(dx)
    g = SurfaceGeometry().add_rectangle((0, 0, 0), (3, 0, 0), (0, 1, 0), dx, name="floor", holes=[rim]).finish()
    x, y = rim[:, 0] - 1.0, rim[:, 1] - 0.5
    polygon = 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
    assert g.areas.sum() == pytest.approx(3.0 - polygon, rel=1e-12)
    assert np.all(np.hypot(g.centres[:, 0] - 1.0, g.centres[:, 1] - 0.5) > 0.2 * math.cos(math.pi / len(rim)))
    corners = g.corners()
    assert np.linalg.norm(corners - np.roll(corners, 1, axis=1), axis=2).max() <= math.sqrt(2) * dx * (1 + 1e-12)
    plain = SurfaceGeometry().add_rectangle((0, 0, 0), (3, 0, 0), (0, 1, 0), dx).finish()
    far = lambda g: {tuple(sorted(map(tuple, np.round(c, 9)))) for c in g.corners()  # noqa: E731
                     if np.hypot(*(c.mean(axis=0)[:2] - (1.0, 0.5))) > 0.2 + 2 * dx}
    assert far(g) == far(plain)
    assert np.allclose(g.normals, (0, 0, 1))
    edges = {tuple(sorted((tuple(np.round(a, 12)), tuple(np.round(b, 12))))) for c in corners
             for a, b in ((c[0], c[1]), (c[1], c[2]), (c[2], c[0]))}
    assert all(tuple(sorted((tuple(np.round(a, 12)), tuple(np.round(b, 12))))) in edges
               for a, b in zip(rim, np.roll(rim, -1, axis=0)))
    both = (SurfaceGeometry().add_rectangle((0, 0, 0), (3, 0, 0), (0, 1, 0), dx, name="floor", holes=[rim])
            .add_cylinder((1.0, 0.5), 0.2, 0.0, 1.0, dx, name="pile").finish())
    segments, names = both.open_edges()
    assert np.all(segments[np.array(names) == "pile", :, 2] == 1.0)


def test_gamma_at_a_column_foot_is_that_of_a_right_angle_edge():
    """A square column 0.6 wide standing in a hole of the floor (dx 0.1, h 0.13): at its faces' feet, more than 2h
    from its corners, gamma is 1/4 (the fluid outside the face and above the floor) to 1e-8 (measured: 3e-16 at
    a vertex, 3e-9 inside an element's edge); with the floor running on under the column, the column's inside is
    counted twice there and gamma comes out 0.074 instead (checked: below 0.2)."""
    from sphcouple.walls import gamma3d as g3

    dx, h, lo, hi = 0.1, 0.13, 0.7, 1.3
    t = np.linspace(0.0, 1.0, 7)[:-1]
    square = [(lo, lo), (hi, lo), (hi, hi), (lo, hi), (lo, lo)]
    rim = np.array([(x0 + f * (x1 - x0), y0 + f * (y1 - y0), 0.0)
                    for (x0, y0), (x1, y1) in zip(square[:-1], square[1:]) for f in t])
    feet = np.array([(1.0, lo, 0.0), (hi, 1.0, 0.0), (0.95, hi, 0.0), (lo, 1.05, 0.0)])
    ez = np.array([0.0, 0.0, 1.0])
    for holes, check in (([rim], lambda g: np.abs(g - 0.25).max() <= 1e-8), ((), lambda g: np.all(g < 0.2))):
        geo = SurfaceGeometry().add_rectangle((0, 0, 0), (2, 0, 0), (0, 2, 0), dx, name="floor", holes=holes)
        for (x0, y0), (x1, y1) in zip(square[:-1], square[1:]):  # faces with the fluid outside
            geo.add_rectangle((x0, y0, 0.0), (x1 - x0, y1 - y0, 0.0), ez, dx, name="column")
        geo.finish()
        gamma = g3.gamma("wendland_c2", h, feet, geo.corners(), geo.normals)
        assert check(gamma), (len(holes), gamma)


def test_holes_that_do_not_fit_are_refused():
    rim = _pile_foot(0.1)
    floor = SurfaceGeometry()
    with pytest.raises(ValueError, match="must lie in the rectangle"):
        floor.add_rectangle((0, 0, 0), (3, 0, 0), (0, 1, 0), 0.1, holes=[rim + (0, 0, 0.01)])
    with pytest.raises(ValueError, match="must lie in the rectangle"):
        floor.add_rectangle((0, 0, 0), (3, 0, 0), (0, 1, 0), 0.1, holes=[rim + (2.0, 0, 0)])
    with pytest.raises(ValueError, match="closed polygon"):
        floor.add_rectangle((0, 0, 0), (3, 0, 0), (0, 1, 0), 0.1, holes=[rim[:2]])
    a = math.pi * np.arange(10) / 5
    star = np.column_stack([1 + np.where(np.arange(10) % 2, 0.1, 0.4) * np.cos(a),
                            0.5 + np.where(np.arange(10) % 2, 0.1, 0.4) * np.sin(a), 0 * a])
    with pytest.raises(ValueError, match="10 edges of a hole's rim are not kept by the floor's triangulation"):
        floor.add_rectangle((0, 0, 0), (3, 0, 0), (0, 1, 0), 0.1, holes=[star])


# --- refinement of any triangulation ---------------------------------------------------------------------------
TET_POINTS = np.array([[0, 0, 0], [1.3, 0.1, 0], [0.2, 1.1, 0.1], [0.3, 0.4, 1.7]])
TET = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]])  # normals outwards


@pytest.mark.parametrize("dx", [0.37, 0.15, 0.1])
def test_refined_triangles_conform_and_keep_area_and_volume(dx):
    soup = TET_POINTS[TET].reshape(-1, 3)  # every triangle with its own points: merged again
    g = SurfaceGeometry().add_triangles(soup, np.arange(12).reshape(4, 3), dx).finish()
    c = TET_POINTS[TET]
    volume = np.einsum("ij,ij->", c[:, 0], np.cross(c[:, 1], c[:, 2])) / 6
    area = 0.5 * np.linalg.norm(np.cross(c[:, 1] - c[:, 0], c[:, 2] - c[:, 0]), axis=1).sum()
    assert_closed(g, volume)
    assert g.areas.sum() == pytest.approx(area, rel=1e-12)
    _, _, lengths = edge_table(g)
    assert lengths.max() <= dx * (1 + 1e-9)
    # the parts of the input edges (all longer than dx) are longer than dx/2
    on_input_edge = np.zeros(len(lengths), dtype=bool)
    a, b = g.corners().reshape(-1, 3), np.roll(g.corners(), -1, axis=1).reshape(-1, 3)
    for i, j in [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]:
        p, q = TET_POINTS[i], TET_POINTS[j]
        d = (q - p) / np.linalg.norm(q - p)
        off = lambda x: np.linalg.norm(np.cross(x - p, d), axis=1)  # noqa: E731
        on_input_edge |= (off(a) < 1e-12) & (off(b) < 1e-12)
    assert on_input_edge.sum() > 0 and lengths[on_input_edge].min() > dx / 2
    assert min_angles(g).min() > 7.0  # measured 7.9 / 8.3 / 10.8 degrees


def test_refinement_is_local():
    """A small triangle on a short edge of a large one stays whole: no count is imposed across the surface."""
    p = np.array([[0.0, 0, 0], [1, 0, 0], [0.98, 0.05, 0], [1.03, 0.04, 0]])
    g = SurfaceGeometry().add_triangles(p, [[0, 1, 2], [1, 3, 2]], 0.1).finish()
    whole = np.all(np.sort(g.elements, axis=1) == [1, 2, 3], axis=1)  # the input points keep their indices
    assert whole.sum() == 1 and np.allclose(g.vertices[:4], p)
    assert g.n_elements >= 10 and edge_table(g)[2].max() <= 0.1 * (1 + 1e-9)


def test_equal_counts_give_the_uniform_barycentric_grid():
    p = np.array([[0.0, 0, 0], [1, 0, 0], [0.5, math.sqrt(3) / 2, 0]])
    g = SurfaceGeometry().add_triangles(p, [[0, 1, 2]], 0.25).finish()
    assert g.n_elements == 16 and g.n_vertices == 15
    assert np.allclose(g.areas, math.sqrt(3) / 4 / 16, rtol=1e-12)
    assert np.allclose(g.normals, [0, 0, 1])
    flipped = SurfaceGeometry().add_triangles(p, [[0, 1, 2]], 0.25, fluid_side="opposite").finish()
    assert np.allclose(flipped.normals, [0, 0, -1])


# --- mesh files ------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("fluid_side", ["outside", "inside"])
def test_stl_round_trip_orientation_from_the_signed_volume(tmp_path, fluid_side):
    lower, upper = (0.0, 0.0, 0.0), (1.0, 0.5, 0.25)  # dyadic: exact in the file's float32
    box = SurfaceGeometry().add_box(lower, upper, 0.25, fluid_inside=True).finish()  # normals inwards
    path = tmp_path / "box.stl"
    meshio.write(path, meshio.Mesh(box.vertices, [("triangle", box.elements)]), binary=True)
    g = SurfaceGeometry().add_mesh_file(path, 0.125, fluid_side=fluid_side).finish()
    volume = 0.125
    assert_closed(g, volume if fluid_side == "outside" else -volume)
    assert g.areas.sum() == pytest.approx(2 * (0.5 + 0.25 + 0.125), rel=1e-12)
    assert g.names == ["box"]
    (_, _, fluid_inside, _), = g.closed_surfaces()
    assert fluid_inside == (fluid_side == "inside")
    kept = SurfaceGeometry().add_mesh_file(path, 0.125, fluid_side="normal").finish()
    assert_closed(kept, -volume)


def test_vtu_quads_round_trip(tmp_path):
    corners = np.array([[x, y, z] for x in (0, 1) for y in (0, 0.5) for z in (0, 0.25)], dtype=float)
    quads = np.array([[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]])
    quads[[1, 3]] = quads[[1, 3], ::-1]  # orientation mixed on purpose
    path = tmp_path / "box.vtu"
    meshio.write(path, meshio.Mesh(corners, [("quad", quads)]))
    g = SurfaceGeometry().add_mesh_file(path, 0.1, fluid_side="inside").finish()
    assert_closed(g, -0.125)
    assert g.areas.sum() == pytest.approx(1.75, rel=1e-12)
    assert edge_table(g)[2].max() <= 0.1 * (1 + 1e-9)


# --- scikit-fem boundaries -------------------------------------------------------------------------------------
def warped(mesh):
    """The mesh with its nodes moved non-affinely (faces become warped bilinear quads)."""
    p = mesh.p.copy()
    p[0] += 0.1 * np.sin(2.0 * p[1]) * p[2]
    p[2] += 0.05 * p[0] * p[1]
    return type(mesh)(p, mesh.t)


@pytest.mark.parametrize("kind", ["hex", "tet"])
def test_mesh_boundary_area_normals_and_facet_weights(kind):
    mesh = (skfem.MeshHex() if kind == "hex" else skfem.MeshTet()).refined(2)
    flat = mesh.with_boundaries({"right": lambda x: x[0] > 1 - 1e-9, "all": lambda x: np.ones(x.shape[1], bool)})
    dx = 0.1
    g = SurfaceGeometry().add_mesh_boundary(flat, "right", dx).add_mesh_boundary(flat, "all", dx).finish()
    right, whole = g.wall_id == 0, g.wall_id == 1
    assert g.areas[right].sum() == pytest.approx(1.0, rel=1e-12)
    assert np.allclose(g.normals[right], [1, 0, 0])  # away from the body
    facets = flat.boundaries["right"]
    per_facet = np.bincount(g.source_facet[right], weights=g.areas[right], minlength=len(facets))
    assert np.allclose(per_facet, 1.0 / len(facets), rtol=1e-12)
    assert g.names == ["right", "all"]
    sub = SurfaceGeometry().add_mesh_boundary(flat, "all", dx).finish()
    assert_closed(sub, 1.0)
    assert np.all(np.einsum("ij,ij->i", g.normals[whole], g.centres[whole] - 0.5) > 0)
    assert edge_table(g)[2].max() <= dx * (1 + 1e-9)
    body = warped(mesh).with_boundaries({"all": lambda x: np.ones(x.shape[1], bool)})
    w = SurfaceGeometry().add_mesh_boundary(body, "all", dx).finish()
    fw = w.facet_weights("all")
    nodes = np.where(fw.nodes >= 0, fw.nodes, 0)
    x = np.einsum("ij,ijd->id", fw.weights, body.p.T[nodes])
    assert np.abs(x - w.vertices[fw.vertices]).max() < 1e-12
    assert np.allclose(fw.weights.sum(axis=1), 1.0) and np.all(fw.weights >= -1e-12)
    assert set(fw.vertices.tolist()) == set(range(w.n_vertices))
    assert np.all(np.isin(fw.facets, np.arange(len(body.boundaries["all"]))))
    facet_nodes = body.facets[:, body.boundaries["all"][fw.facets]].T
    assert np.all(np.sort(facet_nodes, axis=1) == np.sort(fw.nodes[:, : facet_nodes.shape[1]], axis=1))
    assert_closed(w)  # still closed when warped
    assert np.all(np.einsum("ij,ij->i", w.normals, w.centres - body.p.mean(axis=1)) > 0)


# --- periodic walls --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("walls", [1, 4])
def test_identify_periodic_square_duct(walls):
    length, dx = 1.0, 0.1
    y = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float) * 0.4
    points = np.array([[x, *c] for x in (0.0, length) for c in y])  # 0-3 at x = 0, 4-7 at x = length
    quads = [(k, (k + 1) % 4, (k + 1) % 4 + 4, k + 4) for k in range(4)]
    tri = np.array([t for a, b, c, d in quads for t in ((a, c, b), (a, d, c))])  # normals into the duct
    g = SurfaceGeometry()
    for part in np.split(tri, walls):  # one wall, or four meeting along the duct's corners
        g.add_triangles(points, part, dx)
    g.identify_periodic(0, 0.0, length).finish()
    owners = np.zeros((g.n_vertices, walls), dtype=bool)
    owners[g.elements.ravel(), np.repeat(g.wall_id, 3)] = True
    assert np.all(owners.sum(axis=1) == 1)  # merged on their own wall only
    assert np.all(g.vertices[:, 0] < length - 1e-9)
    assert g.areas.sum() == pytest.approx(4 * 0.4 * length, rel=1e-12)
    assert np.all(np.einsum("ij,ij->i", g.normals, np.array([0, 0.2, 0.2]) - g.centres * [0, 1, 1]) > 0)
    seam = np.any(g.corner_shift[..., 0] != 0, axis=1)
    assert seam.any() and set(np.unique(g.corner_shift)) == {0.0, length}
    assert np.all(g.centres[seam, 0] > length - dx)
    edges, counts, lengths = edge_table(g)
    assert lengths.max() <= dx * (1 + 1e-9)
    yz = g.vertices[edges][..., 1:]
    corner = np.all(np.isclose(yz, 0.0) | np.isclose(yz, 0.4), axis=(1, 2))  # along the duct's corners
    assert np.all(counts == 2) if walls == 1 else np.all((counts == 2) | corner)  # a tube: no free edge
    assert len(g.open_edges()[0]) == 0 and g.closed_surfaces() == []
    sf.check_fluid_side(g, lattice((0, 0, 0), (length, 0.4, 0.4), 0.05), 1e-9)
    for outside in ([0.5, -0.05, -0.05], [0.3, 0.45, 0.47], [0.0, -0.02, 0.2]):  # beyond a corner, a wall
        with pytest.raises(ValueError, match="1 fluid particles lie behind the wall"):
            sf.check_fluid_side(g, np.array([outside]), 1e-9)


# --- the set-up checks -----------------------------------------------------------------------------------------
def test_checks_pass_for_a_lattice_in_a_closed_tank_and_catch_a_point_outside():
    dx = 0.05
    g = SurfaceGeometry().add_box(LOWER, UPPER, 0.1, name="tank").finish()
    x = lattice(LOWER, UPPER, dx)
    sf.check_enclosed(g, x)
    sf.check_fluid_side(g, x, 1e-9)
    sf.check_clear_of_open_edges(g, x, 2 * dx)
    with pytest.raises(ValueError, match=r"1 fluid particles lie outside the walls: outside the closed surface "
                                         r"'tank' \(first at \(1.2, 0.3, 0.2\)\)"):
        sf.check_enclosed(g, np.vstack([x, [1.2, 0.3, 0.2]]))


def test_winding_number_exact_for_rays_through_vertices_and_edges():
    g = SurfaceGeometry().add_box(LOWER, UPPER, 0.1).finish()
    vertices, triangles, fluid_inside, _ = g.closed_surfaces()[0]
    assert fluid_inside
    perm = np.random.default_rng(1).permutation(len(vertices))  # no help from a lexicographic numbering
    vertices, triangles = vertices[np.argsort(perm)], perm[triangles]
    top = g.vertices[g.vertices[:, 2] == UPPER[2], :2]
    inner = top[(top[:, 0] > 0) & (top[:, 0] < UPPER[0]) & (top[:, 1] > 0) & (top[:, 1] < UPPER[1])]
    c = g.corners()
    mids = 0.5 * (c[:, 0] + c[:, 1])[(c[:, 0, 2] == 0) & (c[:, 1, 2] == 0)][:, :2]
    mids = mids[(mids[:, 0] > 0) & (mids[:, 0] < UPPER[0]) & (mids[:, 1] > 0) & (mids[:, 1] < UPPER[1])]
    xy = np.concatenate([inner, mids])
    for z, expected in ((0.2, 1), (-0.3, 0), (0.9, 0)):
        x = np.column_stack([xy, np.full(len(xy), z)])
        assert np.all(sf.winding_numbers(vertices, triangles, x) == expected)


def test_checks_of_an_open_tank_rim_and_floor():
    dx = 0.05
    g = SurfaceGeometry().add_open_tank(LOWER, UPPER, 0.1, name="tank").finish()
    brim = lattice(LOWER, UPPER, dx)
    with pytest.raises(ValueError, match=r"fluid particles lie within the kernel support 2h = 0.1 of the free "
                                         r"edge of surface 'tank'"):
        sf.check_clear_of_open_edges(g, brim, 2 * dx)
    low = lattice(LOWER, (1.0, 0.7, 0.3), dx)
    sf.check_clear_of_open_edges(g, low, 2 * dx)
    sf.check_fluid_side(g, np.vstack([low, [0.5, 0.3, 0.9], [1.1, 0.3, 0.5]]), 1e-9)  # drops above: not judged
    for bad, where in (([0.5, 0.3, -0.2], "(0.5, 0.3, 0)"), ([1.1, 0.3, 0.2], "(1, 0.3, 0.2)"),
                       ([-0.05, -0.05, 0.2], "(0, 0, 0.2)"), ([1.1, 0.8, -0.1], "(1, 0.7, 0)")):
        with pytest.raises(ValueError, match=r"1 fluid particles lie behind the wall 'tank' .* at "
                                             + where.replace("(", r"\(").replace(")", r"\)")):
            sf.check_fluid_side(g, np.vstack([low, bad]), 1e-9)


def test_checks_of_a_pile_in_a_tank():
    g = (SurfaceGeometry().add_open_tank((-1, -1, 0), (1, 1, 1), 0.1, name="tank")
         .add_cylinder((0.0, 0.0), 0.2, 0.0, 1.2, 0.1, name="pile").finish())
    x = lattice((-1, -1, 0), (1, 1, 0.6), 0.05)
    x = x[np.linalg.norm(x[:, :2], axis=1) > 0.21]
    sf.check_fluid_side(g, x, 1e-9)
    sf.check_clear_of_open_edges(g, x, 0.1)
    with pytest.raises(ValueError, match="behind the wall 'pile'"):
        sf.check_fluid_side(g, np.vstack([x, [0.05, 0.0, 0.3]]), 1e-9)
    capped = SurfaceGeometry().add_cylinder((0.0, 0.0), 0.2, 0.0, 1.2, 0.1, top=True, bottom=True).finish()
    with pytest.raises(ValueError, match="inside the closed surface 'wall0'"):
        sf.check_enclosed(capped, np.vstack([x, [0.05, 0.0, 0.3]]))


# --- bad input -------------------------------------------------------------------------------------------------
def test_bad_input_is_refused_clearly(tmp_path):
    s = SurfaceGeometry()
    with pytest.raises(ValueError, match="dx must be a positive number"):
        s.add_box(LOWER, UPPER, 0.0)
    with pytest.raises(ValueError, match="dx must be a positive number"):
        s.add_triangles(TET_POINTS, TET, -1.0)
    with pytest.raises(ValueError, match="1 degenerate triangles"):
        s.add_triangles([[0, 0, 0], [1, 0, 0], [2, 0, 0]], [[0, 1, 2]], 0.1)
    with pytest.raises(ValueError, match="degenerate triangles"):
        s.add_triangles([[0, 0, 0], [1, 0, 0], [1, 0, 0]], [[0, 1, 2]], 0.1)  # merged corners
    with pytest.raises(ValueError, match="fluid_side must be 'normal' or 'opposite'"):
        s.add_triangles(TET_POINTS, TET, 0.1, fluid_side="left")
    with pytest.raises(ValueError, match="must exceed lower"):
        s.add_box(UPPER, LOWER, 0.1)
    with pytest.raises(ValueError, match="radius > 0 and z1 > z0"):
        s.add_cylinder((0, 0), 0.5, 1.0, 0.0, 0.1)
    with pytest.raises(ValueError, match="the surface geometry is empty"):
        s.finish()
    with pytest.raises(ValueError, match="no boundary named 'wet'; it has"):
        s.add_mesh_boundary(skfem.MeshHex().with_boundaries({"dry": lambda x: x[0] < 1e-9}), "wet", 0.1)
    with pytest.raises(ValueError, match="needs a 3-D scikit-fem mesh"):
        s.add_mesh_boundary(skfem.MeshTri().with_boundaries({"left": lambda x: x[0] < 1e-9}), "left", 0.1)
    with pytest.raises(ValueError, match="zero-thickness fold"):
        SurfaceGeometry().add_triangles(TET_POINTS, [[0, 1, 2], [0, 2, 1]], 1.0).finish()
    with pytest.raises(ValueError, match="no single mesh boundary is named 'tank'"):
        SurfaceGeometry().add_open_tank(LOWER, UPPER, 0.1, name="tank").finish().facet_weights("tank")
    with pytest.raises(ValueError, match="span exactly one period"):
        SurfaceGeometry().add_box(LOWER, UPPER, 0.1).identify_periodic(0, 0.0, 0.5).finish()
    meshio.write(tmp_path / "open.stl", meshio.Mesh(TET_POINTS, [("triangle", TET[:3])]), binary=True)
    with pytest.raises(ValueError, match="not a closed surface"):
        SurfaceGeometry().add_mesh_file(tmp_path / "open.stl", 0.5)

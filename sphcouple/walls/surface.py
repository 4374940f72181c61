"""3-D wall geometry: triangulated surfaces split into boundary elements of about dx, with vertex particles.

Each `add_*` call adds one wall (a surface with a name and a `wall_id`); its triangles are oriented so that
(p1 - p0) x (p2 - p0) points into the fluid. Vertex particles sit at the triangle corners, shared by all the
triangles meeting there; walls share no vertex (a pile standing on a tank floor is a wall of its own, its rim
lying on the floor's triangles).

Refinement (`add_triangles`, `add_mesh_file`, `add_mesh_boundary`, the cylinder caps) is conforming and local:

1. every input edge is split into ceil(length / dx) equal parts, once for all the triangles sharing it, so a
   shared edge carries the same vertex particles on both sides;
2. every input triangle is filled between its split edges by chords. At the apex C whose two edges' counts
   n_CA <= n_CB differ least (not a single-part edge beside a split one), chord i = 1 .. n_CA - 1 joins point i
   of CA to point round(i (n_CB - 1) / (n_CA - 1)) of CB and is split into ceil(length / dx) parts; consecutive
   chords (the base AB first, the apex C last) are zipped by the shorter diagonal, the points of CB between
   their ends added to the lower chord's chain. Two consecutive chords bound a convex polygon, so no triangle
   is inverted whatever the counts; where the three counts agree the points are those of the uniform
   barycentric grid of the triangle;
3. conforming longest-edge bisection (Rivara 1984) of every edge still longer than dx (a zipper's diagonal
   across a cell with an angle over 60 degrees, say). The input edges are no longer than dx after step 1, so
   only edges inside an input triangle are bisected and the conformity of step 1 is kept; bisection ends with
   every edge <= dx, the smallest angle no less than half that of the triangle it started from.

A uniform barycentric grid alone would need the same count on the three edges of a triangle, hence (through
shared edges) one count for the whole surface: a mesh of triangles of different sizes would be refined to its
largest edge everywhere. Guarantee: every edge <= dx; the parts of an input edge longer than dx are longer
than dx/2; edges inside an input triangle have no lower bound in general (measured on a scalene tetrahedron at
three dx: edges >= 0.19 dx, angles >= 7.9 degrees; an input triangle keeps its own small angles).
The structured surfaces (`add_box`, `add_open_tank`, the cylinder's lateral surface) are grids of rectangles of
sides in (dx/2, dx] (the circumference's chords <= dx), each split into two triangles by the same diagonal
(every grid vertex is in six triangles), so their diagonals are <= sqrt(2) dx.

A scikit-fem boundary (`add_mesh_boundary`) keeps for every vertex particle its facet and reference coordinates
in it: vertex particles of a hexahedral face lie on the bilinear face (each face refined in its reference square,
split into two reference triangles), so that `facet_weights` reproduces them from the facet nodes and moves them
with the mesh displacement.
"""
import math
from pathlib import Path
from typing import NamedTuple

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from numba import njit
from scipy.spatial import cKDTree

from .counts import ElementCounts
from .fit import _point, inside_polygon

_QUAD_HALVES = (((0, 1, 2), ((0.0, 0.0), (1.0, 0.0), (1.0, 1.0))),
                ((0, 2, 3), ((0.0, 0.0), (1.0, 1.0), (0.0, 1.0))))
_TRI_REFS = ((0.0, 0.0), (1.0, 0.0), (0.0, 1.0))


class FacetWeights(NamedTuple):
    """Where the vertex particles of a mesh boundary sit in its facets: vertex v = `vertices[i]` is
    sum_j `weights[i, j]` X[`nodes[i, j]`], in facet `facets[i]` (an index into mesh.boundaries[boundary]);
    triangular facets have nodes[i, 3] = -1 and weights[i, 3] = 0."""
    vertices: np.ndarray
    facets: np.ndarray
    nodes: np.ndarray
    weights: np.ndarray


class _Part:
    """One wall before `finish`: vertices (K, 3), triangles (T, 3) oriented into the fluid, their source facets
    (-1 off a mesh) and, for a mesh boundary, each vertex's facet, facet nodes and weights."""

    def __init__(self, vertices, triangles, dx, source_facet=None, facet_data=None):
        used = np.zeros(len(vertices), dtype=bool)
        used[triangles.ravel()] = True
        index = np.cumsum(used) - 1
        self.vertices = np.asarray(vertices, dtype=float)[used]
        self.triangles = index[triangles].astype(np.int64)
        self.dx = float(dx)
        self.source_facet = (np.full(len(triangles), -1, dtype=np.int64) if source_facet is None
                             else np.asarray(source_facet, dtype=np.int64))
        self.facet_data = None if facet_data is None else tuple(a[used] for a in facet_data)


class SurfaceGeometry(ElementCounts):
    """Boundary elements (triangles) and vertex particles of one or more 3-D walls; refinement as in the module
    docstring.

    Attributes after `finish`: `dim` = 3, `vertices` (K, 3), `elements` (M, 3) int64, `corner_shift` (M, 3, 3)
    added to each corner's vertex position (non-zero only across a periodic face), `normals` (M, 3) unit, into the
    fluid, `areas` (M,) (also `measures`), `centres` (M, 3), `vertex_normals` (K, 3) (the area-weighted mean of the
    adjacent normals, normalised), `wall_id` (M,), `names`, `source_facet` (M,) (the mesh facet each element came
    from, an index into mesh.boundaries[boundary]; -1 off a mesh), `max_corner_distance` (the largest distance
    from an element's centroid to its corners).
    """

    dim = 3

    def __init__(self):
        self._parts, self.names, self._periodic = [], [], []

    # --- adding walls ------------------------------------------------------------------------------------------
    def add_triangles(self, points, triangles, dx, fluid_side="normal", name=None):
        """Add a triangulated surface: points (P, 3), triangles (T, 3) indices; the fluid on the side of
        (p1 - p0) x (p2 - p0) ("normal") or the other ("opposite"). Coincident points are merged; the triangles
        are refined to edges <= dx. Returns self."""
        _check_dx(dx)
        if fluid_side not in ("normal", "opposite"):
            raise ValueError(f"fluid_side must be 'normal' or 'opposite', got {fluid_side!r}")
        pts, tri = _surface_arrays(points, triangles)
        tri = _merge_points(pts, tri)
        if fluid_side == "opposite":
            tri = tri[:, ::-1]
        _check_not_degenerate(pts, tri)
        vertices, elements = _refine(pts, tri, dx)[:2]
        return self._add(_Part(vertices, elements, dx), name)

    def add_rectangle(self, corner, edge_u, edge_v, dx, fluid_side="normal", name=None, holes=()):
        """A flat parallelogram corner + s edge_u + t edge_v (s, t in [0, 1]) as a structured grid of
        ceil(|edge|/dx) x ceil(|edge|/dx) cells, each split into two triangles by the same diagonal (as the faces of
        `add_box`); the fluid on the side of edge_u x edge_v ("normal") or the other ("opposite").

        `holes`: closed polygons (each (P, 3) distinct points in the plane, inside the parallelogram and at least
        0.6 of a grid cell's side from its edges, rim edges of about the grid's spacing or less), left out of the
        wall: the foot of a pile standing on a floor (its rim, so that no wall lies under the pile: a floor under
        it would count the pile's inside twice in gamma). The grid points inside a hole or within 0.6 of a grid
        cell's side of its rim are dropped and the rest, with the rims, Delaunay-triangulated, the grid sheared
        by 1e-3 of a cell for it so that every whole cell keeps the grid's own diagonal (away from the holes the
        wall is the one without them); edges longer than a cell's diagonal are then split. A rim edge that the
        triangulation does not keep (a rim too coarse for the grid) is refused. Returns self."""
        _check_dx(dx)
        if fluid_side not in ("normal", "opposite"):
            raise ValueError(f"fluid_side must be 'normal' or 'opposite', got {fluid_side!r}")
        c, u, v = (np.asarray(x, dtype=float) for x in (corner, edge_u, edge_v))
        if c.shape != (3,) or u.shape != (3,) or v.shape != (3,):
            raise ValueError("add_rectangle: corner, edge_u and edge_v must have 3 components each")
        if np.linalg.norm(np.cross(u, v)) <= 1e-12 * np.linalg.norm(u) * np.linalg.norm(v):
            raise ValueError(f"add_rectangle: edges {u.tolist()} and {v.tolist()} are parallel or zero")
        nu, nv = _count(np.linalg.norm(u), dx), _count(np.linalg.norm(v), dx)
        i, j = np.meshgrid(np.arange(nu + 1), np.arange(nv + 1), indexing="ij")
        points = c + (i.ravel() / nu)[:, None] * u + (j.ravel() / nv)[:, None] * v
        g = np.arange((nu + 1) * (nv + 1)).reshape(nu + 1, nv + 1)
        quads = np.stack([g[:-1, :-1], g[1:, :-1], g[1:, 1:], g[:-1, 1:]], axis=-1).reshape(-1, 4)
        tri = _split_quads(quads)  # counter-clockwise in (u, v): normal along u x v
        if len(holes):
            cell = (np.linalg.norm(u) / nu, np.linalg.norm(v) / nv)
            points, tri = _punch_holes(points, c, u, v, cell, holes)
            points, tri = _refine(points, tri, math.hypot(*cell) * (1 + 1e-9))[:2]
        return self._add(_Part(points, tri if fluid_side == "normal" else tri[:, ::-1], dx), name)

    def add_box(self, lower, upper, dx, fluid_inside=True, name=None):
        """A closed box [lower, upper]: the fluid inside (a tank) or outside (an obstacle). Each face is a grid of
        rectangles of sides in (dx/2, dx], each split into two triangles by the same diagonal (not alternating:
        every vertex inside a face is in six triangles); the faces share their edges and corners. Returns self."""
        return self._add_box(lower, upper, dx, fluid_inside, name, top=True)

    def add_open_tank(self, lower, upper, dx, name=None):
        """A box without its top face (z = upper[2]), the fluid inside. Returns self."""
        return self._add_box(lower, upper, dx, True, name, top=False)

    def add_cylinder(self, centre_xy, radius, z0, z1, dx, fluid_outside=True, top=False, bottom=False, name=None):
        """The lateral surface of the vertical circular cylinder of axis through centre_xy, z0 <= z <= z1 (a pile
        standing on the bed), with optional caps; the fluid outside or inside.

        n = max(3, ceil(2 pi radius / dx)) vertices on every circle of the lateral grid (chords <= dx), on the
        circle: the faceted cross-section's area (n/2) r^2 sin(2 pi/n) is below pi r^2 by the relative error
        1 - sin(2 pi/n) / (2 pi/n) < (2 pi/n)^2 / 6 <= (dx/r)^2 / 6, its perimeter 2 n r sin(pi/n) below 2 pi r by
        less than (pi/n)^2 / 6. A cap is made of rings of radius r i/J (J = ceil(r/dx)) whose point counts grow
        outwards (zipped by angle), refined as in the module docstring. Returns self."""
        _check_dx(dx)
        if not (radius > 0 and z1 > z0):
            raise ValueError(f"a cylinder needs radius > 0 and z1 > z0, got radius {radius!r}, z0 {z0!r}, z1 {z1!r}")
        cx, cy = (float(c) for c in centre_xy)
        n = max(3, _count(2 * math.pi * radius, dx))
        nz = _count(z1 - z0, dx)
        theta = 2 * math.pi * np.arange(n) / n
        ring = np.stack([cx + radius * np.cos(theta), cy + radius * np.sin(theta)], axis=1)
        points = [np.column_stack([np.tile(ring, (nz + 1, 1)), np.repeat(np.linspace(z0, z1, nz + 1), n)])]
        ids = np.arange((nz + 1) * n).reshape(nz + 1, n)
        quads = np.stack([ids[:-1], np.roll(ids[:-1], -1, axis=1), np.roll(ids[1:], -1, axis=1), ids[1:]], axis=-1)
        lateral = _split_quads(quads.reshape(-1, 4))  # outward: (tangent, +z) order
        caps = []
        for z, rim, wanted in ((z1, ids[-1], top), (z0, ids[0], bottom)):
            if wanted:
                base = sum(len(p) for p in points)
                disc_points, disc = _disc(cx, cy, radius, z, rim, dx, base)
                points.append(disc_points)
                caps.append(disc if z == z1 else disc[:, ::-1])  # +z on the top cap, -z on the bottom one
        points = np.concatenate(points)
        tri = lateral
        if caps:
            refined_points, refined_caps = _refine(points, np.concatenate(caps), dx)[:2]
            points, tri = refined_points, np.concatenate([lateral, refined_caps])
        if not fluid_outside:
            tri = tri[:, ::-1]
        return self._add(_Part(points, tri, dx), name)

    def add_mesh_file(self, path, dx, fluid_side="outside", name=None):
        """Add the surface of a mesh file meshio reads (.stl, .msh, .vtu, ...): its triangles, and its quads
        (each refined as a bilinear face split into two triangles). fluid_side "outside" (an obstacle) or
        "inside" (a closed surface: its triangles are oriented consistently and the side is found from the
        signed volume, whatever the file's orientation), or "normal" / "opposite" (the file's orientation, as in
        `add_triangles`; any surface). Returns self."""
        import meshio

        _check_dx(dx)
        if fluid_side not in ("outside", "inside", "normal", "opposite"):
            raise ValueError(f"fluid_side must be 'outside', 'inside', 'normal' or 'opposite', got {fluid_side!r}")
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"mesh file not found: {path}")
        mesh = meshio.read(path)
        pts = np.asarray(mesh.points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise ValueError(f"{path} has points of {pts.shape[1]} coordinates: a 3-D surface needs 3")
        polygons = [np.pad(np.asarray(c.data, dtype=np.int64), ((0, 0), (0, 4 - c.data.shape[1])), constant_values=-1)
                    for c in mesh.cells if c.type in ("triangle", "quad")]
        if not polygons:
            raise ValueError(f"{path} has no triangle or quad cells (it has {[c.type for c in mesh.cells]}): "
                             f"for a volume mesh use add_mesh_boundary with its scikit-fem mesh")
        patches = np.concatenate(polygons)
        patches = _merge_points(pts, patches)
        if fluid_side in ("outside", "inside"):
            patches = _orient_consistently(patches, path)
            volume = _signed_volume(pts, _split_quads(patches))
            if (volume > 0) != (fluid_side == "outside"):
                patches = _reverse(patches)
        elif fluid_side == "opposite":
            patches = _reverse(patches)
        _check_not_degenerate(pts, _split_quads(patches))
        vertices, elements = _refine(pts, patches, dx)[:2]
        return self._add(_Part(vertices, elements, dx), name or path.stem)

    def add_mesh_boundary(self, mesh, boundary, dx, name=None):
        """Add the facets of the named boundary of a 3-D scikit-fem mesh (`MeshTet`: triangles; `MeshHex`:
        bilinear quadrilaterals, each split into two triangles in its reference square), the fluid outside the
        mesh (each facet's normal away from its element's centroid), refined to edges <= dx. Each element keeps
        its facet (`source_facet`) and each vertex particle its position in it (`facet_weights`). Returns self."""
        _check_dx(dx)
        p = np.asarray(getattr(mesh, "p", np.zeros((0, 0))))
        facets_all = np.asarray(getattr(mesh, "facets", np.zeros((0, 0))))
        if p.shape[0] != 3 or facets_all.shape[0] not in (3, 4):
            raise ValueError(f"add_mesh_boundary needs a 3-D scikit-fem mesh (MeshTet or MeshHex), got "
                             f"{type(mesh).__name__} with {p.shape[0]}-D points: a 2-D mesh goes to "
                             f"WallGeometry.add_mesh_boundary")
        known = sorted(mesh.boundaries) if getattr(mesh, "boundaries", None) else []
        if boundary not in known:
            raise ValueError(f"the mesh has no boundary named {boundary!r}; it has {known}")
        facets = np.asarray(mesh.boundaries[boundary], dtype=np.int64)
        if facets.size == 0:
            raise ValueError(f"boundary {boundary!r} is empty")
        pts = p.T.astype(float)
        nodes = facets_all[:, facets].T.astype(np.int64)
        if nodes.shape[1] == 4:
            nodes = cyclic_quads(pts, nodes)
        centroid = pts[np.asarray(mesh.t)[:, np.asarray(mesh.f2t)[0, facets]]].mean(axis=0)
        corners = pts[nodes]
        normal = (np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]) if nodes.shape[1] == 3
                  else np.cross(corners[:, 2] - corners[:, 0], corners[:, 3] - corners[:, 1]))
        inward = np.einsum("ij,ij->i", normal, corners.mean(axis=1) - centroid) < 0
        nodes[inward] = nodes[inward, ::-1]
        patches = np.pad(nodes, ((0, 0), (0, 4 - nodes.shape[1])), constant_values=-1)
        _check_not_degenerate(pts, _split_quads(patches))
        vertices, elements, tri_patch, vertex_patch, vertex_ref = _refine(pts, patches, dx)
        weights = np.array([_weights(patches[q, 3] >= 0, r) for q, r in zip(vertex_patch, vertex_ref)])
        facet_data = (vertex_patch, patches[vertex_patch], weights)
        return self._add(_Part(vertices, elements, dx, tri_patch, facet_data), name or boundary)

    def identify_periodic(self, axis, x0, length):
        """Make the walls periodic along `axis` (0, 1, 2) with period [x0, x0 + length): at `finish`, the vertices
        at x0 + length (to 1e-3 of the smallest dx) are merged into the matching ones at x0 and the corners that
        used them get the shift `length` in `corner_shift`. Returns self."""
        if axis not in (0, 1, 2):
            raise ValueError(f"axis must be 0, 1 or 2, got {axis!r}")
        if not (length > 0):
            raise ValueError(f"the periodic length must be positive, got {length!r}")
        self._periodic.append((int(axis), float(x0), float(length)))
        return self

    # --- assembling --------------------------------------------------------------------------------------------
    def finish(self):
        """Assemble the arrays (called by the scene when it is built). Returns self."""
        if not self._parts:
            raise ValueError("the surface geometry is empty: add triangles, a box, an open tank, a cylinder or a mesh")
        offsets = np.cumsum([0] + [len(p.vertices) for p in self._parts])
        vertices = np.concatenate([p.vertices for p in self._parts])
        elements = np.concatenate([p.triangles + o for p, o in zip(self._parts, offsets)])
        shift = np.zeros((len(elements), 3, 3))
        vertex_map = np.arange(len(vertices))
        wall = np.repeat(np.arange(len(self._parts)), np.diff(offsets))
        tol = 1e-3 * min(p.dx for p in self._parts)
        for axis, x0, length in self._periodic:
            vertices, wall, elements, shift, vertex_map = _identify(vertices, wall, elements, shift, vertex_map,
                                                                    axis, x0, length, tol)
        self.vertices, self.elements, self.corner_shift = vertices, elements.astype(np.int64), shift
        self._vertex_map, self._offsets = vertex_map, offsets
        self.wall_id = np.concatenate([np.full(len(p.triangles), i) for i, p in enumerate(self._parts)])
        self.source_facet = np.concatenate([p.source_facet for p in self._parts])
        corners = self.corners()
        cross = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
        twice = np.linalg.norm(cross, axis=1)
        self.areas = 0.5 * twice
        self.measures = self.areas
        self.normals = cross / twice[:, None]
        self.centres = corners.mean(axis=1)
        self.max_corner_distance = float(np.linalg.norm(corners - self.centres[:, None], axis=2).max())
        vn = np.zeros((len(vertices), 3))
        total = np.zeros(len(vertices))
        for j in range(3):
            np.add.at(vn, self.elements[:, j], cross)
            np.add.at(total, self.elements[:, j], twice)
        norm = np.linalg.norm(vn, axis=1)
        fold = np.flatnonzero(norm <= 1e-9 * total)
        if fold.size:
            raise ValueError(f"{fold.size} wall vertices have element normals that cancel (a zero-thickness fold), "
                             f"the first at {_point(vertices[fold[0]])}: check the fluid_side of the surfaces, or "
                             f"keep the two faces of a thin wall apart")
        self.vertex_normals = vn / norm[:, None]
        return self

    def corners(self):
        """The corner positions of every element, (M, 3, 3): vertex positions plus `corner_shift`."""
        return self.vertices[self.elements] + self.corner_shift


    # --- queries of the checks and the coupling ----------------------------------------------------------------
    def closed_surfaces(self):
        """The walls that are closed surfaces (every edge in two of their triangles, once each way; none across a
        periodic face), as (vertices (K, 3), triangles (T, 3) oriented outwards from the enclosed volume,
        fluid_inside, name), one tuple each."""
        out = []
        for w, name in enumerate(self.names):
            sel = self.wall_id == w
            tri = self.elements[sel]
            if np.any(self.corner_shift[sel]) or not _is_closed(tri):
                continue
            c = self.corners()[sel]
            fluid_inside = float(np.einsum("ij,ij->", c[:, 0], np.cross(c[:, 1], c[:, 2]))) < 0
            used, local = np.unique(tri, return_inverse=True)
            local = local.reshape(tri.shape)
            out.append((self.vertices[used], local[:, ::-1] if fluid_inside else local, fluid_inside, name))
        return out

    def open_edges(self):
        """Free edges of the open surfaces (those in a single triangle of their wall, an open tank's rim), as
        (segments (E, 2, 3), the wall name of each): an edge lying on another wall's surface (a pile's foot on
        the floor) is not free."""
        segments, names = [], []
        corners = self.corners()
        for w, name in enumerate(self.names):
            sel = np.flatnonzero(self.wall_id == w)
            tri = self.elements[sel]
            a = np.concatenate([tri, np.roll(tri, -1, axis=1)]).reshape(2, -1, 3)
            keys = np.sort(np.stack([a[0].ravel(), a[1].ravel()], axis=1), axis=1)
            _, inverse, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
            free = np.flatnonzero(counts[inverse.ravel()] == 1)
            if not free.size:
                continue
            elem, j = free // 3, free % 3
            seg = np.stack([corners[sel[elem], j], corners[sel[elem], (j + 1) % 3]], axis=1)
            probes = np.concatenate([seg[:, 0], seg[:, 1], seg.mean(axis=1)])
            on_other = self._on_other_walls(probes, w).reshape(3, -1).all(axis=0)
            segments.append(seg[~on_other])
            names += [name] * int(np.count_nonzero(~on_other))
        return (np.concatenate(segments) if segments else np.zeros((0, 2, 3))), names

    def facet_weights(self, name):
        """For the wall `name` added by `add_mesh_boundary`: each vertex particle's facet and the weights of the
        facet's nodes (barycentric on a triangle, bilinear on a hexahedral face) that give its position, as a
        `FacetWeights` (vertex indices into `vertices`; a vertex merged across a periodic face is listed with the
        weights of its own side). Needs `finish`."""
        if not hasattr(self, "vertices"):
            raise ValueError("facet_weights needs the finished geometry: call finish() first")
        hits = [i for i, n in enumerate(self.names) if n == name]
        mesh = [i for i in hits if self._parts[i].facet_data is not None]
        if len(mesh) != 1:
            raise ValueError(f"no single mesh boundary is named {name!r} (walls of that name: {len(hits)}, from a "
                             f"mesh: {len(mesh)}): give each add_mesh_boundary its own name")
        i = mesh[0]
        facets, nodes, weights = self._parts[i].facet_data
        vertices = self._vertex_map[self._offsets[i]: self._offsets[i + 1]]
        return FacetWeights(vertices, facets.astype(np.int64), nodes.astype(np.int64), weights)

    # --- helpers -----------------------------------------------------------------------------------------------
    def _add(self, part, name):
        self.names.append(name or f"wall{len(self.names)}")
        self._parts.append(part)
        return self

    def _add_box(self, lower, upper, dx, fluid_inside, name, top):
        _check_dx(dx)
        lo, hi = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
        if lo.shape != (3,) or hi.shape != (3,) or not np.all(hi > lo):
            raise ValueError(f"box upper {upper} must exceed lower {lower} in each of 3 coordinates")
        n = np.array([_count(hi[a] - lo[a], dx) for a in range(3)])
        ijk = np.indices(n + 1).reshape(3, -1).T
        on = np.any((ijk == 0) | (ijk == n), axis=1)
        ids = np.full(n + 1, -1)
        ids[tuple(ijk[on].T)] = np.arange(np.count_nonzero(on))
        points = np.stack([np.linspace(lo[a], hi[a], n[a] + 1)[ijk[on, a]] for a in range(3)], axis=1)
        tri = []
        for axis in range(3):
            for side in (0, 1):
                if axis == 2 and side == 1 and not top:
                    continue
                index = [slice(None)] * 3
                index[axis] = side * n[axis]
                g = ids[tuple(index)]
                g = g.T if axis == 1 else g  # grid over (axis + 1, axis + 2): quads with normal +axis
                quads = np.stack([g[:-1, :-1], g[1:, :-1], g[1:, 1:], g[:-1, 1:]], axis=-1).reshape(-1, 4)
                t = _split_quads(quads)
                tri.append(t if side == 1 else t[:, ::-1])  # outwards
        tri = np.concatenate(tri)
        return self._add(_Part(points, tri[:, ::-1] if fluid_inside else tri, dx), name)

    def _on_other_walls(self, x, wall):
        """Mask of the points x (N, 3) within 1e-6 max_corner_distance of the elements of walls other than
        `wall`."""
        other = np.flatnonzero(self.wall_id != wall)
        if not other.size:
            return np.zeros(len(x), dtype=bool)
        tol = 1e-6 * self.max_corner_distance
        lists = cKDTree(self.centres[other]).query_ball_point(x, self.max_corner_distance + tol)
        counts = np.array([len(c) for c in lists])
        if not counts.sum():
            return np.zeros(len(x), dtype=bool)
        point = np.repeat(np.arange(len(x)), counts)
        elem = other[np.concatenate([np.asarray(c, dtype=np.int64) for c in lists])]
        c = self.corners()[elem]
        foot, _ = closest_point_on_triangles(x[point], c[:, 0], c[:, 1], c[:, 2])
        near = np.linalg.norm(foot - x[point], axis=1) <= tol
        return np.bincount(point[near], minlength=len(x)) > 0


def closest_point_on_triangles(p, a, b, c):
    """The points of the triangles (a, b, c) (each (N, 3)) nearest to the points p (N, 3), and their barycentric
    coordinates (N, 3), exactly zero on the edges and corners the nearest points lie on (Ericson 2005, 5.1.5)."""
    p, a, b, c = (np.ascontiguousarray(v, dtype=np.float64) for v in (p, a, b, c))
    bary = np.empty((len(p), 3))
    _closest_all(p, a, b, c, bary)
    return bary[:, :1] * a + bary[:, 1:2] * b + bary[:, 2:] * c, bary


@njit(cache=True)
def _closest_all(p, a, b, c, bary):
    """bary[i] = closest_barycentric(p[i], a[i], b[i], c[i])."""
    for i in range(len(p)):
        bary[i, 0], bary[i, 1], bary[i, 2] = closest_barycentric(p[i], a[i], b[i], c[i])


@njit(cache=True)
def closest_barycentric(p, a, b, c):
    """The barycentric coordinates (3 floats) of the point of triangle (a, b, c) nearest to p (arrays (3,)): the
    Voronoi regions of the corners, then of the edges, then the face (Ericson 2005, 5.1.5)."""
    ab0, ab1, ab2 = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    ac0, ac1, ac2 = c[0] - a[0], c[1] - a[1], c[2] - a[2]
    ap0, ap1, ap2 = p[0] - a[0], p[1] - a[1], p[2] - a[2]
    d1, d2 = ab0 * ap0 + ab1 * ap1 + ab2 * ap2, ac0 * ap0 + ac1 * ap1 + ac2 * ap2
    if d1 <= 0.0 and d2 <= 0.0:
        return 1.0, 0.0, 0.0
    bp0, bp1, bp2 = p[0] - b[0], p[1] - b[1], p[2] - b[2]
    d3, d4 = ab0 * bp0 + ab1 * bp1 + ab2 * bp2, ac0 * bp0 + ac1 * bp1 + ac2 * bp2
    if d3 >= 0.0 and d4 <= d3:
        return 0.0, 1.0, 0.0
    vc = d1 * d4 - d3 * d2
    if vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
        v = d1 / (d1 - d3)
        return 1.0 - v, v, 0.0
    cp0, cp1, cp2 = p[0] - c[0], p[1] - c[1], p[2] - c[2]
    d5, d6 = ab0 * cp0 + ab1 * cp1 + ab2 * cp2, ac0 * cp0 + ac1 * cp1 + ac2 * cp2
    if d6 >= 0.0 and d5 <= d6:
        return 0.0, 0.0, 1.0
    vb = d5 * d2 - d1 * d6
    if vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
        w = d2 / (d2 - d6)
        return 1.0 - w, 0.0, w
    va = d3 * d6 - d5 * d4
    if va <= 0.0 and d4 - d3 >= 0.0 and d5 - d6 >= 0.0:
        w = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        return 0.0, 1.0 - w, w
    den = 1.0 / (va + vb + vc)
    return 1.0 - (vb + vc) * den, vb * den, vc * den


# --- refinement ------------------------------------------------------------------------------------------------
def _refine(points, patches, dx):
    """Refine patches (triangles (Q, 3) or (Q, 4) corner indices into points, a 4th index >= 0 making a bilinear
    quad) to edges <= dx as in the module docstring. Returns (vertices (K, 3), triangles (M, 3), the patch of each
    triangle (M,), the patch of each vertex (K,) and the vertex's reference coordinates in it (K, 2)); the input
    points are the first vertices, unchanged."""
    r = _Refinement(np.asarray(points, dtype=float), np.asarray(patches, dtype=np.int64), float(dx))
    return r.result()


class _Refinement:
    """The three steps of the module docstring on a set of patches; vertices and triangles kept in lists."""

    def __init__(self, points, patches, dx):
        if patches.shape[1] == 3:
            patches = np.pad(patches, ((0, 0), (0, 1)), constant_values=-1)
        self.patches, self.dx, self.limit = patches, dx, dx * (1.0 + 1e-9)
        self.corner_pos = [tuple(map(tuple, points[q[q >= 0]])) for q in patches]
        self.pos = list(map(tuple, points))
        self.vpatch, self.vref = [-1] * len(points), [(0.0, 0.0)] * len(points)
        self.tri, self.tpatch, self.tref, self.alive = [], [], [], []
        self.edge_points, self.edge_tris, self.midpoints = {}, {}, {}
        for q, patch in enumerate(patches):
            for corners, refs in (_QUAD_HALVES if patch[3] >= 0 else (((0, 1, 2), _TRI_REFS),)):
                self._fill(q, corners, [int(patch[c]) for c in corners], refs)
        for k, t in enumerate(self.tri):
            for v, ref in zip(t, self.tref[k]):
                if self.vpatch[v] < 0:
                    self.vpatch[v], self.vref[v] = self.tpatch[k], ref
        work = list(range(len(self.tri)))
        while work:
            t = work.pop()
            if self.alive[t] and self._length(self._longest(t)) > self.limit:
                work.extend(self._bisect(t))

    def result(self):
        """(vertices, triangles, triangle patches, vertex patches, vertex reference coordinates) as arrays."""
        keep = np.flatnonzero(self.alive)
        return (np.array(self.pos), np.array(self.tri, dtype=np.int64).reshape(-1, 3)[keep],
                np.array(self.tpatch, dtype=np.int64)[keep], np.array(self.vpatch, dtype=np.int64),
                np.array(self.vref))

    # step 1: the split of an input edge, shared by the triangles on it
    def _side(self, q, u, v, ru, rv, diagonal):
        """The vertices from corner u to corner v (reference coordinates ru, rv in patch q) and their reference
        coordinates; the edge is split the first time it is met. A quad's diagonal is the quad's own."""
        key = (min(u, v), max(u, v), q if diagonal else -1)
        ids = self.edge_points.get(key)
        if ids is None:
            n = _count(math.dist(self.pos[u], self.pos[v]), self.dx)
            r0, r1 = (ru, rv) if u <= v else (rv, ru)
            ids = [key[0]] + [self._vertex(q, _lerp(r0, r1, k / n)) for k in range(1, n)] + [key[1]]
            self.edge_points[key] = ids
        n = len(ids) - 1
        ids = ids if u <= v else ids[::-1]
        return ids, [_lerp(ru, rv, k / n) for k in range(n + 1)]

    # step 2: layers between the split edges
    def _fill(self, q, local, corners, refs):
        """Fill the reference triangle of patch q with corners `local` (0-3 in the patch), `corners` (point
        indices) and `refs` (reference coordinates)."""
        diag = self.patches[q][3] >= 0
        sides = [list(zip(*self._side(q, corners[i], corners[(i + 1) % 3], refs[i], refs[(i + 1) % 3],
                                      diag and {local[i], local[(i + 1) % 3]} == {0, 2}))) for i in range(3)]
        counts = [len(side) - 1 for side in sides]  # side i runs from corner i to corner i + 1, [(vertex, ref)]

        def rank(k):  # apex k, between side k - 1 (into it) and side k (out of it)
            n1, n2 = counts[k - 1], counts[k]
            return min(n1, n2) == 1 and n1 != n2, abs(n1 - n2), -counts[(k + 1) % 3]

        c = min(range(3), key=rank)
        base, side_a, side_b = sides[(c + 1) % 3], sides[c][::-1], sides[(c + 2) % 3]  # A -> B, A -> C, B -> C
        mirrored = len(side_a) > len(side_b)  # then B plays A: the side with more points is always side_b
        if mirrored:
            base, side_a, side_b = base[::-1], side_b, side_a
        n_a, n_b = len(side_a) - 1, len(side_b) - 1
        ends = [0] if n_a == 1 else [(2 * i * (n_b - 1) + n_a - 1) // (2 * (n_a - 1)) for i in range(n_a)]
        lower = base
        for i in range(1, n_a + 1):
            upper = [side_a[n_a]] if i == n_a else self._chord(q, side_a[i], side_b[ends[i]])
            extras = side_b[ends[i - 1] + 1: ends[i]] if i < n_a else []
            for tri in _zip_layers(lower, extras, upper, self.pos):
                self._add_triangle(q, tri[::-1] if mirrored else tri)
            lower = upper

    def _chord(self, q, start, end):
        """The chord from side point `start` to side point `end` ((vertex, ref) each) split into parts <= dx."""
        m = _count(math.dist(self.pos[start[0]], self.pos[end[0]]), self.dx)
        refs = [_lerp(start[1], end[1], k / m) for k in range(1, m)]
        return [start] + [(self._vertex(q, r), r) for r in refs] + [end]

    # step 3: conforming longest-edge bisection
    def _bisect(self, t):
        """Bisect triangle t along its longest edge, after bisecting the neighbours across it whose longest edge
        it is not (Rivara); returns the new triangles."""
        if not self.alive[t]:
            return []
        e = self._longest(t)
        new = []
        while True:
            others = [s for s in self.edge_tris[e] if self.alive[s] and s != t]
            pending = [s for s in others if self._longest(s) != e]
            if not pending:
                break
            new += self._bisect(pending[0])
        for s in [t] + others:
            new += self._split(s, e)
        return new

    def _split(self, t, e):
        """Split triangle t at the midpoint of its edge e into two; returns them."""
        tri, refs = self.tri[t], self.tref[t]
        i = next(i for i in range(3) if {tri[i], tri[(i + 1) % 3]} == set(e))
        j, k = (i + 1) % 3, (i + 2) % 3
        r = _lerp(refs[i], refs[j], 0.5)
        if e not in self.midpoints:
            self.midpoints[e] = self._vertex(self.tpatch[t], r)
        m = self.midpoints[e]
        self.alive[t] = False
        q = self.tpatch[t]
        return [self._add_triangle(q, ((tri[i], refs[i]), (m, r), (tri[k], refs[k]))),
                self._add_triangle(q, ((m, r), (tri[j], refs[j]), (tri[k], refs[k])))]

    # bookkeeping
    def _vertex(self, q, ref):
        """A new vertex at reference coordinates ref of patch q; returns its index."""
        w = _weights(self.patches[q][3] >= 0, ref)
        self.pos.append(tuple(sum(wi * c[d] for wi, c in zip(w, self.corner_pos[q])) for d in range(3)))
        self.vpatch.append(q)
        self.vref.append(ref)
        return len(self.pos) - 1

    def _add_triangle(self, q, corners):
        """A new triangle of patch q with corners [(vertex, ref)] * 3; returns its index."""
        t = len(self.tri)
        self.tri.append(tuple(v for v, _ in corners))
        self.tref.append(tuple(r for _, r in corners))
        self.tpatch.append(q)
        self.alive.append(True)
        for i in range(3):
            key = _edge(self.tri[t][i], self.tri[t][(i + 1) % 3])
            self.edge_tris.setdefault(key, []).append(t)
        return t

    def _length(self, e):
        """The length of edge e."""
        return math.dist(self.pos[e[0]], self.pos[e[1]])

    def _longest(self, t):
        """The longest edge of triangle t (ties broken by the vertex indices)."""
        tri = self.tri[t]
        return max((_edge(tri[i], tri[(i + 1) % 3]) for i in range(3)), key=lambda e: (self._length(e), e))


def _zip_layers(lower, extras, upper, pos):
    """Triangles (of (vertex, ref) corners) between two chords `lower` and `upper` running the same way (upper
    towards the apex, a single point at the apex), by the shorter diagonal. `extras`: the points of the side
    between the chords' last points, appended to the lower chain; the last upper point, collinear with them, is
    then joined by one closing triangle."""
    if len(upper) == 1:
        return [(lower[i], lower[i + 1], upper[0]) for i in range(len(lower) - 1)]
    lo, up = lower + extras, (upper[:-1] if extras else upper)
    out = []
    i = j = 0
    p, s = len(lo) - 1, len(up) - 1
    while i < p or j < s:
        if j == s or (i < p and math.dist(pos[lo[i + 1][0]], pos[up[j][0]])
                      <= math.dist(pos[lo[i][0]], pos[up[j + 1][0]])):
            out.append((lo[i], lo[i + 1], up[j]))
            i += 1
        else:
            out.append((lo[i], up[j + 1], up[j]))
            j += 1
    if extras:
        out.append((lo[p], upper[-1], up[s]))
    return out


def _punch_holes(points, corner, u, v, cell, holes):
    """(points, triangles counter-clockwise in (u, v)) of the parallelogram's grid `points` (cells of sides `cell`)
    with the polygons `holes` left out (`SurfaceGeometry.add_rectangle`)."""
    from scipy.spatial import Delaunay

    spacing = min(cell)
    lengths = np.array([np.linalg.norm(u), np.linalg.norm(v)])
    frame = np.linalg.pinv(np.column_stack([u, v]))  # a point's (s, t) in [0, 1]^2, times `lengths` below
    normal = np.cross(u, v) / np.linalg.norm(np.cross(u, v))
    st = lambda x: ((np.asarray(x, dtype=float) - corner) @ frame.T) * lengths  # noqa: E731
    grid = st(points)
    keep = np.ones(len(grid), dtype=bool)
    rims = []
    for hole in holes:
        hole = np.asarray(hole, dtype=float)
        if hole.ndim != 2 or hole.shape[1] != 3 or len(hole) < 3:
            raise ValueError(f"a hole is a closed polygon of (P >= 3, 3) points, got shape {hole.shape}")
        off = np.abs((hole - corner) @ normal).max()
        rim = st(hole)
        margin = np.min(np.concatenate([rim, lengths - rim]))
        if off > 1e-9 * lengths.max() or margin < 0.6 * spacing:
            raise ValueError(f"a hole's points must lie in the rectangle's plane (off by up to {off:.3g}) and at "
                             f"least 0.6 of a grid cell ({0.6 * spacing:.4g}) inside its edges (the nearest is "
                             f"{margin:.4g} from one): move the hole or split the rectangle")
        sides = np.linalg.norm(rim - np.roll(rim, -1, axis=0), axis=1)
        if sides.min() <= 1e-9 * lengths.max():
            raise ValueError("a hole's rim repeats a point (give each corner once; the polygon closes itself)")
        keep &= ~inside_polygon(rim, grid) & (_distance_to_polygon(grid, rim) > 0.6 * spacing)
        rims.append(rim)
    kept = np.flatnonzero(keep)
    pts2 = np.concatenate([grid[kept], *rims])
    n_real = len(pts2)
    # a frame of points one cell outside: the rectangle's edges are then inside the triangulation (collinear
    # points on its hull would give flat triangles); triangles that use the frame are dropped
    counts = np.round(lengths / np.asarray(cell)).astype(int)
    i, j = np.meshgrid(np.arange(-1, counts[0] + 2), np.arange(-1, counts[1] + 2), indexing="ij")
    ring = (i == -1) | (j == -1) | (i == counts[0] + 1) | (j == counts[1] + 1)
    frame = np.column_stack([i[ring] * cell[0], j[ring] * cell[1]])
    sheared = np.concatenate([pts2, frame])
    sheared[:, 0] -= 1e-3 * cell[0] / cell[1] * sheared[:, 1]  # each cell's (0, 0)-(1, 1) diagonal the shorter
    tri = Delaunay(sheared).simplices
    tri = tri[np.all(tri < n_real, axis=1)]
    centroid = pts2[tri].mean(axis=1)
    out = np.zeros(len(tri), dtype=bool)
    for rim in rims:
        out |= inside_polygon(rim, centroid)
    tri = tri[~out]
    a, b, c = pts2[tri[:, 0]], pts2[tri[:, 1]], pts2[tri[:, 2]]
    flip = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]) < 0
    tri[flip] = tri[flip][:, ::-1]
    edges = {_edge(int(p), int(q)) for t in tri for p, q in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0]))}
    start = len(kept)
    for rim in rims:
        n = len(rim)
        missing = [k for k in range(n) if _edge(start + k, start + (k + 1) % n) not in edges]
        if missing:
            raise ValueError(f"{len(missing)} edges of a hole's rim are not kept by the floor's triangulation: "
                             f"give the rim edges of about the grid's spacing {spacing:.4g} or less")
        start += n
    xyz = np.concatenate([np.asarray(points)[kept], *[np.asarray(h, dtype=float) for h in holes]])
    _check_not_degenerate(xyz, tri)
    return xyz, tri.astype(np.int64)


def _distance_to_polygon(p, polygon):
    """Distance of the 2-D points p (N, 2) to the closed polygon's edges."""
    a, b = polygon, np.roll(polygon, -1, axis=0)
    ab = b - a
    t = np.clip(np.einsum("nkj,kj->nk", p[:, None, :] - a[None], ab) / np.einsum("kj,kj->k", ab, ab), 0.0, 1.0)
    foot = a[None] + t[..., None] * ab[None]
    return np.linalg.norm(p[:, None, :] - foot, axis=2).min(axis=1)


def _lerp(r0, r1, f):
    """The reference point a fraction f of the way from r0 to r1."""
    return (r0[0] + f * (r1[0] - r0[0]), r0[1] + f * (r1[1] - r0[1]))


def _edge(u, v):
    return (u, v) if u < v else (v, u)


def _count(length, dx):
    """The number of parts of at most dx a length is split into."""
    return max(1, int(math.ceil(length / dx - 1e-9)))


def _weights(quad, ref):
    """The weights of a patch's corners at reference coordinates ref = (s, t): linear on a triangle
    (1 - s - t, s, t, 0), bilinear on a quad."""
    s, t = ref
    if quad:
        return ((1 - s) * (1 - t), s * (1 - t), s * t, (1 - s) * t)
    return (1.0 - s - t, s, t, 0.0)


def _disc(cx, cy, radius, z, rim, dx, base):
    """A disc at height z bounded by the rim vertices (n,) (counter-clockwise from angle 0): rings of radius
    r i/J, i = 1..J-1, and the centre (new points numbered from `base`), zipped ring to ring by angle into
    triangles counter-clockwise seen from +z. Returns (new points, triangles)."""
    n_rings = _count(radius, dx)
    counts = [len(rim)]
    for i in range(n_rings - 1, 0, -1):
        counts.insert(0, max(3, min(counts[0], _count(2 * math.pi * radius * i / n_rings, dx))))
    pts, rings = [(cx, cy, z)], [[base]]
    for i, n in enumerate(counts[:-1], start=1):
        a = 2 * math.pi * np.arange(n) / n
        rho = radius * i / n_rings
        rings.append(list(base + len(pts) + np.arange(n)))
        pts += [(cx + rho * math.cos(t), cy + rho * math.sin(t), z) for t in a]
    rings.append(list(rim))
    tri = [(rings[1][j], rings[1][(j + 1) % len(rings[1])], base) for j in range(len(rings[1]))]
    for inner, outer in zip(rings[1:-1], rings[2:]):
        ni, no = len(inner), len(outer)
        i = j = 0
        while i < ni or j < no:
            if j < no and (i == ni or (j + 1) * ni <= (i + 1) * no):  # the outer ring's next point comes first
                tri.append((outer[j], outer[(j + 1) % no], inner[i % ni]))
                j += 1
            else:
                tri.append((outer[j % no], inner[(i + 1) % ni], inner[i]))
                i += 1
    return np.array(pts), np.array(tri, dtype=np.int64)


# --- input handling --------------------------------------------------------------------------------------------
def _check_dx(dx):
    try:
        ok = float(dx) > 0 and math.isfinite(float(dx))
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise ValueError(f"dx must be a positive number, got {dx!r}")


def _surface_arrays(points, triangles):
    """Validated (points (P, 3) float, triangles (T, 3) int64)."""
    pts = np.asarray(points, dtype=float)
    tri = np.asarray(triangles)
    if pts.ndim != 2 or pts.shape[1] != 3 or not np.all(np.isfinite(pts)):
        raise ValueError(f"a 3-D surface needs finite points of shape (P, 3), got shape {pts.shape}")
    if tri.ndim != 2 or tri.shape[1] != 3 or len(tri) == 0 or not np.issubdtype(tri.dtype, np.integer):
        raise ValueError(f"triangles must be a non-empty integer array of shape (T, 3), got {tri.shape} {tri.dtype}")
    if tri.min() < 0 or tri.max() >= len(pts):
        raise ValueError(f"triangle corner indices must lie in [0, {len(pts)}), got [{tri.min()}, {tri.max()}]")
    return pts, tri.astype(np.int64)


def _merge_points(points, polygons):
    """The polygons (T, k) with every point replaced by the first of the points within 1e-9 of the bounding-box
    diagonal of it (-1 entries kept)."""
    tol = 1e-9 * float(np.linalg.norm(np.ptp(points, axis=0)))
    pairs = cKDTree(points).query_pairs(tol, output_type="ndarray")
    n = len(points)
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, label = connected_components(graph, directed=False)
    first = np.full(label.max() + 1, n)
    np.minimum.at(first, label, np.arange(n))
    return np.where(polygons >= 0, first[label[np.maximum(polygons, 0)]], -1)


def _check_not_degenerate(points, tri):
    """Raise if a triangle has repeated corners or (nearly) zero area."""
    c = points[tri]
    cross = np.linalg.norm(np.cross(c[:, 1] - c[:, 0], c[:, 2] - c[:, 0]), axis=1)
    longest = np.max(np.linalg.norm(c - np.roll(c, 1, axis=1), axis=2), axis=1)
    bad = np.flatnonzero((cross <= 1e-12 * longest ** 2) | (tri[:, 0] == tri[:, 1]) | (tri[:, 1] == tri[:, 2])
                         | (tri[:, 2] == tri[:, 0]))
    if bad.size:
        raise ValueError(f"{bad.size} degenerate triangles (zero area or repeated corners), the first with corners "
                         f"{', '.join(_point(p) for p in c[bad[0]])}: remove them from the surface")


def _split_quads(polygons):
    """Triangles (T, 3) of triangles and quads ((T, 4), -1 in the 4th column of a triangle): a quad
    (0, 1, 2, 3) gives (0, 1, 2) and (0, 2, 3)."""
    if polygons.shape[1] == 3:
        return polygons
    quad = polygons[:, 3] >= 0
    return np.concatenate([polygons[:, :3], polygons[quad][:, [0, 2, 3]]])


def _reverse(polygons):
    """Each triangle or quad ((T, 4), -1 in the 4th column of a triangle) traversed the other way."""
    out = polygons[:, ::-1].copy()
    tri = polygons[:, 3] < 0
    out[tri] = polygons[tri][:, [2, 1, 0, 3]]
    return out


def _polygon_edges(polygons):
    """Directed edges (E, 2) of the polygons ((T, 4), -1 in the 4th column of a triangle) and their polygon."""
    k = np.where(polygons[:, 3] >= 0, 4, 3)
    edges, owner = [], []
    for j in range(4):
        has = j < k
        nxt = np.where((j + 1) % k == 0, polygons[:, 0], polygons[:, min(j + 1, 3)])
        edges.append(np.stack([polygons[has, j], nxt[has]], axis=1))
        owner.append(np.flatnonzero(has))
    return np.concatenate(edges), np.concatenate(owner)


def _orient_consistently(polygons, source):
    """Flip polygons so that every edge is run once each way (by breadth-first propagation over each connected
    piece); raise if the surface is not a closed orientable manifold."""
    edges, owner = _polygon_edges(polygons)
    key = np.sort(edges, axis=1)
    _, inverse, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    inverse = inverse.ravel()
    if np.any(counts != 2):
        raise ValueError(f"{source} is not a closed surface ({int(np.count_nonzero(counts == 1))} edges in one "
                         f"face, {int(np.count_nonzero(counts > 2))} in more than two): fluid_side 'outside' or "
                         f"'inside' needs one; give fluid_side='normal' or 'opposite' to use the file's orientation")
    order = np.argsort(inverse, kind="stable")
    pair = order.reshape(-1, 2)                      # the two edge slots of each undirected edge
    same = edges[pair[:, 0], 0] == edges[pair[:, 1], 0]  # run the same way: the two faces disagree
    a, b = owner[pair[:, 0]], owner[pair[:, 1]]
    n = len(polygons)
    neighbours = [[] for _ in range(n)]
    for x, y, s in zip(a.tolist(), b.tolist(), same.tolist()):
        neighbours[x].append((y, s))
        neighbours[y].append((x, s))
    flip = np.full(n, -1)
    for start in range(n):
        if flip[start] >= 0:
            continue
        flip[start] = 0
        stack = [start]
        while stack:
            x = stack.pop()
            for y, s in neighbours[x]:
                want = flip[x] ^ int(s)
                if flip[y] < 0:
                    flip[y] = want
                    stack.append(y)
                elif flip[y] != want:
                    raise ValueError(f"{source} is not orientable (a Moebius-like surface): it encloses no volume")
    out = polygons.copy()
    out[flip == 1] = _reverse(polygons[flip == 1])
    return out


def cyclic_quads(points, nodes):
    """The 4 nodes of each quad (F, 4) in cyclic order: of the three cycles, the one of least perimeter."""
    cycles = np.array([[0, 1, 2, 3], [0, 1, 3, 2], [0, 2, 1, 3]])
    c = points[nodes]
    perimeter = np.stack([np.linalg.norm(c[:, cyc] - c[:, np.roll(cyc, -1)], axis=2).sum(axis=1)
                          for cyc in cycles], axis=1)
    return np.take_along_axis(nodes, cycles[np.argmin(perimeter, axis=1)], axis=1)


def _signed_volume(points, tri):
    c = points[tri]
    return float(np.einsum("ij,ij->", c[:, 0], np.cross(c[:, 1], c[:, 2]))) / 6.0


def _is_closed(tri):
    """Whether every directed edge of the triangles (T, 3) appears once and its reverse once."""
    e = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    k = int(tri.max()) + 1
    directed = np.sort(e[:, 0] * k + e[:, 1])
    return bool(np.all(np.diff(directed) > 0) and np.array_equal(directed, np.sort(e[:, 1] * k + e[:, 0])))


def _identify(vertices, wall, elements, shift, vertex_map, axis, x0, length, tol):
    """Merge the vertices at x0 + length along `axis` into their partners at x0 on the same wall (`wall` (K,):
    each vertex's), the corners that used them shifted by `length`; drop the merged vertices. Returns (vertices,
    wall, elements, shift, vertex_map)."""
    x = vertices[:, axis]
    outside = np.flatnonzero((x < x0 - tol) | (x > x0 + length + tol))
    if outside.size:
        raise ValueError(f"{outside.size} wall vertices lie outside the periodic range [{x0:g}, {x0 + length:g}] "
                         f"along axis {axis} (the first at {_point(vertices[outside[0]])}): the walls of a periodic "
                         f"direction must span exactly one period")
    high, low = np.flatnonzero(np.abs(x - (x0 + length)) <= tol), np.flatnonzero(np.abs(x - x0) <= tol)
    if not high.size or not low.size:
        raise ValueError(f"no wall vertex lies at {'x0 + length' if not high.size else 'x0'} = "
                         f"{x0 + (length if not high.size else 0.0):g} along axis {axis}: the walls must reach both "
                         f"ends of the period")
    target = np.arange(len(vertices))
    for w in np.unique(wall[high]):  # a partner on the same wall: walls share no vertex
        hi, lo = high[wall[high] == w], low[wall[low] == w]
        image = vertices[hi].copy()
        image[:, axis] -= length
        dist, match = cKDTree(vertices[lo]).query(image) if lo.size else (np.full(len(hi), np.inf), None)
        lonely = np.flatnonzero(dist > tol)
        if lonely.size:
            raise ValueError(f"{lonely.size} wall vertices at x0 + length have no partner at x0 on their wall along "
                             f"axis {axis} (the first at {_point(vertices[hi[lonely[0]]])}): mesh both ends of the "
                             f"period alike")
        target[hi] = lo[match]
    moved = np.isin(elements, high)
    shift = shift.copy()
    shift[..., axis] += np.where(moved, length, 0.0)
    elements = target[elements]
    if np.any((elements[:, 0] == elements[:, 1]) | (elements[:, 1] == elements[:, 2])
              | (elements[:, 2] == elements[:, 0])):
        raise ValueError(f"an element spans the whole period along axis {axis}: the period must be at least two "
                         f"elements long")
    keep = np.ones(len(vertices), dtype=bool)
    keep[high] = False
    index = np.cumsum(keep) - 1
    return vertices[keep], wall[keep], index[elements], shift, index[target[vertex_map]]



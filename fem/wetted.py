"""The interface side of a structure: a named boundary as an ordered list of facets.

What the coupling calls: ``coordinates(k)`` / ``velocities(k)`` (current positions and velocities of
the k + 1 split points of every facet), ``apply_facet_forces(forces)`` (a force per facet or per
sub-element), ``displacement_at(points)`` / ``velocity_at(points)``.

Conservative load mapping (Farhat et al. 1998, CMAME 157:95; de Boer et al. 2007, CMAME 196:1515):
a force F_k on sub-element k = [s_k, s_k+1] of a facet (reference parameter s in [0, 1], equal
sub-intervals) is a traction uniform in s on that sub-element, so the load on facet node i is

    f_i = F_k / (s_k+1 - s_k) * int_{s_k}^{s_k+1} N_i(s) ds,

integrated exactly (2-point Gauss-Legendre per sub-element; N_i are of degree <= 2).  Because
sum_i N_i = 1 the nodal loads sum to the given forces, and because x(s) = sum_i N_i(s) x_i the
moment of the nodal loads about any point equals that of the forces F_k acting at the mean point of
their sub-elements, in the reference and in the current configuration (dead loads, total Lagrangian).
"""
import numpy as np
from skfem import FacetBasis, LinearForm, asm

from .mesh import check_boundaries

__all__ = ["WettedBoundary", "facet_shape_functions"]

_GAUSS2 = np.array([0.5 - 0.5 / np.sqrt(3.0), 0.5 + 0.5 / np.sqrt(3.0)])


def facet_shape_functions(s: np.ndarray, order: int) -> np.ndarray:
    """Lagrange shape functions on a 1-D facet, nodes ordered (start, end[, midpoint]), shape (len(s), n_nodes).

    P1: (1 - s, s);  P2: ((1 - s)(1 - 2 s), s (2 s - 1), 4 s (1 - s)).
    """
    s = np.asarray(s, dtype=float)
    if order == 1:
        return np.stack([1.0 - s, s], axis=-1)
    if order == 2:
        return np.stack([(1.0 - s) * (1.0 - 2.0 * s), s * (2.0 * s - 1.0), 4.0 * s * (1.0 - s)], axis=-1)
    raise ValueError(f"facet order must be 1 or 2, got {order}")


def _order_chain(facets: np.ndarray, mesh) -> tuple[np.ndarray, np.ndarray]:
    """Order 2-D boundary facets into chains (end of one = start of the next), with the body on the left.

    Returns (facet indices, their (start, end) vertices), chains concatenated.
    """
    ends = mesh.facets[:, facets].T.copy()
    # orient each facet so that the element lies on its left (counter-clockwise traversal)
    elem = mesh.f2t[0, facets]
    centre = mesh.p[:, mesh.t[:, elem]].mean(axis=1)
    a, b = mesh.p[:, ends[:, 0]], mesh.p[:, ends[:, 1]]
    cross = (b[0] - a[0]) * (centre[1] - a[1]) - (b[1] - a[1]) * (centre[0] - a[0])
    ends[cross < 0] = ends[cross < 0, ::-1]
    start_of = {int(v): i for i, v in enumerate(ends[:, 0])}
    has_pred = set(int(v) for v in ends[:, 1])
    used = np.zeros(len(facets), dtype=bool)
    order = []
    # open chains first (start vertex that no facet ends at), then closed loops
    heads = [i for i in range(len(facets)) if int(ends[i, 0]) not in has_pred]
    heads += list(range(len(facets)))
    for h in heads:
        i = h
        while not used[i]:
            used[i] = True
            order.append(i)
            nxt = start_of.get(int(ends[i, 1]))
            if nxt is None:
                break
            i = nxt
    order = np.array(order, dtype=np.int64)
    return facets[order], ends[order]


class WettedBoundary:
    """The facets of boundary ``name`` of a ``Structure``, ordered, with their nodes and dofs.

    2-D: facets are ordered along the boundary (body on the left of each facet), nodes per facet
    (start, end[, midpoint]).  3-D: facets in index order; forces are per facet (k = 1).
    Attributes: ``facets`` (mesh facet indices), ``n_facets``, ``dofs`` (n_facets, n_nodes, dim),
    ``X`` (reference node coordinates, n_facets, n_nodes, dim), ``node_dofs`` (2-D: the (x dofs, y dofs) of
    each of the boundary's nodes once).
    """

    def __init__(self, structure, name: str):
        check_boundaries(structure.mesh, [name])
        self.structure, self.name = structure, name
        b, mesh, dim = structure.basis, structure.mesh, structure.dim
        facets = np.asarray(mesh.boundaries[name], dtype=np.int64)
        self.dim = dim
        if dim == 2:
            self.facets, ends = _order_chain(facets, mesh)
            nfd = b.facet_dofs.shape[0] // dim if b.facet_dofs.size else 0
            if nfd not in (0, 1):
                raise ValueError("wetted facets support P1/Q1 or P2/Q2 elements only")
            self.order = 1 + nfd
            cols = [b.nodal_dofs[:, ends[:, 0]].T, b.nodal_dofs[:, ends[:, 1]].T]
            if nfd:
                cols.append(b.facet_dofs[:, self.facets].T)
            self.dofs = np.stack(cols, axis=1)                     # (nf, nloc, dim)
            self.X = b.doflocs[:, self.dofs[:, :, 0]].transpose(1, 2, 0)   # (nf, nloc, dim)
            ux, first = np.unique(self.dofs[..., 0], return_index=True)
            self.node_dofs = (ux, self.dofs[..., 1].ravel()[first])        # each node once: its x and y dofs
        else:
            self.facets = np.sort(facets)
            self.order = None
            self._fbasis = FacetBasis(mesh, structure.element, facets=self.facets)
            self.dofs = None
            self.X = mesh.p[:, mesh.facets[:, self.facets]].transpose(2, 1, 0)  # facet vertices (nf, nv, 3)
        self.n_facets = len(self.facets)

    # --- geometry -----------------------------------------------------------------------------
    def split_values(self, field: np.ndarray, k: int = 1) -> np.ndarray:
        """A full dof vector ``field`` (u, v, ...) at the k + 1 split points of every facet, (n_facets, k+1, dim)
        (x(s) = sum_i N_i(s) x_i); in 3-D (k = 1 only) at the facet vertices."""
        if self.dim != 2:
            if int(k) != 1:
                raise NotImplementedError("3-D facets are not split: use k = 1 (the facet vertices)")
            verts = self.structure.mesh.facets[:, self.facets].T                 # (nf, nv)
            dofs = self.structure.basis.nodal_dofs[:, verts].transpose(1, 2, 0)  # (nf, nv, dim)
            return field[dofs]
        s = np.linspace(0.0, 1.0, int(k) + 1)
        N = facet_shape_functions(s, self.order)                   # (k+1, nloc)
        return np.einsum("jn,fnd->fjd", N, field[self.dofs])

    def reference_coordinates(self, k: int = 1) -> np.ndarray:
        """Reference positions of the k + 1 equally spaced (in s) split points per facet, (n_facets, k+1, dim);
        in 3-D (k = 1 only) the facet vertices, (n_facets, n_vertices, 3)."""
        if self.dim != 2:
            if int(k) != 1:
                raise NotImplementedError("3-D facets are not split: use k = 1 (the facet vertices)")
            return self.X.copy()
        s = np.linspace(0.0, 1.0, int(k) + 1)
        return np.einsum("jn,fnd->fjd", facet_shape_functions(s, self.order), self.X)

    def coordinates(self, k: int = 1) -> np.ndarray:
        """Current positions x = X + u of the split points, (n_facets, k+1, dim); point j of facet i+1 at
        j = 0 equals point k of facet i along a chain."""
        return self.reference_coordinates(k) + self.split_values(self.structure.u, k)

    def velocities(self, k: int = 1) -> np.ndarray:
        """Current velocities of the split points, (n_facets, k+1, dim)."""
        return self.split_values(self.structure.v, k)

    def sub_element_means(self, k: int) -> np.ndarray:
        """Mean current position of each of the k sub-elements of every facet (2-D), (n_facets * k, 2): the point
        at which a sub-element force acts in the moment identity of the conservative mapping (module docstring)."""
        x = self.X + self.structure.u[self.dofs]                         # (nf, nloc, 2) current node positions
        return np.einsum("kn,fnd->fkd", self._sub_element_weights(k), x).reshape(-1, self.dim)

    def _sub_element_weights(self, k: int) -> np.ndarray:
        """(k, nloc): mean of N_i over each of k equal sub-intervals of s (exact: 2-point Gauss, degree <= 2)."""
        edges = np.linspace(0.0, 1.0, k + 1)
        sq = edges[:-1, None] + np.diff(edges)[:, None] * _GAUSS2[None, :]
        return 0.5 * facet_shape_functions(sq, self.order).sum(axis=1)

    def load_moment(self, loads, about) -> float:
        """Moment (z) about the point ``about`` of a global nodal load vector, nodes at their current positions
        (2-D): sum_i (x_i - about) x f_i over the nodes of this boundary."""
        if self.dim != 2:
            raise NotImplementedError("load_moment is 2-D")
        f = np.asarray(loads, dtype=float)
        ux, uy = self.node_dofs
        doflocs = self.structure.basis.doflocs
        x = doflocs[0, ux] + self.structure.u[ux] - about[0]
        y = doflocs[1, uy] + self.structure.u[uy] - about[1]
        return float(np.sum(x * f[uy] - y * f[ux]))

    # --- loads --------------------------------------------------------------------------------
    def nodal_loads(self, forces) -> np.ndarray:
        """Global load vector of the forces per facet, or per sub-element (shape (n_facets * k, dim),
        sub-elements ordered along each facet, facets in ``self.facets`` order); see module docstring."""
        F = np.asarray(forces, dtype=float)
        if F.ndim != 2 or F.shape[1] != self.dim or F.shape[0] % self.n_facets:
            raise ValueError(f"forces must have shape (n_facets * k, {self.dim}) with n_facets = "
                             f"{self.n_facets}, got {F.shape}")
        k = F.shape[0] // self.n_facets
        out = np.zeros(self.structure.N)
        if self.dim == 2:
            W = self._sub_element_weights(k)                              # (k, nloc): mean of N_i on sub-element
            loads = np.einsum("kn,fkd->fnd", W, F.reshape(self.n_facets, k, self.dim))
            np.add.at(out, self.dofs.ravel(), loads.ravel())
            return out
        if k != 1:
            raise ValueError("3-D wetted boundaries take one force per facet (k = 1)")
        fb = self._fbasis
        area = np.sum(fb.dx, axis=1)                                      # (nf,)
        t = (F / area[:, None]).T[:, :, None] * np.ones_like(fb.dx)[None]  # (dim, nf, nqp)
        return asm(_traction_form, fb, t=t)

    def apply_facet_forces(self, forces) -> None:
        """Set the structure's facet load vector from ``forces`` (held constant until the next call)."""
        self.structure.f_facets = self.nodal_loads(forces)

    # --- point evaluation ---------------------------------------------------------------------
    def locate(self, points, tol: float = 1e-8):
        """(facet position, s) of reference ``points`` on this boundary; raise if a point is farther than
        ``tol`` x (facet length) from every facet."""
        if self.dim != 2:
            raise NotImplementedError("locate is 2-D; in 3-D use Structure.displacement_at")
        P = np.atleast_2d(np.asarray(points, dtype=float))
        if P.shape[1] != 2:
            raise ValueError(f"points must have shape (n, 2), got {P.shape}")
        A, B = self.X[:, 0], self.X[:, 1]
        AB = B - A
        L2 = np.einsum("fd,fd->f", AB, AB)
        s = np.einsum("pfd,fd->pf", P[:, None, :] - A[None], AB) / L2[None]
        s = np.clip(s, 0.0, 1.0)
        d = np.linalg.norm(P[:, None, :] - (A[None] + s[..., None] * AB[None]), axis=2)
        i = np.argmin(d, axis=1)
        dist = d[np.arange(len(P)), i]
        bad = dist > tol * np.sqrt(L2[i])
        if np.any(bad):
            raise ValueError(f"points {P[bad].tolist()} are not on boundary {self.name!r}")
        return i, s[np.arange(len(P)), i]

    def _at(self, points, field):
        if self.dim != 2:
            return self.structure._probe(points, field)
        i, s = self.locate(points)
        N = facet_shape_functions(s, self.order)
        return np.einsum("pn,pnd->pd", N, field[self.dofs[i]])

    def displacement_at(self, points) -> np.ndarray:
        """u at reference points on this boundary, (n_points, dim)."""
        return self._at(points, self.structure.u)

    def velocity_at(self, points) -> np.ndarray:
        """v at reference points on this boundary, (n_points, dim)."""
        return self._at(points, self.structure.v)


@LinearForm
def _traction_form(v, w):
    """int t . v dGamma for a traction field t given at the facet quadrature points."""
    return sum(np.asarray(w.t)[i] * np.asarray(v)[i] for i in range(np.asarray(v).shape[0]))

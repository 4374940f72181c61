"""Cell-list neighbour search (Numba): particles binned in cells of side >= 2h, sorted by cell.

After `CellList.update`, particle arrays are permuted so each cell's particles are contiguous, and for every
cell a short table of *segments* (runs of x-adjacent cells, with the periodic image shift to add to the
neighbour's position) lists where its neighbours live. A pair loop is then

    for k in range(seg_count[c]):
        for j in range(cell_start[seg_lo[c, k]], cell_start[seg_hi[c, k] + 1]):
            r_ij = x_i - (x_j + seg_shift[c, k])

which works unchanged in 2-D and 3-D and with any mix of periodic and open directions.
"""
import math

import numpy as np
from numba import njit, prange

from .capacity import resize_rows
from .state import array_state


@njit(cache=True, inline="always")
def segment_range(start, seg_lo, seg_hi, c, k):
    """Index range [lo, hi) of the points (in `start`'s binning) in segment k of cell c."""
    return start[seg_lo[c, k]], start[seg_hi[c, k] + 1]


@njit(cache=True, inline="always")
def shifted(pos, i, seg_shift, c, k, sign):
    """pos[i] + sign * (periodic image shift of segment k of cell c), as three floats."""
    return (pos[i, 0] + sign * seg_shift[c, k, 0], pos[i, 1] + sign * seg_shift[c, k, 1],
            pos[i, 2] + sign * seg_shift[c, k, 2])


@njit(cache=True, parallel=True)
def gather(src, order, dst):
    """dst[i] = src[order[i]] for 1-D arrays."""
    for i in prange(order.shape[0]):
        dst[i] = src[order[i]]


@njit(cache=True, parallel=True)
def gather_rows(src, order, dst):
    """dst[i, :] = src[order[i], :] for 2-D arrays."""
    for i in prange(order.shape[0]):
        j = order[i]
        for k in range(src.shape[1]):
            dst[i, k] = src[j, k]


@njit(cache=True, parallel=True)
def _bin(pos, dim, origin, inv_cs, ncell, cell_of):
    """Cell index (x fastest) of every particle; positions must lie inside the grid."""
    for i in prange(pos.shape[0]):
        c = 0
        stride = 1
        for d in range(dim):
            k = int((pos[i, d] - origin[d]) * inv_cs[d])
            if k >= ncell[d]:
                k = ncell[d] - 1
            if k < 0:
                k = 0
            c += k * stride
            stride *= ncell[d]
        cell_of[i] = c


@njit(cache=True)
def _counting_sort(cell_of, ncells, cell_start, order):
    """Stable counting sort: order[new] = old index; cell_start[c]..cell_start[c+1] is cell c's run."""
    cell_start[: ncells + 1] = 0
    for i in range(cell_of.shape[0]):
        cell_start[cell_of[i] + 1] += 1
    for c in range(ncells):
        cell_start[c + 1] += cell_start[c]
    # use order as a scatter with a running cursor kept in cell_start shifted by one slot
    for i in range(cell_of.shape[0]):
        c = cell_of[i]
        order[cell_start[c]] = i
        cell_start[c] += 1
    for c in range(ncells, 0, -1):
        cell_start[c] = cell_start[c - 1]
    cell_start[0] = 0


@njit(cache=True)
def _segments(dim, ncell, m, periodic, box, seg_count, seg_lo, seg_hi, seg_shift):
    """Neighbour segments of every cell: x-runs over the (2m+1)^(dim-1) neighbour rows within m cells,
    with the part of a run that wraps through a periodic x face split off with its image shift."""
    nx, ny, nz = ncell[0], ncell[1], ncell[2]
    rz = m if dim == 3 else 0
    for cz in range(nz):
        for cy in range(ny):
            for cx in range(nx):
                c = cx + nx * (cy + ny * cz)
                n = 0
                for dz in range(-rz, rz + 1):
                    z = cz + dz
                    sz = 0.0
                    if z < 0 or z >= nz:
                        if not periodic[2]:
                            continue
                        sz = -box[2] if z < 0 else box[2]
                        z = (z + nz) % nz
                    for dy in range(-m, m + 1):
                        y = cy + dy
                        sy = 0.0
                        if y < 0 or y >= ny:
                            if not periodic[1]:
                                continue
                            sy = -box[1] if y < 0 else box[1]
                            y = (y + ny) % ny
                        row = nx * (y + ny * z)
                        seg_lo[c, n] = row + max(cx - m, 0)
                        seg_hi[c, n] = row + min(cx + m, nx - 1)
                        seg_shift[c, n, 0] = 0.0
                        seg_shift[c, n, 1] = sy
                        seg_shift[c, n, 2] = sz
                        n += 1
                        if periodic[0] and (cx - m < 0 or cx + m >= nx):
                            if cx - m < 0:
                                lo, hi, sx = cx - m + nx, nx - 1, -box[0]
                            else:
                                lo, hi, sx = 0, cx + m - nx, box[0]
                            seg_lo[c, n] = row + lo
                            seg_hi[c, n] = row + hi
                            seg_shift[c, n, 0] = sx
                            seg_shift[c, n, 1] = sy
                            seg_shift[c, n, 2] = sz
                            n += 1
                seg_count[c] = n


_SEGMENT_TABLES = ("seg_count", "seg_lo", "seg_hi", "seg_shift")


class CellList:
    """Cell grid over a (partly periodic) domain, rebuilt every step by `update`.

    Parameters
    ----------
    dim : 2 or 3.
    radius : interaction radius (2h).
    subdivisions : m, cells are radius/m wide and neighbours are searched m cells around (default 2: fewer
        candidate pairs per particle than m = 1 for a slightly longer segment table).
    periodic_lower, periodic_upper : length-dim sequences; entries for open directions are ignored.
    periodic : length-dim booleans.
    """

    def __init__(self, dim, radius, periodic, periodic_lower, periodic_upper, subdivisions=2):
        self.dim = dim
        self.radius = float(radius)
        self.m = int(subdivisions)
        self.cell_size = self.radius / self.m
        self.periodic = np.zeros(3, dtype=np.bool_)
        self.periodic[:dim] = periodic
        self.box = np.zeros(3)
        self.origin = np.zeros(3)
        self.ncell = np.ones(3, dtype=np.int64)
        self.inv_cs = np.zeros(3)
        for d in range(dim):
            if self.periodic[d]:
                length = periodic_upper[d] - periodic_lower[d]
                n = int(math.floor(length / self.cell_size))
                if n < 2 * self.m + 1:
                    raise ValueError(
                        f"periodic direction {d} is {length:g} long, less than {(2 * self.m + 1) / self.m:g} kernel "
                        f"supports ({(2 * self.m + 1) * self.cell_size:g}): enlarge the box or reduce dx or h/dx")
                self.box[d] = length
                self.origin[d] = periodic_lower[d]
                self.ncell[d] = n
                self.inv_cs[d] = n / length
        self.limit = None  # (lower, upper): the open directions grow no further (`limit_open_directions`)
        self.cell_start = np.zeros(1, dtype=np.int64)
        self.cell_of = np.zeros(0, dtype=np.int64)
        self.cell_sorted = np.zeros(0, dtype=np.int64)
        self.order = np.zeros(0, dtype=np.int64)
        self._grid_key = None

    def state(self):
        """Copies of the grid and the binning arrays (origin, ncell, ... which grow with the particles in open
        directions): `set_state` of it bins and orders exactly as this list would. The segment tables are left
        out: they follow from the grid (`set_state` rebuilds them), and in 3-D they are by far the largest arrays
        (a 3-D dam break's grid of 2e5 cells holds 400 MB of them)."""
        return {k: v for k, v in array_state(self).items() if k not in _SEGMENT_TABLES}

    def set_state(self, state):
        """Replace the grid and binning arrays by copies of a `state()` (their sizes may differ from this one's)
        and rebuild the segment tables of that grid (a state that holds them, from an older checkpoint, gives
        them instead)."""
        for k, v in state.items():
            setattr(self, k, v.copy())
        if all(k in state for k in _SEGMENT_TABLES):
            self._grid_key = tuple(self.ncell)
        else:
            self._grid_key = None
            self._build_segments()

    @property
    def ncells(self):
        """Number of cells in the grid."""
        return int(np.prod(self.ncell))

    def limit_open_directions(self, lower, upper):
        """Let the grid grow in open directions only inside [lower, upper] (3 components each). Particles beyond
        are binned in the border cells (`_bin` clamps): their pairs are still found (clamping keeps neighbouring
        points in neighbouring cells), and a particle that left a walled domain and falls away does not grow
        the grid (and its segment tables) without end."""
        self.limit = (np.asarray(lower, dtype=float).copy(), np.asarray(upper, dtype=float).copy())

    def _fit_open_directions(self, pos, bounds):
        """Grow (never shrink) the grid in open directions to cover the particles and `bounds`, one cell margin,
        within `limit`."""
        for d in range(self.dim):
            if self.periodic[d] or pos.shape[0] == 0:
                continue
            lo, hi = float(pos[:, d].min()), float(pos[:, d].max())
            if bounds is not None:
                lo, hi = min(lo, bounds[0][d]), max(hi, bounds[1][d])
            if not (math.isfinite(lo) and math.isfinite(hi)):
                raise FloatingPointError("non-finite particle position: the run has blown up")
            if self.limit is not None:
                lo, hi = max(lo, self.limit[0][d]), min(hi, self.limit[1][d])
            if self.inv_cs[d] > 0.0:
                top = self.origin[d] + self.ncell[d] * self.cell_size
                if lo >= self.origin[d] and hi < top:
                    continue
                lo, hi = min(lo, self.origin[d]), max(hi, top)
            self.origin[d] = lo - self.cell_size
            self.ncell[d] = int((hi - lo) / self.cell_size) + 3
            self.inv_cs[d] = 1.0 / self.cell_size

    def update(self, pos, bounds=None):
        """Bin positions (N, 3); return `order` (new -> old index) sorting particles by cell.

        `cell_sorted` then holds the cell of each particle in the sorted order. `bounds` = (lower, upper) is a
        box the grid must also cover (the walls' extent)."""
        n = pos.shape[0]
        self._fit_open_directions(pos, bounds)
        key = tuple(self.ncell)
        ncells = self.ncells
        if self.cell_start.shape[0] < ncells + 1:
            self.cell_start = np.zeros(ncells + 1, dtype=np.int64)
        if self.cell_of.shape[0] != n:  # particles added or removed: views of buffers with spare rows
            self.cell_of, self.cell_sorted, self.order = (resize_rows(a, n) for a in
                                                          (self.cell_of, self.cell_sorted, self.order))
        _bin(pos, self.dim, self.origin, self.inv_cs, self.ncell, self.cell_of)
        _counting_sort(self.cell_of, ncells, self.cell_start, self.order)
        gather(self.cell_of, self.order, self.cell_sorted)
        if key != self._grid_key:
            self._build_segments()
        return self.order

    def _build_segments(self):
        """The segment tables of the present grid (module docstring)."""
        ncells = self.ncells
        maxseg = 2 * (2 * self.m + 1) ** (self.dim - 1)
        self.seg_count = np.zeros(ncells, dtype=np.int64)
        self.seg_lo = np.zeros((ncells, maxseg), dtype=np.int64)
        self.seg_hi = np.zeros((ncells, maxseg), dtype=np.int64)
        self.seg_shift = np.zeros((ncells, maxseg, 3))
        _segments(self.dim, self.ncell, self.m, self.periodic, self.box,
                  self.seg_count, self.seg_lo, self.seg_hi, self.seg_shift)
        self._grid_key = tuple(self.ncell)


class PointBins:
    """A second set of points (vertex particles, boundary-element centres) binned on a CellList's grid.

    After `update(cells, points)`: `cell_start` (ncells + 1) and `order`, so the points of cell c are
    ``order[cell_start[c]:cell_start[c + 1]]`` (indirection: the points themselves are not permuted), and
    `cell_of[i]` the cell of point i. The grid's segment tables serve these points unchanged.
    """

    def __init__(self, n):
        self.cell_of = np.zeros(n, dtype=np.int64)
        self.order = np.zeros(n, dtype=np.int64)
        self.cell_start = np.zeros(1, dtype=np.int64)

    def update(self, cells, points):
        """Re-bin `points` (n, 3) on the current grid of `cells` (call after `cells.update`)."""
        if self.cell_start.shape[0] < cells.ncells + 1:
            self.cell_start = np.zeros(cells.ncells + 1, dtype=np.int64)
        _bin(points, cells.dim, cells.origin, cells.inv_cs, cells.ncell, self.cell_of)
        _counting_sort(self.cell_of, cells.ncells, self.cell_start, self.order)

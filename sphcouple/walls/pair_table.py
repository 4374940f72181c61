"""The (fluid particle, boundary element) pairs of one wall evaluation, with their integrals, computed once.

Every wall loop needs, for each particle a and element s whose support meets, the same two numbers of the
closed forms (`elements.element_integral_and_deficit`): I_as = int_s w(|r_a - r|) dGamma (grad gamma_as =
I_as n_s) and the shadow deficit D_as (gamma_a = 1 - sum_s D_as). They are the costly part of the walls (a 3-D
triangle's closed form costs about as much as a hundred particle pairs), and gamma, the shear moment, the rates,
the shift and the reactions all ask for them at the same positions. `WallSystem.prepare` therefore finds the
pairs once through the cell tables and stores them in `ElementPairs`, row by row of a (compressed rows: a's pairs
are start[a] <= p < end[a], in the order the cell tables give them, so every sum keeps its order), with

    elem[p] = s,  shift[p] = k (the segment of a's cell whose image shift brings s next to a),
    integral[p] = I_as (without the lattice factor),  deficit[p] = D_as,

and the same pairs by element for the gather loops of the reactions (`by_element_start`, `by_element_pair`).
Only pairs with I_as or D_as non-zero are kept: the others add nothing to any sum.
"""
import numpy as np
from numba import njit, prange

from ..cells import segment_range, shifted
from .elements import element_integral_and_deficit, element_near


@njit(cache=True, parallel=True)
def count_candidates(pos, cell_of, seg_count, seg_lo, seg_hi, seg_shift, e_start, e_order, ecen, reach2, out):
    """out[a] = the number of elements the cell tables find near a (`elements.element_near`): the room a's pairs
    may need."""
    for a in prange(pos.shape[0]):
        c = cell_of[a]
        n = 0
        for k in range(seg_count[c]):
            lo, hi = segment_range(e_start, seg_lo, seg_hi, c, k)
            if lo == hi:
                continue
            xa, ya, za = shifted(pos, a, seg_shift, c, k, -1.0)
            for j in range(lo, hi):
                if element_near(xa, ya, za, ecen, e_order[j], reach2):
                    n += 1
        out[a] = n


@njit(cache=True, parallel=True)
def fill_pairs(pos, cell_of, seg_count, seg_lo, seg_hi, seg_shift, e_start, e_order, ep0, ep1, ep2, enorm, ecen,
               reach2, kind, h, start, elem, shift, integral, deficit, end):
    """Evaluate the candidates of every a (room from start[a]) and keep those with I_as or D_as non-zero; end[a]
    is one past a's last pair."""
    for a in prange(pos.shape[0]):
        c = cell_of[a]
        p = start[a]
        for k in range(seg_count[c]):
            lo, hi = segment_range(e_start, seg_lo, seg_hi, c, k)
            if lo == hi:
                continue
            xa, ya, za = shifted(pos, a, seg_shift, c, k, -1.0)
            for j in range(lo, hi):
                s = e_order[j]
                if not element_near(xa, ya, za, ecen, s, reach2):
                    continue
                I, D = element_integral_and_deficit(kind, h, xa, ya, za, ep0, ep1, ep2, enorm, s)
                if I == 0.0 and D == 0.0:
                    continue
                elem[p] = s
                shift[p] = k
                integral[p] = I
                deficit[p] = D
                p += 1
        end[a] = p


@njit(cache=True)
def sort_by_element(start, end, elem, n_elements, e_first, e_pair):
    """The pairs by element: element s's pairs are e_pair[e_first[s]:e_first[s + 1]], particles in increasing
    order (a counting sort in place: no allocation)."""
    e_first[:] = 0
    for a in range(start.shape[0]):
        for p in range(start[a], end[a]):
            e_first[elem[p] + 1] += 1
    for s in range(n_elements):
        e_first[s + 1] += e_first[s]
    for a in range(start.shape[0]):  # e_first[s] is s's next free place; it ends at s + 1's first
        for p in range(start[a], end[a]):
            s = elem[p]
            e_pair[e_first[s]] = p
            e_first[s] += 1
    for s in range(n_elements, 0, -1):  # back to the first places
        e_first[s] = e_first[s - 1]
    e_first[0] = 0


@njit(cache=True, parallel=True)
def pair_owners(start, end, owner):
    """owner[p] = a for every pair of a (the gather loops of the reactions start from the pair)."""
    for a in prange(start.shape[0]):
        for p in range(start[a], end[a]):
            owner[p] = a


def _room(buffer, n):
    """buffer when it holds n entries, else a new one of max(n, 1.5 x) entries (its values are rewritten)."""
    if buffer.shape[0] >= n:
        return buffer
    return np.empty(max(n, int(1.5 * buffer.shape[0])), dtype=buffer.dtype)


class ElementPairs:
    """The pair table (module docstring); `build` refills it, reusing its buffers while they are large enough."""

    def __init__(self):
        self.start = np.zeros(1, dtype=np.int64)
        self.end = np.zeros(0, dtype=np.int64)
        self.elem = np.zeros(0, dtype=np.int64)
        self.shift = np.zeros(0, dtype=np.int64)
        self.integral = np.zeros(0)
        self.deficit = np.zeros(0)
        self.owner = np.zeros(0, dtype=np.int64)
        self.e_first = np.zeros(1, dtype=np.int64)
        self.e_pair = np.zeros(0, dtype=np.int64)
        self._count = np.zeros(0, dtype=np.int64)

    def build(self, pos, cell_of, table, ep0, ep1, ep2, enorm, ecen, reach2, kind, h, by_element=True):
        """Find and evaluate the pairs of the points `pos` (binned as cell_of) with the elements of `table`
        (seg_count, seg_lo, seg_hi, seg_shift, e_start, e_order); with `by_element`, also the table by element."""
        n = pos.shape[0]
        self._count = _room(self._count, n)
        count = self._count[:n]
        count_candidates(pos, cell_of, *table, ecen, reach2, count)
        self.start = _room(self.start, n + 1)[:n + 1]
        self.start[0] = 0
        np.cumsum(count, out=self.start[1:])
        room = int(self.start[n])
        self.end = _room(self.end, n)[:n]
        self.elem, self.shift, self.integral, self.deficit = (
            _room(b, room) for b in (self.elem, self.shift, self.integral, self.deficit))
        fill_pairs(pos, cell_of, *table, ep0, ep1, ep2, enorm, ecen, reach2, kind, h, self.start[:n], self.elem,
                   self.shift, self.integral, self.deficit, self.end)
        if by_element:
            m = ep0.shape[0]
            self.e_first = _room(self.e_first, m + 1)[:m + 1]
            self.e_pair = _room(self.e_pair, room)
            self.owner = _room(self.owner, room)
            sort_by_element(self.start[:n], self.end, self.elem, m, self.e_first, self.e_pair)
            pair_owners(self.start[:n], self.end, self.owner)

    def rows(self):
        """(start, end, elem, shift, integral): what a loop over a's pairs reads (`passes.wall_rates`)."""
        return self.start, self.end, self.elem, self.shift, self.integral

    def count(self):
        """The number of pairs kept."""
        return int((self.end - self.start[:-1]).sum())

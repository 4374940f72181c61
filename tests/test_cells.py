"""The cell list: pairs found through the segment tables against a brute-force search, with particles beyond the
grid's limit (binned at its border), and the grid's growth kept inside that limit."""
import numpy as np

from sphcouple.cells import CellList, segment_range


def _pairs(cells, pos, radius):
    """Pairs (i < j) within `radius`, found through the cell tables (sorted indices mapped back)."""
    order = cells.order
    found = set()
    for a in range(len(pos)):
        c = cells.cell_sorted[a]
        for k in range(cells.seg_count[c]):
            lo, hi = segment_range(cells.cell_start, cells.seg_lo, cells.seg_hi, c, k)
            for b in range(lo, hi):
                r = pos[order[a]] - (pos[order[b]] + cells.seg_shift[c, k])
                if b != a and r @ r < radius**2:
                    found.add((min(order[a], order[b]), max(order[a], order[b])))
    return found


def test_particles_beyond_the_limit_keep_their_pairs_and_do_not_grow_the_grid():
    rng = np.random.default_rng(7)
    inside = rng.uniform(0.0, 1.0, (300, 3))
    far = np.array([[0.5, 0.5, -30.0], [0.52, 0.5, -30.01], [-12.0, 0.3, 0.2], [0.5, 40.0, 0.5]])
    pos = np.vstack([inside, far])
    radius = 0.15
    cells = CellList(3, radius, (False, False, False), (0, 0, 0), (1, 1, 1))
    cells.limit_open_directions((-0.5, -0.5, -0.5), (1.5, 1.5, 1.5))
    cells.update(pos)
    assert cells.origin.min() >= -0.5 - 2 * cells.cell_size
    assert cells.ncells <= (np.ceil(2.0 / cells.cell_size) + 4) ** 3  # without the limit: 70 m tall
    d = pos[:, None, :] - pos[None, :, :]
    i, j = np.nonzero(np.triu((d**2).sum(axis=-1) < radius**2, k=1))
    assert (300, 301) in set(zip(i.tolist(), j.tolist()))  # the two far particles near each other
    assert _pairs(cells, pos, radius) == set(zip(i.tolist(), j.tolist()))

"""What one (particle, triangle) pair of the 3-D walls costs: the closed forms over the pairs of a real scene.

    python benchmarks/bench_triangle_pairs.py [--dx 0.0556] [--repeats 5]

Takes the 3-D dam break's initial state (`cases/dam_break_3d.py`, unpacked), finds its pairs
(`WallSystem.prepare`, `pair_table.ElementPairs`) and times, on one thread, over exactly those pairs:
`gamma3d.triangle_integral_and_deficit` (I_T and D_T, what the walls evaluate), `triangle_integral` (I_T alone:
what grad gamma needs if gamma came from its transport equation) and `_frame` (the triangle's geometry seen from
the particle). Prints ns per pair, medians of `--repeats`.
"""
import argparse
import statistics
import sys
import time
from pathlib import Path

import numba
import numpy as np
from numba import njit

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "cases"))
import dam_break_3d  # noqa: E402
from sphcouple.walls import gamma3d  # noqa: E402


@njit(cache=True)
def _both(kind, h, ax, ay, az, p0, p1, p2, n, s):
    I, D = gamma3d.triangle_integral_and_deficit(kind, h, ax, ay, az, p0[s, 0], p0[s, 1], p0[s, 2], p1[s, 0],
                                                 p1[s, 1], p1[s, 2], p2[s, 0], p2[s, 1], p2[s, 2], n[s, 0], n[s, 1],
                                                 n[s, 2])
    return I + D


@njit(cache=True)
def _integral(kind, h, ax, ay, az, p0, p1, p2, n, s):
    return gamma3d.triangle_integral(kind, h, ax, ay, az, p0[s, 0], p0[s, 1], p0[s, 2], p1[s, 0], p1[s, 1], p1[s, 2],
                                     p2[s, 0], p2[s, 1], p2[s, 2])


@njit(cache=True)
def _frame(kind, h, ax, ay, az, p0, p1, p2, n, s):
    f = gamma3d._frame(h, ax, ay, az, p0[s, 0], p0[s, 1], p0[s, 2], p1[s, 0], p1[s, 1], p1[s, 2], p2[s, 0], p2[s, 1],
                       p2[s, 2])
    return f[1] + f[5]


PARTS = {"I_T and D_T": _both, "I_T alone": _integral, "frame alone": _frame}


@njit(cache=True)
def _over_pairs(part, kind, h, pos, owner, elem, p0, p1, p2, n):
    """The sum of part(...) over the pairs (owner[i], elem[i]): one loop, compiled for each part."""
    total = 0.0
    for i in range(owner.shape[0]):
        a = owner[i]
        total += part(kind, h, pos[a, 0], pos[a, 1], pos[a, 2], p0, p1, p2, n, elem[i])
    return total


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dx", type=float, default=1.0 / 18)
    parser.add_argument("--repeats", type=int, default=5)
    a = parser.parse_args(argv)
    numba.set_num_threads(1)
    scene, _ = dam_break_3d.build(a.dx, packing=None)
    f = scene.build().fluid
    w = f.walls
    f.sort()
    w.prepare(f, f.pos, f.rho)
    p = w.pairs
    rows = [(k, s, e) for k, (s, e) in enumerate(zip(p.start[:f.n], p.end)) if e > s]
    owner = np.concatenate([np.full(e - s, k) for k, s, e in rows])
    elem = np.concatenate([p.elem[s:e] for _, s, e in rows])
    args = (f.kernel.kind, f.h, f.pos, owner, elem, w.ep0, w.ep1, w.ep2, w.enorm)
    print(f"3-D dam break dx = {a.dx:.4g}: {f.n} fluid particles, {len(rows)} near walls, {len(elem)} pairs "
          f"({len(elem) / len(rows):.0f} a near-wall particle)")
    for name, part in PARTS.items():
        _over_pairs(part, *args)
        times = []
        for _ in range(a.repeats):
            start = time.perf_counter()
            _over_pairs(part, *args)
            times.append(time.perf_counter() - start)
        print(f"{name:12s} {statistics.median(times) / len(elem) * 1e9:6.0f} ns a pair (median of {a.repeats})")


if __name__ == "__main__":
    main()

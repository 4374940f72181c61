"""Speed with walls: the 2-D dam break (column layout, USAW walls) at about 40k and 160k fluid particles,
particle-steps/s on 1 and 2 threads, the walls' share of the step, and the same fluid without walls.

    python benchmarks/bench_dam_break.py [--sizes 40000 160000] [--steps 20] [--repeats 3]

particle-steps/s counts fluid + vertex particles (as the peers' figures count fluid + boundary particles).
The share of the walls = 1 - (step time of the same particles without walls) / (step time with walls); the
wall passes outside the fused loop (gamma, vertex pressure, element forces) are also timed alone. PySPH's and
DualSPHysics' dam-break figures measured on this machine are in ../shared/peers/README.md (not rerun here).
"""
import argparse
import json
import math
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE.parent / "cases"))
from timing import median_step_seconds, run_worker  # noqa: E402


def worker(n_fluid, steps, repeats):
    """Time one size in this process (its Numba thread count is fixed); print a JSON line."""
    import dam_break

    L = 0.146
    dx = L / math.sqrt(n_fluid / 2.0)
    scene, _, _ = dam_break.build(dx)
    sim = scene.build()
    walls = sim.fluid.walls
    timers = {"prepare": 0.0, "forces": 0.0}
    for name, attr in (("prepare", "prepare"), ("forces", "compute_forces")):
        original = getattr(walls, attr)

        def timed(*a, _f=original, _n=name, **k):
            t0 = time.perf_counter()
            out = _f(*a, **k)
            timers[_n] += time.perf_counter() - t0
            return out
        setattr(walls, attr, timed)
    sec = median_step_seconds(sim, steps, repeats)
    per_step = {k: v / (1 + steps * repeats) for k, v in timers.items()}
    scene.walls = scene.packing = None  # packing relaxes next to walls: none without them
    bare = scene.build()
    sec_bare = median_step_seconds(bare, steps, repeats)
    n, k = sim.fluid.n, walls.geometry.n_vertices
    print(json.dumps({"fluid": n, "vertices": k, "elements": walls.geometry.n_elements, "seconds_per_step": sec,
                      "particle_steps_per_second": (n + k) / sec, "bare_seconds_per_step": sec_bare,
                      "wall_share": 1.0 - sec_bare / sec, "wall_passes_share": sum(per_step.values()) / sec}))


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sizes", type=int, nargs="+", default=[40000, 160000])
    p.add_argument("--steps", type=int, default=20)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--worker", type=int, default=None, help=argparse.SUPPRESS)
    a = p.parse_args(argv)
    if a.worker is not None:
        return worker(a.worker, a.steps, a.repeats)
    print(f"sphcouple dam break with USAW walls, Wendland C2, h/dx 1.3, viscosity + delta-SPH, "
          f"{a.steps} steps x {a.repeats} repeats (medians)")
    for size in a.sizes:
        for threads in (1, 2):
            r = run_worker(__file__, ["--worker", size, "--steps", a.steps, "--repeats", a.repeats], threads)
            print(f"  {r['fluid']} fluid + {r['vertices']} vertex particles, {threads} thread(s): "
                  f"{1e3 * r['seconds_per_step']:.1f} ms/step, {r['particle_steps_per_second']:.3e} particle-steps/s; "
                  f"walls {100 * r['wall_share']:.0f}% of the step ({100 * r['wall_passes_share']:.0f}% in the "
                  f"separate wall passes); without walls {1e3 * r['bare_seconds_per_step']:.1f} ms/step")


if __name__ == "__main__":
    main()

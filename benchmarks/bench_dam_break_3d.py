"""Speed with 3-D walls: the SPHERIC-2 dam break (`cases/dam_break_3d.py`) at a given dx, particle-steps/s and
the walls' share of the step, on the thread counts asked for (each in a fresh process).

    python benchmarks/bench_dam_break_3d.py [--dx 0.0221 0.0133] [--threads 1 2] [--steps 5] [--repeats 3]
        [--two-tables]

particle-steps/s counts fluid + vertex particles (as the peers' figures count fluid + boundary particles); PySPH's
stock `pysph.examples.dam_break_3d` at the same --dx has about the same total (101k at 0.0221, 398k at 0.0133:
its boundary is 1-2 layers of dummy particles on the fluid's cubic lattice). Set-up is not timed, and the packing
is left out (it changes the positions, not the cost of a step). The walls' share: `WallSystem.prepare` (the pair
table, gamma, vertex pressure), `compute_forces` and the one-table steps (`keep_current`, `pair_ahead`,
`adopt_ahead`) timed inside the step, and 1 - (step of the same fluid without
walls) / (step with walls). The load average is printed before each run: the machine is shared.
`--two-tables` also runs each case with the walls' pair table built twice a step (the scheme `walls.step_pairs`
replaces), alternating with the default, and prints the ratio.
"""
import argparse
import json
import os
import statistics
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE.parent / "cases"))
from timing import median_step_seconds, run_worker, time_methods  # noqa: E402


def worker(dx, steps, repeats, two_tables=False):
    """Time one dx in this process (its Numba thread count is fixed); print a JSON line."""
    import dam_break_3d

    scene, _ = dam_break_3d.build(dx, packing=None)
    sim = scene.build()
    walls = sim.fluid.walls
    walls.one_table = walls.one_table and not two_tables
    timers = time_methods(walls, ("prepare", "compute_forces", "keep_current", "pair_ahead", "adopt_ahead"))
    sec = median_step_seconds(sim, steps, repeats)
    passes = sum(timers.values()) / (1 + steps * repeats)
    pairs = walls.pairs.count()
    scene.walls = None
    bare = scene.build()
    sec_bare = median_step_seconds(bare, steps, repeats)
    n, k = sim.fluid.n, walls.geometry.n_vertices
    print(json.dumps({"dx": dx, "fluid": n, "vertices": k, "elements": walls.geometry.n_elements, "pairs": pairs,
                      "seconds_per_step": sec, "particle_steps_per_second": (n + k) / sec,
                      "bare_seconds_per_step": sec_bare, "wall_share": 1.0 - sec_bare / sec,
                      "wall_passes_share": passes / sec}))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dx", type=float, nargs="+", default=[0.0221, 0.0133])
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--steps", type=int, default=5)
    parser.add_argument("--repeats", type=int, default=3, help="fresh processes per case (medians quoted)")
    parser.add_argument("--two-tables", action="store_true",
                        help="also run with two pair tables a step, alternating, and print the ratio")
    parser.add_argument("--worker", type=float, help=argparse.SUPPRESS)
    parser.add_argument("--worker-two-tables", action="store_true", help=argparse.SUPPRESS)
    a = parser.parse_args(argv)
    if a.worker is not None:
        worker(a.worker, a.steps, 1, a.worker_two_tables)
        return
    schemes = (False, True) if a.two_tables else (False,)
    for dx in a.dx:
        for threads in a.threads:
            runs = {s: [] for s in schemes}
            for _ in range(a.repeats):
                for two in schemes:
                    print("  load average " + " ".join(f"{v:.2f}" for v in os.getloadavg()), flush=True)
                    extra = ["--worker-two-tables"] if two else []
                    runs[two].append(run_worker(__file__, ["--worker", dx, "--steps", a.steps, *extra], threads))
            medians = {}
            for two in schemes:
                r = medians[two] = {key: statistics.median(x[key] for x in runs[two]) for key in runs[two][0]}
                print(f"dx {dx:g}{' (two tables a step)' if two else ''}: {r['fluid']:.0f} fluid + "
                      f"{r['vertices']:.0f} vertex particles, {r['pairs']:.0f} element pairs, {threads} thread(s): "
                      f"{r['seconds_per_step']:.3g} s/step, {r['particle_steps_per_second']:.3g} particle-steps/s "
                      f"(median of {a.repeats}); walls {100 * r['wall_share']:.0f}% of the step (their passes "
                      f"{100 * r['wall_passes_share']:.0f}%)", flush=True)
            if a.two_tables:
                print(f"dx {dx:g}, {threads} thread(s): one table a step is "
                      f"{medians[True]['seconds_per_step'] / medians[False]['seconds_per_step']:.2f}x as fast as two",
                      flush=True)


if __name__ == "__main__":
    main()

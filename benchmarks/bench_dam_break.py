"""Speed with walls: the 2-D dam break (column layout, USAW walls) at about 40k and 160k fluid particles,
particle-steps/s on 1 and 2 threads, the walls' share of the step, the same fluid without walls, the periodic
Taylor-Green figure at the same particle count, and PySPH's dam break side by side.

    python benchmarks/bench_dam_break.py [--sizes 40000 160000] [--threads 1 2] [--steps 50] [--repeats 3]
                                         [--pysph-steps 200] [--no-pysph] [--no-periodic] [--python PATH]

particle-steps/s counts fluid + vertex particles (as the peers' figures count fluid + boundary particles).
The share of the walls = 1 - (step time of the same particles without walls) / (step time with walls); the
wall passes outside the fused loop (gamma, vertex pressure, element forces) are also timed alone.

Ours and PySPH's runs alternate (ours, PySPH, ours, PySPH, ...: `--repeats` of each, each of ours in a fresh
process), and the medians are quoted, because the machine is shared. PySPH runs the peers' dam break
(../shared/peers/pysph_dam_break_2d_fixed.py, --dx 0.00705 / 0.003525 for 40k / 160k fluid particles, see
pysph_peer.run_pysph_dam_break); its stepping time is "Run took" minus Integrator.initial_acceleration. Without
PySPH the script says so and carries on. The load average is printed at the start, before each case, and at the end.
"""
import argparse
import json
import math
import os
import statistics
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE.parent / "cases"))
import pysph_peer  # noqa: E402
from timing import median_step_seconds, run_worker, time_methods  # noqa: E402


def worker(n_fluid, steps, repeats, diffusion=True):
    """Time one size in this process (its Numba thread count is fixed); print a JSON line."""
    import dam_break

    L = 0.146
    dx = L / math.sqrt(n_fluid / 2.0)
    scene, _, _ = dam_break.build(dx, **({} if diffusion else {"delta": 0.0}))
    sim = scene.build()
    walls = sim.fluid.walls
    timers = time_methods(walls, ("prepare", "compute_forces"))
    sec = median_step_seconds(sim, steps, repeats)
    per_step = {k: v / (1 + steps * repeats) for k, v in timers.items()}
    scene.walls = scene.packing = None  # packing relaxes next to walls: none without them
    bare = scene.build()
    sec_bare = median_step_seconds(bare, steps, repeats)
    n, k = sim.fluid.n, walls.geometry.n_vertices
    print(json.dumps({"fluid": n, "vertices": k, "elements": walls.geometry.n_elements, "seconds_per_step": sec,
                      "particle_steps_per_second": (n + k) / sec, "fluid_steps_per_second": n / sec,
                      "bare_seconds_per_step": sec_bare, "wall_share": 1.0 - sec_bare / sec,
                      "wall_passes_share": sum(per_step.values()) / sec,
                      "neighbours": neighbours(sim.positions, walls.geometry.vertices, 2.0 * sim.fluid.h)}))


def neighbours(fluid, vertices, support):
    """Median over the fluid particles of the fluid + vertex particles (self included) inside the support, after
    the timed steps: the interior figure (the free surface and the corners have fewer)."""
    import numpy as np
    from scipy.spatial import cKDTree

    tree = cKDTree(np.vstack([fluid, vertices]))
    return float(np.median(tree.query_ball_point(fluid, support * (1 - 1e-9), return_length=True)))


def _load():
    return "load average " + " ".join(f"{v:.2f}" for v in os.getloadavg())


def _median(runs):
    """Ours: each figure's median over the runs (the counts are the same in every run)."""
    return {key: statistics.median(r[key] for r in runs) if isinstance(runs[0][key], float) else runs[0][key]
            for key in runs[0]}


def _pysph_or_none(a):
    """The PySPH interpreter, or None after saying why it is not run."""
    if a.no_pysph:
        return None
    if pysph_peer.pysph_available(a.python) is None:
        print(pysph_peer.not_available_message())
        return None
    if pysph_peer.dam_break_script() is None:
        print(f"PySPH not run: its dam break script is missing ({pysph_peer.DAM_BREAK_SCRIPT}, "
              f"or ${pysph_peer.DAM_BREAK_ENV})")
        return None
    return pysph_peer.pysph_available(a.python)


def _periodic(size, threads, a):
    """bench_taylor_green's periodic figure (viscosity + density diffusion) at about the same particle count."""
    return run_worker(HERE / "bench_taylor_green.py", ["--worker", "--nx", round(math.sqrt(size)), "--steps", a.steps,
                                                       "--repeats", a.repeats, "--h-over-dx", 1.3], threads,
                      OMP_NUM_THREADS=threads)


def measure(size, threads, a, python):
    """Ours and PySPH alternately, `a.repeats` of each; the medians, and the periodic figure."""
    ours_runs, peer_runs = [], []
    dx = pysph_peer.dam_break_dx(size)
    for i in range(a.repeats):
        r, load = pysph_peer.with_host_load(run_worker, __file__, ["--worker", size, "--steps", a.steps, "--repeats", 1]
                                            + ["--no-density-diffusion"] * a.no_density_diffusion, threads)
        ours_runs.append(r)
        print(f"    sphcouple run {i + 1}: {1e3 * r['seconds_per_step']:.1f} ms/step "
              f"({r['particle_steps_per_second']:.3e} particle-steps/s), other load "
              f"{load['other_load_cores']:.2f} cores (whole process)", flush=True)
        if python:
            p = pysph_peer.run_pysph_dam_break(dx, a.pysph_steps, threads, python=python, warmup=(i == 0))
            peer_runs.append(p)
            print(f"    PySPH run {i + 1}: {p['seconds']:.2f} s stepping ({p['particle_steps_per_second']:.3e} "
                  f"particle-steps/s), other load {p['other_load_cores']:.2f} cores", flush=True)
    return {"threads": threads, "size": size, "ours": _median(ours_runs), "ours_runs": ours_runs,
            "pysph": pysph_peer.median_run(peer_runs) if peer_runs else None,
            "periodic": None if a.no_periodic else _periodic(size, threads, a)}


def report(row):
    """Print one case's medians."""
    o, p, t, threads = row["ours"], row["pysph"], row["periodic"], row["threads"]
    print(f"  {o['fluid']} fluid + {o['vertices']} vertex particles, {threads} thread(s), {o['neighbours']:.0f} "
          f"neighbours: {1e3 * o['seconds_per_step']:.1f} ms/step, {o['particle_steps_per_second']:.3e} "
          f"particle-steps/s; walls {100 * o['wall_share']:.0f}% of the step ({100 * o['wall_passes_share']:.0f}% in "
          f"the separate wall passes); without walls {1e3 * o['bare_seconds_per_step']:.1f} ms/step")
    if t:
        print(f"    periodic Taylor-Green, {t['particles']} particles: {t['particle_steps_per_second']:.3e} "
              f"particle-steps/s")
    if p:
        print(f"    {p['code']}: {p['fluid']} fluid + {p['boundary']} boundary particles, {p['neighbours']} "
              f"neighbours (lattice), {p['particle_steps_per_second']:.3e} particle-steps/s "
              f"-> sphcouple / PySPH = {o['particle_steps_per_second'] / p['particle_steps_per_second']:.2f} "
              f"(fluid particles only: {o['fluid_steps_per_second'] / p['fluid_steps_per_second']:.2f})")
        print(f"    PySPH: {p['command']}; stepping s {', '.join(f'{s:.2f}' for s in p['all_seconds'])}")


def table(rows):
    """The rows as a Markdown table."""
    print("\n| fluid + wall particles (ours; PySPH) | threads | sphcouple | walls' share | periodic TG | PySPH | "
          "ours / PySPH (fluid only) |")
    print("|---|---|---|---|---|---|---|")
    for row in rows:
        o, p, t = row["ours"], row["pysph"], row["periodic"]
        print(f"| {o['fluid']:,} + {o['vertices']:,}; " + (f"{p['fluid']:,} + {p['boundary']:,}" if p else "-")
              + f" | {row['threads']} | {o['particle_steps_per_second']:.2e} | {100 * o['wall_share']:.0f}% "
              f"({100 * o['wall_passes_share']:.0f}%) | " + (f"{t['particle_steps_per_second']:.2e}" if t else "-")
              + " | " + (f"{p['particle_steps_per_second']:.2e} | "
                         f"{o['particle_steps_per_second'] / p['particle_steps_per_second']:.2f} "
                         f"({o['fluid_steps_per_second'] / p['fluid_steps_per_second']:.2f})" if p else "- | -")
              + " |")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sizes", type=int, nargs="+", default=[40000, 160000])
    p.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    p.add_argument("--steps", type=int, default=50)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--pysph-steps", type=int, default=200)
    p.add_argument("--no-pysph", action="store_true")
    p.add_argument("--no-periodic", action="store_true")
    p.add_argument("--no-density-diffusion", action="store_true",
                   help="ours without delta-SPH (PySPH's dam break has none); the periodic figure keeps it")
    p.add_argument("--python", default=None, help="interpreter with PySPH (see benchmarks/README.md)")
    p.add_argument("--json", default=None, help="also write every run's figures to this file")
    p.add_argument("--worker", type=int, default=None, help=argparse.SUPPRESS)
    a = p.parse_args(argv)
    if a.worker is not None:
        return worker(a.worker, a.steps, a.repeats, diffusion=not a.no_density_diffusion)
    print(f"sphcouple dam break with USAW walls, Wendland C2, h/dx 1.3, viscosity"
          f"{'' if a.no_density_diffusion else ' + delta-SPH'}, {a.steps} steps; "
          f"PySPH {a.pysph_steps} steps; {a.repeats} alternating runs each (medians)")
    print(f"start {time.strftime('%H:%M:%S UTC', time.gmtime())}: {_load()}", flush=True)
    python = _pysph_or_none(a)
    rows = []
    for threads in a.threads:
        for size in a.sizes:
            print(f"  ~{size} fluid particles, {threads} thread(s), {_load()}", flush=True)
            rows.append(measure(size, threads, a, python))
            report(rows[-1])
    table(rows)
    print(f"\nend {time.strftime('%H:%M:%S UTC', time.gmtime())}: {_load()}")
    if a.json:
        Path(a.json).write_text(json.dumps(rows, indent=1))
    return rows


if __name__ == "__main__":
    main()

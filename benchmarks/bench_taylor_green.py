"""Speed of the SPH core: 2-D Taylor-Green, ~100k particles, particle-steps per second on 1 and 2 threads,
the cost of each effect alone, and PySPH's Taylor-Green run side by side in the same invocation.

    python benchmarks/bench_taylor_green.py [--nx 316] [--steps 50] [--repeats 3] [--h-over-dx 1.3] [--no-pysph]

Each thread count runs in its own process (Numba fixes its thread pool at import). Set-up and compilation are
excluded: the scene is built and stepped once before timing. Figures are medians over the repeats.
"""
import argparse
import json
import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE.parent / "cases"))
from timing import median_step_seconds, run_worker  # noqa: E402

EFFECT_SETS = {
    "none (pressure + continuity)": {},
    "viscosity": {"viscosity": True},
    "density diffusion": {"diffusion": True},
    "shifting": {"shifting": True},
    "gravity": {"gravity": True},
    "viscosity + density diffusion (the benchmark scene)": {"viscosity": True, "diffusion": True},
}


def _scene(nx, h_over_dx, viscosity=False, diffusion=False, shifting=False, gravity=False):
    import taylor_green
    from sphcouple import Gravity

    scene = taylor_green.build(nx=nx, h_over_dx=h_over_dx, viscosity=viscosity, diffusion=diffusion,
                               shifting=shifting)
    if gravity:
        scene.effects["gravity"] = Gravity((0.0, -1.0))
    return scene


def _time_steps(nx, h_over_dx, steps, repeats, **effects):
    """Particle count and median seconds per step of the scene with these effects."""
    sim = _scene(nx, h_over_dx, **effects).build()
    return sim.fluid.n, median_step_seconds(sim, steps, repeats)


def worker(args):
    """Run inside a process whose Numba thread count is set; print one JSON line."""
    out = {"threads": int(os.environ.get("NUMBA_NUM_THREADS", "0"))}
    n, sec = _time_steps(args.nx, args.h_over_dx, args.steps, args.repeats, viscosity=True, diffusion=True)
    out.update(particles=n, seconds_per_step=sec, particle_steps_per_second=n / sec)
    if args.effects:
        out["effects"] = {name: _time_steps(args.nx, args.h_over_dx, max(args.steps // 2, 5), args.repeats,
                                            **flags)[1] for name, flags in EFFECT_SETS.items()}
    print(json.dumps(out))


def _spawn(args, threads, effects):
    return run_worker(__file__, ["--worker", "--nx", args.nx, "--steps", args.steps, "--repeats", args.repeats,
                                 "--h-over-dx", args.h_over_dx] + (["--effects"] if effects else []), threads,
                      OMP_NUM_THREADS=threads)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--nx", type=int, default=316, help="particles per side (316 -> 99,856)")
    p.add_argument("--steps", type=int, default=50)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--h-over-dx", type=float, default=1.3)
    p.add_argument("--no-pysph", action="store_true")
    p.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("--effects", action="store_true", help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.worker:
        return worker(args)

    print(f"sphcouple Taylor-Green benchmark: nx={args.nx}, h/dx={args.h_over_dx}, Wendland C2, "
          f"viscosity + density diffusion, {args.steps} steps x {args.repeats} repeats (medians)")
    ours = {t: _spawn(args, t, effects=(t == 1)) for t in (1, 2)}
    for t in (1, 2):
        r = ours[t]
        print(f"  sphcouple {t} thread(s): {r['particles']} particles, {1e3 * r['seconds_per_step']:.1f} ms/step, "
              f"{r['particle_steps_per_second']:.3e} particle-steps/s")
    base = ours[1]["effects"]["none (pressure + continuity)"]
    print("  cost of each effect alone (1 thread, ms/step; extra over none):")
    for name, sec in ours[1]["effects"].items():
        print(f"    {name:55s} {1e3 * sec:8.1f}  (+{1e3 * (sec - base):.1f})")
    if args.no_pysph:
        return None
    from pysph_peer import run_or_skip

    for t in (1, 2):
        peer = run_or_skip(args.nx, args.steps, t, hdx=args.h_over_dx, repeats=args.repeats)
        if peer is None:
            break
        ratio = ours[t]["particle_steps_per_second"] / peer["particle_steps_per_second"]
        print(f"  {peer['code']} {t} thread(s): {peer['particles']} particles, kernel {peer['kernel']}, "
              f"hdx {peer['hdx']}: {peer['particle_steps_per_second']:.3e} particle-steps/s  "
              f"-> sphcouple / PySPH = {ratio:.2f}x")
    return ours


if __name__ == "__main__":
    main()

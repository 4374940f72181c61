"""Timing helpers shared by the benchmark scripts."""
import json
import os
import statistics
import subprocess
import sys
import time


def median_step_seconds(sim, steps, repeats):
    """Median wall seconds per step over `repeats` blocks of `steps` steps, after one warm-up step."""
    sim.step()
    blocks = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(steps):
            sim.step()
        blocks.append((time.perf_counter() - start) / steps)
    return statistics.median(blocks)


def run_worker(script, args, threads, **env):
    """Run `python script *args` with NUMBA_NUM_THREADS=threads (plus `env`) in a fresh process, so that its Numba
    thread count is fixed, and return the JSON object printed on its last line."""
    environment = dict(os.environ, NUMBA_NUM_THREADS=str(threads), **{k: str(v) for k, v in env.items()})
    res = subprocess.run([sys.executable, str(script), *map(str, args)], env=environment, capture_output=True,
                         text=True, check=False)
    if res.returncode != 0:
        raise RuntimeError(f"benchmark worker failed:\n{res.stderr[-3000:]}")
    return json.loads(res.stdout.strip().splitlines()[-1])


def time_methods(obj, names):
    """Wrap the methods `names` of `obj` so that each adds its wall seconds to the returned dict {name: seconds}."""
    timers = {name: 0.0 for name in names}
    for name in names:
        original = getattr(obj, name)

        def timed(*a, _f=original, _n=name, **k):
            t0 = time.perf_counter()
            out = _f(*a, **k)
            timers[_n] += time.perf_counter() - t0
            return out
        setattr(obj, name, timed)
    return timers

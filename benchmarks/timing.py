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

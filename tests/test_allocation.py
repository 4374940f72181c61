"""No per-particle allocation in the stepping loop: after a warm-up, the Python-level (numpy) memory a step
allocates at its peak stays below one float per particle, and nothing accumulates over the steps (tracemalloc sees
numpy's buffers; Numba's compiled loops allocate nothing per step by construction: their buffers live on the
systems). Measured 2026-12-18: 3.9 B per particle at the peak (the wall passes' (vertices, 3) temporaries), under
1 kB net over 20 steps, in the 2-D walled dam break at 9,880 particles."""
import math
import sys
import tracemalloc
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "cases"))
import dam_break  # noqa: E402
import taylor_green  # noqa: E402


def _step_allocations(sim, steps=20):
    """(peak bytes above the start, net bytes) allocated over `steps` steps after five warm-up steps."""
    for _ in range(5):
        sim.step()
    tracemalloc.start()
    try:
        base = tracemalloc.get_traced_memory()[0]
        tracemalloc.reset_peak()
        for _ in range(steps):
            sim.step()
        current, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    return peak - base, current - base


def test_walled_dam_break_steps_allocate_no_particle_arrays():
    scene, _, _ = dam_break.build(0.146 / math.sqrt(10000 / 2.0))
    sim = scene.build()
    peak, net = _step_allocations(sim)
    assert peak < 8 * sim.fluid.n, (peak, sim.fluid.n)
    assert abs(net) < 4096, net


def test_periodic_steps_allocate_no_particle_arrays():
    sim = taylor_green.build(40).build()
    peak, net = _step_allocations(sim)
    assert peak < 8 * sim.fluid.n, (peak, sim.fluid.n)
    assert abs(net) < 4096, net

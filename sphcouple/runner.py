"""Runs a built simulation under the case/result contract (DESIGN.md section 6) and writes its summary."""
import argparse
import time
from pathlib import Path

from .checkpoint import read_checkpoint
from .guards import check_run_arguments
from .output import ResultWriter

CHECKPOINT = "checkpoint.h5"


def case_arguments(description, *, t_end, dx=None):
    """An argparse parser with the contract's options --t-end, --out (and --dx when the case uses it)."""
    parser = argparse.ArgumentParser(description=description)
    if dx is not None:
        parser.add_argument("--dx", type=float, default=dx, help=f"particle spacing (default {dx})")
    parser.add_argument("--t-end", type=float, default=t_end, help=f"end time, s (default {t_end})")
    parser.add_argument("--out", default=None, help="output directory (default: runs/<case>)")
    parser.add_argument("--probe-every", type=float, default=None, help="probe interval (simulated time)")
    parser.add_argument("--snapshot-every", type=float, default=None, help="snapshot interval (simulated time)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("--checkpoint-every", type=float, default=None,
                        help=f"write OUT/{CHECKPOINT} every this much simulated time (default: never)")
    parser.add_argument("--restart", default=None, metavar="PATH",
                        help="continue from a checkpoint of the same case and options, writing into a new --out")
    return parser


def spacings(parser, length, dx, default):
    """The whole number n = length / dx of particle spacings across `length` (a periodic side, a channel) for a
    case's --dx option, or `default` when dx is None; a dx that does not divide `length` into whole spacings (to
    1e-3 of a spacing) is a usage error of `parser` naming the nearest divisor."""
    if dx is None:
        return default
    n = max(1, int(round(length / dx))) if dx > 0 else 0
    if n == 0 or abs(length / dx - n) > 1e-3:
        parser.error(f"--dx {dx!r} does not divide the length {length!r} into whole spacings; use a divisor, "
                     f"for example --dx {length / max(n, 1)!r} ({max(n, 1)} spacings)")
    return n


def run_case(sim, *, case, parameters, t_end, out, probe_every=None, snapshot_every=None, progress=None,
             metrics=None, checkpoint_every=None, restart=None):
    """Run `sim` to t_end writing probes.csv and fields.h5/.xdmf into `out`, then summary.json.

    `metrics` is a function sim -> dict of named scalar results (errors against references); it is evaluated
    after the run. `checkpoint_every` writes `out`/checkpoint.h5 at that interval (`sphcouple.checkpoint`);
    `restart` (a checkpoint path) continues from it: `out` must not hold results yet (the earlier run's stay
    where they are), its probes.csv starts with the restored probe history, its snapshots with the restart.
    Returns the summary dict.
    """
    if restart is not None:
        read_checkpoint(sim, restart)
    check_run_arguments(sim.t, t_end, probe_every, snapshot_every, checkpoint_every)  # before the writer clears `out`
    start = time.perf_counter()
    with ResultWriter(out, case, parameters, sim.fluid.dim, overwrite=restart is None) as writer:
        history = sim.probe_history
        for values in zip(*history.values()):
            writer.probe_row(dict(zip(history, values)))
        sim.run(t_end, probe_every=probe_every, writer=writer, snapshot_every=snapshot_every, progress=progress,
                checkpoint_every=checkpoint_every, checkpoint_path=Path(out) / CHECKPOINT)
        values = metrics(sim) if metrics is not None else {}
        return writer.summary(counts=sim.counts(), steps=sim.steps, wall_seconds=sim.wall_seconds,
                              particle_steps=float(sim.fluid.n) * sim.steps, metrics=values,
                              extra={"total_seconds": time.perf_counter() - start, "t_end": sim.t})

"""Guards around `Simulation.run`: its arguments are checked before the first step, and a blow-up stops the run
with the last finite state saved.

    check_run_arguments(sim.t, t_end, probe_every, snapshot_every)
    guard = BlowUpGuard(sim, writer)
    ...
    with guard:                # per step: on FloatingPointError the last finite state is written as the
        sim.step(dt_max)       # snapshot 'last_good' and the error names it
        sim.check_finite()
"""
import math
import numbers

import numpy as np

LAST_GOOD = "last_good"


def check_run_arguments(t_now, t_end, probe_every, snapshot_every, checkpoint_every=None):
    """Raise ValueError (saying what to change) for a t_end that is not a finite time at or after t_now, or a
    probe, snapshot or checkpoint interval that is not a positive finite number (None is allowed: probes and
    snapshots at the start and the end only, no checkpoints)."""
    if not (isinstance(t_end, numbers.Real) and math.isfinite(t_end)):
        raise ValueError(f"t_end = {t_end!r} must be a finite time >= the current time {t_now:g}")
    if not t_end >= t_now:
        raise ValueError(f"t_end = {t_end!r} lies before the current time {t_now:g}: give t_end >= {t_now:g}")
    for name, every in (("probe_every", probe_every), ("snapshot_every", snapshot_every),
                        ("checkpoint_every", checkpoint_every)):
        if every is not None and not (isinstance(every, numbers.Real) and every > 0 and math.isfinite(every)):
            raise ValueError(f"{name} = {every!r} must be a positive interval of simulated time, "
                             f"or None (only at the start and the end)")


class BlowUpGuard:
    """Keeps a copy of the last state that passed the blow-up check; saves it when a step blows up.

    Used as a context manager around one step and its check. Without a writer it does nothing (the error
    passes unchanged). With a `output.ResultWriter`, the state after each good step is copied (positions and
    `Simulation.snapshot_fields()`, about 10 floats per particle); on a FloatingPointError that copy is written
    as the snapshot named 'last_good' and the error is raised again with where it is in its message.
    """

    def __init__(self, sim, writer=None):
        self.sim, self.writer = sim, writer
        self.kept = None
        if writer is not None and blow_up_reason(sim.fluid) is None:
            self.keep()

    def keep(self):
        """Copy the current state (time, step, positions, snapshot fields)."""
        s = self.sim
        self.kept = (s.t, s.steps, np.array(s.positions), {k: np.array(v) for k, v in s.snapshot_fields().items()})

    def save(self):
        """Write the kept state as snapshot 'last_good'; returns a sentence saying where (or that none was kept)."""
        if self.kept is None:
            return "no good state was kept to save (the state was already blown up when the run started)"
        t, steps, pos, fields = self.kept
        try:
            self.writer.snapshot(t, pos, fields, name=LAST_GOOD)
        except (OSError, RuntimeError, ValueError) as error:  # the blow-up is the error to report
            return f"the last good state (t = {t:.6g}, step {steps}) could not be saved: {error}"
        return (f"the last good state (t = {t:.6g}, step {steps}) is saved as snapshot {LAST_GOOD!r} in "
                f"{self.writer.out_dir / 'fields.h5'} (read_snapshots(out_dir, name={LAST_GOOD!r}))")

    def __enter__(self):
        return self

    def __exit__(self, kind, error, tb):
        if self.writer is None:
            return False
        if kind is None:
            self.keep()
            return False
        if issubclass(kind, FloatingPointError):
            raise FloatingPointError(f"{error}; {self.save()}") from error
        return False


def blow_up_reason(fluid):
    """Why the fluid's state is blown up, or None: a NaN or infinite density, speed or acceleration, or a speed
    above the speed of sound c0 (Mach > 1: the weakly compressible model, built on Mach^2 << 1, no longer holds,
    and the time step collapses with it)."""
    if not (math.isfinite(float(fluid.rho.sum())) and math.isfinite(fluid.v_max) and math.isfinite(fluid.a_max)):
        return "non-finite density or velocity"
    if fluid.v_max > fluid.eos.c0:
        return (f"speed {fluid.v_max:.3g} above the speed of sound c0 = {fluid.eos.c0:.3g} (Mach > 1)"
                + _escape_hint(fluid))
    return None


def _escape_hint(fluid):
    """A hint when the fastest particle is outside the walls' bounding box (it left an open tank and falls)."""
    if fluid.walls is None or fluid.n == 0:
        return ""
    fastest = int(np.argmax(np.einsum("ij,ij->i", fluid.vel, fluid.vel)))
    x = fluid.pos[fastest, : fluid.dim]
    lower, upper = fluid.walls.bounds()
    if np.all((x >= lower[: fluid.dim]) & (x <= upper[: fluid.dim])):
        return ""
    return (f"; the fastest particle is outside the walls, at {tuple(round(float(c), 4) for c in x)}: water that "
            f"leaves an open tank falls without end; Scene(domain=Box(...)) removes what leaves the domain")

"""The scene's domain: fluid particles that leave it are removed at the end of their step, and logged.

    Scene(..., domain=Box((0, 0, 0), (3.22, 1.0, math.inf)))   # an open tank: what leaves its footprint goes

A particle that left an open tank over its top keeps falling under gravity with nothing to stop it: its speed
sets the time step (CFL on max |v|) and, after about c0 / g seconds, passes the speed of sound (the run is
stopped as blown up). DualSPHysics excludes such particles from the run in the same way. `Domain` removes
every particle outside its box (`FluidSystem.remove_particles`: the mass counts in `mass_left`) and keeps,
for each one, the time, the id and the position it had when it was removed, so that a case can tell water that
left over an open top from water that went through a wall (`removed_at`).
"""
import numpy as np
from numba import njit

from .geometry import Box


@njit(cache=True)
def count_outside(pos, lower, upper):
    """How many rows of pos (N, 3) lie outside [lower, upper) (3-vectors; +-inf for an unbounded axis)."""
    count = 0
    for i in range(pos.shape[0]):
        for d in range(3):
            if pos[i, d] < lower[d] or pos[i, d] >= upper[d]:
                count += 1
                break
    return count


class Domain:
    """The box outside which fluid particles are removed (a `Box` of the scene's dimension; its bounds may be
    +-inf, e.g. no ceiling over an open tank), with the log of the particles removed so far."""

    def __init__(self, box, dim):
        if not isinstance(box, Box) or box.dim != dim:
            raise ValueError(f"domain must be a Box of dimension {dim}, got {box!r}")
        self.box = box
        self.lower = np.full(3, -np.inf)
        self.upper = np.full(3, np.inf)
        self.lower[:dim], self.upper[:dim] = box.lower, box.upper
        self._log = {"t": np.zeros(0), "id": np.zeros(0, dtype=np.int64), "position": np.zeros((0, 3))}

    def __repr__(self):
        return f"Domain({self.box!r})"

    def check_contains(self, pos):
        """Raise unless every initial fluid position (N, dim) lies inside the domain."""
        outside = ~self.box.contains(pos)
        if outside.any():
            x = tuple(float(c) for c in pos[np.argmax(outside)])
            raise ValueError(f"{int(outside.sum())} fluid particles lie outside the domain {self.box!r} at the "
                             f"start, the first at {x}: enlarge the domain or move the fluid")

    def remove_outside(self, fluid, t):
        """Remove the fluid particles outside the box now (time t) and log them; returns how many. Raises
        RuntimeError if none would be left (a run cannot go on without fluid)."""
        count = count_outside(fluid.pos, self.lower, self.upper)
        if count == 0:
            return 0
        if count == fluid.n:
            raise RuntimeError(f"all {count} fluid particles have left the domain {self.box!r} by t = {t:.6g}: "
                               f"no fluid is left to step")
        gone = ~np.all((fluid.pos >= self.lower) & (fluid.pos < self.upper), axis=1)
        self._log = {"t": np.append(self._log["t"], np.full(int(gone.sum()), t)),
                     "id": np.append(self._log["id"], fluid.ids[gone]),
                     "position": np.vstack([self._log["position"], fluid.pos[gone]])}
        return fluid.remove_particles(gone)

    @property
    def removed(self):
        """How many particles were removed so far."""
        return self._log["id"].size

    def removed_at(self):
        """(t (K,), ids (K,), positions (K, 3)) of the K particles removed so far, in the order they went."""
        return self._log["t"].copy(), self._log["id"].copy(), self._log["position"].copy()

    def state(self):
        """A copy of the log (for checkpoints)."""
        return {k: v.copy() for k, v in self._log.items()}

    def set_state(self, state):
        """Restore a log made by `state()`."""
        self._log = {"t": np.asarray(state["t"], dtype=float).reshape(-1),
                     "id": np.asarray(state["id"], dtype=np.int64).reshape(-1),
                     "position": np.asarray(state["position"], dtype=float).reshape(-1, 3)}

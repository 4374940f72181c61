"""A piston wavemaker as a wall motion: the tank's end wall moves along x, the floor under the water shortens.

    stroke = waves.paddle_signal(S, period, ramp)                        # t -> (X, X')
    walls = WallSystem(geometry, motion=Piston(geometry, x_far=L, displacement=stroke))

Every vertex left of `x_far` moves by X(t) s(x), s(x) = (x_far - x) / (x_far - x0) clipped to [0, 1], x0 the
piston's rest position (the leftmost vertices): the piston wall itself by X, the floor's vertices in proportion,
so that no element ends at the moving corner and none is uncovered; the floor's elements change length evenly
and its vertex masses follow them (`WallSystem._follow_measures`). The floor moves along itself, and
the piston's work on the water is -sum F_s . v_s (docs/walls.md "Moving walls").
"""
import numpy as np


class Piston:
    """The motion of a piston at the left end of a 2-D tank (module docstring): `displacement(t)` returns the
    piston's (X, dX/dt); `x_far` (> the piston's x) is where the floor's motion ends (the far wall or the end of a
    damping zone). Called at t it returns (vertex positions (K, 2), vertex velocities (K, 2))."""

    def __init__(self, geometry, x_far, displacement):
        if not hasattr(geometry, "vertices"):
            geometry.finish()
        if geometry.vertices.shape[1] != 2:
            raise ValueError("Piston is a 2-D wall motion")
        self.vertices = np.array(geometry.vertices, dtype=float)
        x = self.vertices[:, 0]
        x0 = float(x.min())
        if not (np.isfinite(x_far) and x_far > x0):
            raise ValueError(f"Piston: x_far = {x_far!r} must lie right of the piston at x = {x0:g}")
        self.share = np.clip((x_far - x) / (x_far - x0), 0.0, 1.0)
        self.displacement = displacement

    def __call__(self, t):
        """(positions, velocities) of the vertex particles at t."""
        X, V = self.displacement(t)
        pos, vel = self.vertices.copy(), np.zeros_like(self.vertices)
        pos[:, 0] += X * self.share
        vel[:, 0] = V * self.share
        return pos, vel

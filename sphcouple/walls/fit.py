"""Does the fluid fit its walls? Geometric checks run by `Scene.build` before anything is computed.

The semi-analytical walls define gamma (the fluid fraction of the kernel support) by the side of each wall the
fluid is on. Two set-ups make that side meaningless:

- a particle on the wrong side of a closed wall (outside a tank, inside an obstacle), however far from it: the
  near-wall gamma check of `Scene` only sees particles within the kernel support of a wall;
- a particle within the kernel support 2h of the free end of an open wall (an open tank filled to the brim,
  or a fluid region reaching above its side walls): the fluid flows round the end, and gamma there counts the
  wall's far side as fluid or not depending on the angle.
"""
import numpy as np


def inside_polygon(vertices, x):
    """Mask of the points x (N, 2) inside the closed polygon `vertices` (K, 2), by the crossing-number rule."""
    inside = np.zeros(len(x), dtype=bool)
    a, b = vertices, np.roll(vertices, -1, axis=0)
    for (x0, y0), (x1, y1) in zip(a, b):
        straddles = (y0 > x[:, 1]) != (y1 > x[:, 1])
        with np.errstate(divide="ignore", invalid="ignore"):
            x_cross = x0 + (x[:, 1] - y0) * (x1 - x0) / (y1 - y0)
        inside ^= straddles & (x[:, 0] < x_cross)
    return inside


def check_enclosed(geometry, x):
    """Raise if a point of x (N, 2) is on the wrong side of a closed wall of `geometry` (a `WallGeometry`)."""
    for vertices, fluid_inside, name in geometry.closed_loops():
        wrong = np.flatnonzero(inside_polygon(vertices, x) != fluid_inside)
        if wrong.size:
            side, other = ("outside", "inside") if fluid_inside else ("inside", "outside")
            raise ValueError(f"{wrong.size} fluid particles lie outside the walls: {side} the closed wall {name!r} "
                             f"(first at {_point(x[wrong[0]])}), whose fluid side is {other}: move the fluid "
                             f"regions {other} it, or check its fluid_side")


def check_clear_of_open_ends(geometry, x, reach):
    """Raise if a point of x (N, 2) lies within `reach` (the kernel support 2h) of an open wall's free end."""
    ends, names = geometry.open_ends()
    for end, name in zip(ends, names):
        d = np.linalg.norm(x - end, axis=1)
        near = np.flatnonzero(d < reach)
        if near.size:
            raise ValueError(f"{near.size} fluid particles lie within the kernel support 2h = {reach:g} of the open "
                             f"end {_point(end)} of wall {name!r} (the nearest at {d.min():.3g}): the fluid would flow "
                             f"round the end of the wall; extend the wall at least 2h past the fluid, lower the "
                             f"fluid, or close the wall")


def _point(p):
    return "(" + ", ".join(f"{float(c):.6g}" for c in p) + ")"

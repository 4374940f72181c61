"""One boundary element in either dimension: a segment (2-D) or a triangle (3-D), as every wall loop sees it.

The loops of `passes` are written once for both dimensions: positions and vectors always have three components
(z = 0 in 2-D, so the sums are the 2-D ones to the bit), and an element s is given by its corners ep0[s], ep1[s]
and, for a triangle, ep2[s]. A 2-D wall passes an ep2 with no rows, which selects the segment formulas
(`gamma2d`); a 3-D wall passes its third corners (`gamma3d`). The branch is on the table's shape, the same for
every element of a call, so it costs one predictable test per element.
"""
from numba import njit

from .gamma2d import segment_gamma_deficit, segment_integral
from .gamma3d import triangle_integral_and_deficit


@njit(cache=True, inline="always")
def element_near(xa, ya, za, ecen, s, reach2):
    """Whether element s can meet the support of r_a: |r_a - c_s|^2 < reach2 = (2h + the largest centre-to-corner
    distance)^2 (`WallSystem.element_reach`). An element that fails it contributes exactly 0; the test spares the
    loops the call (a cell's neighbours hold far more elements than a support meets, most of all in 3-D)."""
    rx = xa - ecen[s, 0]
    ry = ya - ecen[s, 1]
    rz = za - ecen[s, 2]
    return rx * rx + ry * ry + rz * rz < reach2


@njit(cache=True, inline="always")
def normal_distance(xa, ya, za, ep0, enorm, s):
    """d_as = n_s . (r_a - r_s0): the signed distance of r_a from the element's line or plane."""
    return (xa - ep0[s, 0]) * enorm[s, 0] + (ya - ep0[s, 1]) * enorm[s, 1] + (za - ep0[s, 2]) * enorm[s, 2]


@njit(cache=True, inline="always")
def has_visibility(ep2):
    """Whether the thin-wall visibility rule (`visibility`) applies: 2-D walls (ep2 has no rows). 3-D walls are
    required to be thicker than the kernel support instead (`WallSystem.first_pair_through_walls`)."""
    return ep2.shape[0] == 0


@njit(cache=True, inline="always")
def element_integral_and_deficit(kind, h, xa, ya, za, ep0, ep1, ep2, enorm, s):
    """(I_as, D_as): I_as = int_s w(|r_a - r|) dGamma over element s (exact; 0 beyond 2h), so that grad gamma_as =
    I_as n_s, and D_as the kernel mass in the shadow of s seen from r_a, signed (gamma_a = 1 - sum_s D_as); a
    triangle's both from one evaluation (`gamma3d.triangle_integral_and_deficit`)."""
    if ep2.shape[0] == 0:
        return (segment_integral(kind, h, xa, ya, ep0[s, 0], ep0[s, 1], ep1[s, 0], ep1[s, 1]),
                segment_gamma_deficit(kind, h, xa, ya, ep0[s, 0], ep0[s, 1], ep1[s, 0], ep1[s, 1], enorm[s, 0],
                                      enorm[s, 1]))
    return triangle_integral_and_deficit(kind, h, xa, ya, za, ep0[s, 0], ep0[s, 1], ep0[s, 2], ep1[s, 0], ep1[s, 1],
                                         ep1[s, 2], ep2[s, 0], ep2[s, 1], ep2[s, 2], enorm[s, 0], enorm[s, 1],
                                         enorm[s, 2])


FOOT_TOL = 1e-9  # relative: a foot point this close outside an element's edge counts as on it


@njit(cache=True, inline="always")
def foot_on_element(xa, ya, za, ep0, ep1, ep2, enorm, s):
    """Whether the perpendicular from r_a to element s's line or plane meets the element (its ends, or edges,
    included to FOOT_TOL)."""
    rx = xa - ep0[s, 0]
    ry = ya - ep0[s, 1]
    rz = za - ep0[s, 2]
    ux = ep1[s, 0] - ep0[s, 0]
    uy = ep1[s, 1] - ep0[s, 1]
    uz = ep1[s, 2] - ep0[s, 2]
    if ep2.shape[0] == 0:
        t = (rx * ux + ry * uy) / (ux * ux + uy * uy)
        return -FOOT_TOL <= t <= 1.0 + FOOT_TOL
    vx = ep2[s, 0] - ep0[s, 0]
    vy = ep2[s, 1] - ep0[s, 1]
    vz = ep2[s, 2] - ep0[s, 2]
    uu = ux * ux + uy * uy + uz * uz
    uv = ux * vx + uy * vy + uz * vz
    vv = vx * vx + vy * vy + vz * vz
    ru = rx * ux + ry * uy + rz * uz
    rv = rx * vx + ry * vy + rz * vz
    det = uu * vv - uv * uv
    b1 = (ru * vv - rv * uv) / det  # the foot = r_0 + b1 (r_1 - r_0) + b2 (r_2 - r_0)
    b2 = (rv * uu - ru * uv) / det
    return b1 >= -FOOT_TOL and b2 >= -FOOT_TOL and b1 + b2 <= 1.0 + FOOT_TOL

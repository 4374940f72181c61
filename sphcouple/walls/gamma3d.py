"""Closed-form 3-D wall renormalisation gamma_a and its gradient for triangular boundary elements (USAW walls).

The 3-D counterpart of ``gamma2d`` (same conventions; Mayrhofer, Ferrand, Kassiotis, Violeau & Morel 2015, Numer.
Algorithms 68:15, give the 3-D extension): for a particle a at r_a and a triangle T (corners p0, p1, p2, unit normal
n pointing INTO the fluid)

* ``I_T = int_T w(|r_a - r|) dS``, so that ``grad gamma_aT = n I_T`` and ``grad_a gamma_a = sum_T n_T I_T``;
* the shadow deficit ``D_T = sigma_T int_(solid angle of T) Fbar(R(Omega)) dOmega
  = sigma_T int_T Fbar(R) |d| / R^3 dS``, ``Fbar(R) = int_R^2h w(s) s^2 ds`` (kernel mass beyond R per steradian,
  ``Fbar(0) = 1/(4 pi)``), ``sigma_T = +1`` when ``n . (r_a - p0) >= 0`` else -1, d the distance of r_a to T's
  plane, so that ``gamma_a = 1 - sum_T D_T`` for any closed or open triangulated wall (every triangle within 2h
  included; divergence theorem for ``V = -x Fbar(|x|) / |x|^3``, ``div V = w``, flux -1 through a small sphere
  round r_a).

Everything is exact (closed form, no quadrature) for the piecewise-polynomial kernels of ``sphcouple.kernels``
(``f(q) = sum_k c_jk q^k`` on ``q_j <= q < q_(j+1)``; the monomial coefficients and piece breaks are gamma2d's tables,
the 3-D normalisation ``Kernel.alpha(3)``).

Method (lengths scaled by h). F is the foot of the perpendicular from r_a on T's plane, ``delta = |d|``. T is the
signed sum of the three sub-triangles (F, p_i, p_(i+1)); in each, t is the in-plane distance from F to the edge's
line (the sign of the sub-triangle: + when F is on T's side of the edge), s the coordinate along the edge measured
from the foot of the perpendicular (edge from s0 to s1), ``phi = atan2(s, t)``, ``c^2 = t^2 + delta^2`` (c: distance
of r_a to the edge's line) and ``R^2 = c^2 + s^2``. The radial integrals are polynomials in R:

    int_0^rho w(sqrt(rho'^2 + delta^2)) rho' drho' = alpha_3 / h (G(R) - G(delta)),    G' = f(q) q,  G(2) = 0,
    int_0^rho Fbar delta / R^3 rho' drho'        = delta (Q(R) - Q(delta)),            Q' = Fbar / q^2, Q(2) = 0,

with ``G_j = sum_p g_jp R^p + g_j0`` (p = 2..deg+2) and ``Q_j = -A_j / R - sum_p e_jp R^p + e_j0`` on each piece
(``Fbar_j = A_j - sum_k alpha_3 c_jk R^(k+3) / (k+3)``); both vanish for ``R >= 2`` (the sub-triangle's part beyond
the support is a circular sector: a constant in phi). So each sub-triangle gives
``X (phi(s1) - phi(s0)) + sum_j [Z_j(s)]`` over the s-intervals of [s0, s1] where ``q_j <= R < q_(j+1)``
(``|s| = sqrt(q_j^2 - c^2)``), ``X = -G(delta)`` or ``-delta Q(delta)``, and ``Z_j = int_0^phi G_j(R) dphi`` or
``delta int_0^phi Q_j(R) dphi`` in closed form from

    M_p(s) = int_0^phi R^p dphi = t J_(p-2)(s) + delta^2 M_(p-2),   M_0 = phi,   delta M_(-1) = atan2(delta s, t R),
    J_k(s) = int_0^s R^k ds = (s R^k + k c^2 J_(k-2)) / (k + 1),   J_0 = s,   J_(-1) = asinh(s / c)

(all terms positive for s > 0: no cancellation in the recurrences; regular as delta -> 0; the sub-triangle with
t = 0 has no area and is skipped). The recurrences run directly on the differences [J_k], [M_p] between the ends of
each s-interval, and the three elementary functions are taken as differences too (atan2 of the angle between two
vectors; asinh(x) - asinh(y) = asinh(x sqrt(1 + y^2) - y sqrt(1 + x^2)), its argument formed without
cancellation): three elementary functions per edge and kernel piece.

Points exactly on T's plane (d == 0): ``triangle_gamma_deficit`` returns the limit along +n (sigma = +1):
``beta / (4 pi)`` for the in-plane angle beta of T seen from F (1/2 inside T, 0 outside; on T's boundary rounding
decides the side, and at a corner or edge of a wall that limit is not the one from inside the fluid anyway).
For points within ``ON_LINE_TOL`` h of the plane, ``triangle_gamma_deficit_dir`` takes the approach direction u
(into the fluid)
and returns ``sigma_u Omega_u / (4 pi)``, ``sigma_u = sign(n . u)``, Omega_u the solid angle of T's tangent cone at
r_a seen from r_a + eps u (the limit eps -> 0+): 2 pi inside T, ``2 angle(-u_perp, nu)`` on an edge (nu: the
in-plane normal of the edge into T, u_perp: u without its component along the edge), and at a corner the solid
angle of the spherical triangle (-u, e1, e2) (e1, e2: the unit edge directions from the corner;
``tan(Omega/2) = |a.(b x c)| / (1 + a.b + b.c + c.a)``, Van Oosterom & Strackee 1983). Two coplanar triangles
sharing an edge then sum to 1/2; a point on a plane, a convex right-angle edge and the inner corner of a box get
gamma = 1/2, 1/4 and 1/8 (gamma is continuous at the wall, so the sum does not depend on u as long as u points
into the fluid; ``gamma`` passes u = the normalised sum of the normals of the triangles through r_a).

Accuracy (tests/test_walls_gamma3d.py, against quadrature; the scale is 1/h for I_T, 1 for D_T): relative error
<= 4e-9 (C2), 2e-9 (C4), 7e-10 (spline) for I_T and <= 3e-10 for D_T wherever the value exceeds 1e-6 of its
scale (~1e-13 for O(1) values), absolute error <= 1e-13 (C4) / 1e-14 (C2, spline) of the scale everywhere; gamma_a
of whole walls (plane, edges, box corner, faceted cylinder) to <= 4e-13 relative. Near the edge of the support
(values 1e-10..1e-6 of the scale) the monomial form loses relative digits to cancellation as in 2-D (up to ~1e-7
C2, ~1e-4 C4, ~4e-6 spline). Within ~0.01h of T's plane the result is as ill-conditioned as its inputs near an edge
or corner (the solid angle moves by O(1) over a lateral shift of the order of the height).

Cost: about 0.35-0.4 us per call of either function (process time, one thread on a shared core) for a point 0.5h
from a triangle of side h, Wendland C2 (three edges inside the support, one kernel piece); gamma2d's
segment_gamma_deficit took 0.19 us in the same run.

Scope as in gamma2d: r_a must be in the fluid; a wall of finite thickness is fluid on both faces unless the far
face's elements are left out.
"""
import math

import numpy as np
from numba import njit

from ..kernels import KERNELS, make_kernel
from .gamma2d import _COEF, _DEG, _MAXDEG, _MAXPIECE, _NPIECE, _QB, _STRUCTURE, ON_LINE_TOL, _kind, evaluate

_NP = _MAXDEG + 3  # powers p = 0 .. deg + 2 of R in G_j and Q_j


def _poly(c, q):
    """sum_p c[p] q^p."""
    return sum(c[p] * q**p for p in range(len(c)))


def _tables():
    """By power of R: the coefficients of G_j (which = 0) and of Q_j without its -A_j / R term (which = 1); A_j;
    alpha_3. Continuity across the piece breaks fixes the constants, from G = Q = Fbar = 0 at q = 2 down."""
    nk = len(_STRUCTURE)
    co = np.zeros((2, nk, _MAXPIECE, _NP))
    abar = np.zeros((nk, _MAXPIECE))
    alpha = np.zeros(nk)
    by_kind = {make_kernel(name).kind: make_kernel(name) for name in KERNELS}
    for kind in _STRUCTURE:
        alpha[kind] = by_kind[kind].alpha(3)
        npc, dg = _NPIECE[kind], _DEG[kind]
        fmono = np.zeros((npc, _NP + 1))  # Fbar_j = A_j - sum_p fmono[j, p] q^p
        for j in range(npc):
            for k in range(dg + 1):
                c = _COEF[kind, j, k]
                fmono[j, k + 3] = alpha[kind] * c / (k + 3)
                co[0, kind, j, k + 2] = c / (k + 2)  # G_j' = f q
                co[1, kind, j, k + 2] = -alpha[kind] * c / ((k + 2) * (k + 3))  # Q_j' = Fbar_j / q^2
        g_top = q_top = a_top = 0.0  # G, Q and Fbar at the top of piece j
        for j in range(npc - 1, -1, -1):
            top, bot = _QB[kind, j + 1], _QB[kind, j]
            abar[kind, j] = a_top + _poly(fmono[j], top)
            co[0, kind, j, 0] = g_top - _poly(co[0, kind, j], top)
            co[1, kind, j, 0] = q_top + abar[kind, j] / top - _poly(co[1, kind, j], top)
            a_top = abar[kind, j] - _poly(fmono[j], bot)
            g_top = _poly(co[0, kind, j], bot)
            q_top = _poly(co[1, kind, j], bot) - abar[kind, j] / bot if bot > 0.0 else 0.0
        if abs(abar[kind, 0] - 0.25 / math.pi) > 1e-13:
            raise RuntimeError(f"gamma3d: kernel {kind} is not normalised in 3-D (Fbar(0) = {abar[kind, 0]})")
    return co, abar, alpha


_CO, _ABAR, _ALPHA3 = _tables()
_INV4PI = 0.25 / math.pi
_T_MIN = 1e-150


@njit(cache=True, inline="always")
def _edge_frame(mx, my, mz, ex, ey, ez, ax, ay, az, bx, by, bz, qa, qb):
    """(t, s0, s1) of the edge from a to b (vectors from r_a, squared lengths qa, qb), edge vector e; t measured
    from the nearer end."""
    el = math.sqrt(ex * ex + ey * ey + ez * ez)
    tx = ex / el
    ty = ey / el
    tz = ez / el
    nx = my * tz - mz * ty
    ny = mz * tx - mx * tz
    nz = mx * ty - my * tx
    if qa <= qb:
        t = -(nx * ax + ny * ay + nz * az)
    else:
        t = -(nx * bx + ny * by + nz * bz)
    return t, tx * ax + ty * ay + tz * az, tx * bx + ty * by + tz * bz


@njit(cache=True)
def _frame(h, ax, ay, az, x0, y0, z0, x1, y1, z1, x2, y2, z2):
    """Scaled geometry of T seen from r_a: (ok, d, mx, my, mz, t_0, t_1, t_2, s0_0, s1_0, s0_1, s1_1, s0_2, s1_2).

    m: T's unit normal from its corner order ((p1 - p0) x (p2 - p0)); d = m . (r_a - p) / h; edge i runs from p_i
    to p_(i+1) with unit tangent tau_i and in-plane inward normal nu_i = m x tau_i; t_i = nu_i . (F - p_i) / h,
    s0_i = tau_i . (p_i - r_a) / h, s1_i = tau_i . (p_(i+1) - r_a) / h. d and t_i are measured from the nearer
    corner, so a point close to a corner keeps its relative accuracy there. ok = False for a degenerate T or one
    whose bounding sphere (about the centroid) is beyond 2h."""
    r0x = (x0 - ax) / h
    r0y = (y0 - ay) / h
    r0z = (z0 - az) / h
    r1x = (x1 - ax) / h
    r1y = (y1 - ay) / h
    r1z = (z1 - az) / h
    r2x = (x2 - ax) / h
    r2y = (y2 - ay) / h
    r2z = (z2 - az) / h
    gx = (r0x + r1x + r2x) / 3.0
    gy = (r0y + r1y + r2y) / 3.0
    gz = (r0z + r1z + r2z) / 3.0
    rad2 = max((r0x - gx) ** 2 + (r0y - gy) ** 2 + (r0z - gz) ** 2, (r1x - gx) ** 2 + (r1y - gy) ** 2 + (r1z - gz) ** 2,
               (r2x - gx) ** 2 + (r2y - gy) ** 2 + (r2z - gz) ** 2)
    g = math.sqrt(gx * gx + gy * gy + gz * gz)
    if g >= 2.0 and (g - 2.0) ** 2 >= rad2:
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    e0x, e0y, e0z = r1x - r0x, r1y - r0y, r1z - r0z
    e1x, e1y, e1z = r2x - r1x, r2y - r1y, r2z - r1z
    e2x, e2y, e2z = r0x - r2x, r0y - r2y, r0z - r2z
    mx = e2y * e0z - e2z * e0y  # (p1 - p0) x (p2 - p0) = e2 x e0
    my = e2z * e0x - e2x * e0z
    mz = e2x * e0y - e2y * e0x
    mn = math.sqrt(mx * mx + my * my + mz * mz)
    if mn == 0.0:
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    mx /= mn
    my /= mn
    mz /= mn
    q0 = r0x * r0x + r0y * r0y + r0z * r0z
    q1 = r1x * r1x + r1y * r1y + r1z * r1z
    q2 = r2x * r2x + r2y * r2y + r2z * r2z
    if q0 <= q1 and q0 <= q2:
        d = -(mx * r0x + my * r0y + mz * r0z)
    elif q1 <= q2:
        d = -(mx * r1x + my * r1y + mz * r1z)
    else:
        d = -(mx * r2x + my * r2y + mz * r2z)
    t0, a0, b0 = _edge_frame(mx, my, mz, e0x, e0y, e0z, r0x, r0y, r0z, r1x, r1y, r1z, q0, q1)
    t1, a1, b1 = _edge_frame(mx, my, mz, e1x, e1y, e1z, r1x, r1y, r1z, r2x, r2y, r2z, q1, q2)
    t2, a2, b2 = _edge_frame(mx, my, mz, e2x, e2y, e2z, r2x, r2y, r2z, r0x, r0y, r0z, q2, q0)
    return True, d, mx, my, mz, t0, t1, t2, a0, b0, a1, b1, a2, b2


@njit(cache=True)
def _interval(kind, j, dl, d2, t, c2, lo, hi):
    """([Z_j]_lo^hi for which = 0, the same for which = 1, phi(hi) - phi(lo)): Z_j = int_0^phi G_j(R) dphi
    (which = 0) and delta int_0^phi Q_j(R) dphi (which = 1), phi = atan2(s, t), both from one run of the
    recurrences. They run on the differences [J_k], [M_p] directly, the three elementary functions as differences
    (atan2 of the angle between two vectors, asinh(x) - asinh(y) = asinh(x sqrt(1 + y^2) - y sqrt(1 + x^2)) with
    that argument formed without cancellation)."""
    rh = math.sqrt(c2 + hi * hi)
    rl = math.sqrt(c2 + lo * lo)
    if hi * lo > 0.0:
        w = c2 * (hi - lo) * (hi + lo) / (hi * rl + lo * rh)  # = hi rl - lo rh
    else:
        w = hi * rl - lo * rh
    dphi = math.atan2(t * (hi - lo), t * t + hi * lo)  # [M_0]
    dm_odd = math.atan2(dl * t * w, t * t * rh * rl + d2 * hi * lo)  # [delta M_(-1)]
    j_odd = math.asinh(w / c2)  # [J_(-1)]
    j_even = hi - lo  # [J_0]
    m_odd = t * j_odd + dl * dm_odd  # [M_1]
    m_even = dphi
    acc0 = _CO[0, kind, j, 0] * dphi
    acc1 = _CO[1, kind, j, 0] * dphi
    rkh = 1.0  # R_hi^(p - 2), R_lo^(p - 2)
    rkl = 1.0
    for p in range(2, _DEG[kind] + 3):
        k = p - 2
        if k > 0:
            rkh *= rh
            rkl *= rl
        if k % 2 == 0:
            if k > 0:
                j_even = (hi * rkh - lo * rkl + k * c2 * j_even) / (k + 1)
            m_even = t * j_even + d2 * m_even
            acc0 += _CO[0, kind, j, p] * m_even
            acc1 += _CO[1, kind, j, p] * m_even
        else:
            j_odd = (hi * rkh - lo * rkl + k * c2 * j_odd) / (k + 1)
            m_odd = t * j_odd + d2 * m_odd
            acc0 += _CO[0, kind, j, p] * m_odd
            acc1 += _CO[1, kind, j, p] * m_odd
    return acc0, dl * acc1 - _ABAR[kind, j] * dm_odd, dphi


@njit(cache=True)
def _sub_triangle(kind, dl, d2, x0, x1, t, s0, s1):
    """X (phi(s1) - phi(s0)) + sum_j [Z_j] over the s-intervals of [s0, s1] inside piece j (and inside R < 2), for
    which = 0 and 1 (X = x0, x1)."""
    c2 = t * t + d2
    total0 = 0.0
    total1 = 0.0
    covered = 0.0  # sum of the intervals' phi spans: the whole edge's when it lies inside the support
    inside = True
    for j in range(_NPIECE[kind]):
        qa = _QB[kind, j]
        qb = _QB[kind, j + 1]
        last = j == _NPIECE[kind] - 1
        if qb * qb <= c2:
            inside = inside and not last
            continue
        ub = math.sqrt(qb * qb - c2)
        if last and (s0 < -ub or s1 > ub):
            inside = False
        if qa * qa <= c2:  # the piece covers the foot of the perpendicular: one interval through s = 0
            lo = max(s0, -ub)
            hi = min(s1, ub)
            if hi > lo:
                v0, v1, dp = _interval(kind, j, dl, d2, t, c2, lo, hi)
                total0 += v0
                total1 += v1
                covered += dp
        else:
            ua = math.sqrt(qa * qa - c2)
            lo = max(s0, ua)
            hi = min(s1, ub)
            if hi > lo:
                v0, v1, dp = _interval(kind, j, dl, d2, t, c2, lo, hi)
                total0 += v0
                total1 += v1
                covered += dp
            lo = max(s0, -ub)
            hi = min(s1, -ua)
            if hi > lo:
                v0, v1, dp = _interval(kind, j, dl, d2, t, c2, lo, hi)
                total0 += v0
                total1 += v1
                covered += dp
    if not inside:
        covered = math.atan2(t * (s1 - s0), t * t + s0 * s1)
    return total0 + x0 * covered, total1 + x1 * covered


@njit(cache=True, inline="always")
def _seg_dist2(t, s0, s1):
    """Squared in-plane distance from F to the edge segment."""
    if s0 > 0.0:
        return t * t + s0 * s0
    if s1 < 0.0:
        return t * t + s1 * s1
    return t * t


@njit(cache=True)
def _triangle_sum(kind, d, t0, t1, t2, a0, b0, a1, b1, a2, b2):
    """(sum_i sign(t_i) (sub-triangle i) for which = 0 and 1) = (h I_T / alpha_3, |D_T| = int_T Fbar delta / R^3
    dS); exactly (0, 0) when T is entirely beyond the support (its distance from r_a >= 2h)."""
    dl = abs(d)
    if dl >= 2.0:
        return 0.0, 0.0
    d2 = dl * dl
    if t0 < 0.0 or t1 < 0.0 or t2 < 0.0:  # F outside T: distance to T from its edges
        if d2 + min(_seg_dist2(t0, a0, b0), _seg_dist2(t1, a1, b1), _seg_dist2(t2, a2, b2)) >= 4.0:
            return 0.0, 0.0
    j = 0
    while j + 1 < _NPIECE[kind] and dl >= _QB[kind, j + 1]:
        j += 1
    pw0 = 0.0  # sum_p co_p delta^p
    pw1 = 0.0
    dp = 1.0
    for p in range(_DEG[kind] + 3):
        pw0 += _CO[0, kind, j, p] * dp
        pw1 += _CO[1, kind, j, p] * dp
        dp *= dl
    x0 = -pw0
    x1 = _ABAR[kind, j] - dl * pw1
    # a sub-triangle with F on its edge's line has no area (skipped below |t| = 1e-150, which also keeps
    # c^2 = t^2 + delta^2 > 0; what that leaves out is O(t / delta))
    total0 = 0.0
    total1 = 0.0
    for t, lo, hi in ((t0, a0, b0), (t1, a1, b1), (t2, a2, b2)):
        if abs(t) > _T_MIN:
            sign = math.copysign(1.0, t)
            v0, v1 = _sub_triangle(kind, dl, d2, x0, x1, abs(t), lo, hi)
            total0 += sign * v0
            total1 += sign * v1
    return total0, total1


@njit(cache=True)
def triangle_integral_and_deficit(kind, h, ax, ay, az, x0, y0, z0, x1, y1, z1, x2, y2, z2, nx, ny, nz):
    """(I_T, D_T) from one evaluation of the geometry and the recurrences (`triangle_integral`,
    `triangle_gamma_deficit`), as the wall loops need both for every pair (`walls.pair_table`)."""
    ok, d, mx, my, mz, t0, t1, t2, a0, b0, a1, b1, a2, b2 = _frame(h, ax, ay, az, x0, y0, z0, x1, y1, z1, x2, y2, z2)
    if not ok:
        return 0.0, 0.0
    s0, s1 = _triangle_sum(kind, d, t0, t1, t2, a0, b0, a1, b1, a2, b2)
    sigma = 1.0 if d * (mx * nx + my * ny + mz * nz) >= 0.0 else -1.0
    return _ALPHA3[kind] / h * s0, sigma * s1


@njit(cache=True)
def triangle_integral(kind, h, ax, ay, az, x0, y0, z0, x1, y1, z1, x2, y2, z2):
    """I_T = int_T w(|r_a - r|) dS over the triangle p0 p1 p2 (exact; 0 beyond 2h); grad gamma_aT = n_T I_T.

    I_T = alpha_3 / h sum_i sign(t_i) [-G(delta) (phi(s1_i) - phi(s0_i)) + sum_j Z_j] (module docstring)."""
    return triangle_integral_and_deficit(kind, h, ax, ay, az, x0, y0, z0, x1, y1, z1, x2, y2, z2, 0.0, 0.0, 1.0)[0]


@njit(cache=True)
def triangle_gamma_deficit(kind, h, ax, ay, az, x0, y0, z0, x1, y1, z1, x2, y2, z2, nx, ny, nz):
    """D_T = sigma_T int_T Fbar(R) |d| / R^3 dS (exact), so that gamma_a = 1 - sum_T D_T.

    sigma_T = +1 when n . (r_a - p0) >= 0 (n: unit normal into the fluid), -1 otherwise. Exactly on T's plane
    (d == 0) this is the limit along +n, (in-plane angle of T seen from r_a) / (4 pi): 1/2 inside T, 0 outside (on
    T's boundary rounding picks the side: use triangle_gamma_deficit_dir for points on the wall)."""
    return triangle_integral_and_deficit(kind, h, ax, ay, az, x0, y0, z0, x1, y1, z1, x2, y2, z2, nx, ny, nz)[1]


@njit(cache=True)
def triangle_gamma_deficit_dir(kind, h, ax, ay, az, x0, y0, z0, x1, y1, z1, x2, y2, z2, nx, ny, nz, ux, uy, uz):
    """triangle_gamma_deficit, except for r_a within ON_LINE_TOL*h of T's plane, where it returns the limit of D_T
    as the point approaches r_a along the unit direction u (into the fluid): sigma_u Omega_u / (4 pi), sigma_u = +1
    if n . u >= 0 else -1, with Omega_u = 2 pi inside T, 2 angle(-u_perp, nu) on an edge (nu: the edge's in-plane
    normal into T), the solid angle of the spherical triangle (-u, e1, e2) at a corner (e1, e2: unit edge
    directions from it), 0 outside T. For a wall particle pass u = the normalised sum of the normals of the
    triangles through r_a."""
    ok, d, mx, my, mz, t0, t1, t2, a0, b0, a1, b1, a2, b2 = _frame(h, ax, ay, az, x0, y0, z0, x1, y1, z1, x2, y2, z2)
    if not ok:
        return 0.0
    if abs(d) > ON_LINE_TOL:
        sigma = 1.0 if d * (mx * nx + my * ny + mz * nz) >= 0.0 else -1.0
        return sigma * _triangle_sum(kind, d, t0, t1, t2, a0, b0, a1, b1, a2, b2)[1]
    sigma = 1.0 if nx * ux + ny * uy + nz * uz >= 0.0 else -1.0
    if min(t0, t1, t2) < -ON_LINE_TOL:
        return 0.0
    # corners: r_a within the tolerance of p_k (the ends of edges k and k - 1)
    px = (x0, x1, x2)
    py = (y0, y1, y2)
    pz = (z0, z1, z2)
    for k in range(3):
        if (px[k] - ax) ** 2 + (py[k] - ay) ** 2 + (pz[k] - az) ** 2 <= (ON_LINE_TOL * h) ** 2:
            e1x, e1y, e1z = px[(k + 1) % 3] - px[k], py[(k + 1) % 3] - py[k], pz[(k + 1) % 3] - pz[k]
            e2x, e2y, e2z = px[(k + 2) % 3] - px[k], py[(k + 2) % 3] - py[k], pz[(k + 2) % 3] - pz[k]
            l1 = math.sqrt(e1x * e1x + e1y * e1y + e1z * e1z)
            l2 = math.sqrt(e2x * e2x + e2y * e2y + e2z * e2z)
            e1x, e1y, e1z = e1x / l1, e1y / l1, e1z / l1
            e2x, e2y, e2z = e2x / l2, e2y / l2, e2z / l2
            triple = -(ux * (e1y * e2z - e1z * e2y) + uy * (e1z * e2x - e1x * e2z) + uz * (e1x * e2y - e1y * e2x))
            den = 1.0 - (ux * e1x + uy * e1y + uz * e1z) + (e1x * e2x + e1y * e2y + e1z * e2z) \
                - (ux * e2x + uy * e2y + uz * e2z)
            return sigma * 2.0 * math.atan2(abs(triple), den) * _INV4PI
    tt = (t0, t1, t2)
    for i in range(3):
        if abs(tt[i]) <= ON_LINE_TOL:  # on edge i (not at a corner): the edge from p_i to p_(i+1)
            k = (i + 1) % 3
            ex, ey, ez = px[k] - px[i], py[k] - py[i], pz[k] - pz[i]
            el = math.sqrt(ex * ex + ey * ey + ez * ez)
            ex, ey, ez = ex / el, ey / el, ez / el
            vx = my * ez - mz * ey  # nu = m x tau, into T
            vy = mz * ex - mx * ez
            vz = mx * ey - my * ex
            ang = math.atan2(abs(ux * mx + uy * my + uz * mz), -(ux * vx + uy * vy + uz * vz))
            return sigma * ang / (2.0 * math.pi)
    return 0.5 * sigma


# ---------------------------------------------------------------------------------------------------------------------
# Array conveniences (brute force over all triangles; for tests and set-up)


def _arrays(points, triangles, normals):
    p = np.ascontiguousarray(np.asarray(points, dtype=np.float64).reshape(-1, 3))
    t = np.ascontiguousarray(np.asarray(triangles, dtype=np.float64).reshape(-1, 3, 3))
    if normals is None:
        normals = np.zeros((len(t), 3))
    n = np.ascontiguousarray(np.asarray(normals, dtype=np.float64).reshape(-1, 3))
    if len(n) != len(t):
        raise ValueError(f"{len(t)} triangles but {len(n)} normals")
    return p, t, n


@njit(cache=True)
def _on_triangle(h, a, tri):
    """True when a is within ON_LINE_TOL h of the triangle (its plane, inside or on its boundary)."""
    ok, d, mx, my, mz, t0, t1, t2, a0, b0, a1, b1, a2, b2 = _frame(
        h, a[0], a[1], a[2], tri[0, 0], tri[0, 1], tri[0, 2], tri[1, 0], tri[1, 1], tri[1, 2], tri[2, 0], tri[2, 1],
        tri[2, 2])
    return ok and abs(d) <= ON_LINE_TOL and min(t0, t1, t2) >= -ON_LINE_TOL


@njit(cache=True)
def _pair_loop(kind, h, p, t, n, which, out):
    """out[i, k] = I (which = 0) or D (which = 1) for point i and triangle k."""
    for i in range(p.shape[0]):
        for k in range(t.shape[0]):
            c = t[k]
            if which == 0:
                out[i, k] = triangle_integral(kind, h, p[i, 0], p[i, 1], p[i, 2], c[0, 0], c[0, 1], c[0, 2],
                                              c[1, 0], c[1, 1], c[1, 2], c[2, 0], c[2, 1], c[2, 2])
            else:
                out[i, k] = triangle_gamma_deficit(kind, h, p[i, 0], p[i, 1], p[i, 2], c[0, 0], c[0, 1], c[0, 2],
                                                   c[1, 0], c[1, 1], c[1, 2], c[2, 0], c[2, 1], c[2, 2],
                                                   n[k, 0], n[k, 1], n[k, 2])


@njit(cache=True)
def _gamma_loop(kind, h, p, t, n, out):
    for i in range(p.shape[0]):
        # approach direction for points on the wall: normalised sum of the normals of the triangles through r_a
        ux = 0.0
        uy = 0.0
        uz = 0.0
        on_wall = False
        for k in range(t.shape[0]):
            if _on_triangle(h, p[i], t[k]):
                on_wall = True
                ux += n[k, 0]
                uy += n[k, 1]
                uz += n[k, 2]
        un = math.sqrt(ux * ux + uy * uy + uz * uz)
        g = 1.0
        for k in range(t.shape[0]):
            c = t[k]
            if on_wall and un > 0.0:
                g -= triangle_gamma_deficit_dir(kind, h, p[i, 0], p[i, 1], p[i, 2], c[0, 0], c[0, 1], c[0, 2],
                                                c[1, 0], c[1, 1], c[1, 2], c[2, 0], c[2, 1], c[2, 2],
                                                n[k, 0], n[k, 1], n[k, 2], ux / un, uy / un, uz / un)
            else:
                g -= triangle_gamma_deficit(kind, h, p[i, 0], p[i, 1], p[i, 2], c[0, 0], c[0, 1], c[0, 2],
                                            c[1, 0], c[1, 1], c[1, 2], c[2, 0], c[2, 1], c[2, 2],
                                            n[k, 0], n[k, 1], n[k, 2])
        out[i] = g


@njit(cache=True)
def _grad_loop(kind, h, p, t, n, out):
    for i in range(p.shape[0]):
        gx = 0.0
        gy = 0.0
        gz = 0.0
        for k in range(t.shape[0]):
            c = t[k]
            v = triangle_integral(kind, h, p[i, 0], p[i, 1], p[i, 2], c[0, 0], c[0, 1], c[0, 2],
                                  c[1, 0], c[1, 1], c[1, 2], c[2, 0], c[2, 1], c[2, 2])
            gx += n[k, 0] * v
            gy += n[k, 1] * v
            gz += n[k, 2] * v
        out[i, 0] = gx
        out[i, 1] = gy
        out[i, 2] = gz


def gamma(kind, h, points, triangles, normals):
    """gamma_a = 1 - sum_T triangle_gamma_deficit for each point (N, 3), over all triangles (M, 3, 3) with unit
    normals (M, 3) pointing into the fluid. Points within ON_LINE_TOL h of a triangle get the limit from inside the
    fluid (approach along the normalised sum of the normals of the triangles through them): 1/2 on a plane, 1/4 on
    a convex right-angle edge, 1/8 at the inner corner of a box. kind: kernel id, name or Kernel. Returns (N,)."""
    return evaluate(_gamma_loop, kind, h, _arrays(points, triangles, normals))


def grad_gamma(kind, h, points, triangles, normals):
    """sum_T grad gamma_aT = sum_T n_T I_T (the gradient of gamma_a) for each point; same arguments as gamma.
    Returns (N, 3)."""
    return evaluate(_grad_loop, kind, h, _arrays(points, triangles, normals), columns=3)


def triangle_integrals(kind, h, points, triangles):
    """I_T = int_T w(|r_a - r|) dS for every (point, triangle) pair: (N, M)."""
    p, t, n = _arrays(points, triangles, None)
    out = np.empty((len(p), len(t)))
    _pair_loop(_kind(kind), float(h), p, t, n, 0, out)
    return out


def triangle_gamma_deficits(kind, h, points, triangles, normals):
    """D_T = sigma_T int_T Fbar(R) |d| / R^3 dS for every (point, triangle) pair: (N, M)."""
    p, t, n = _arrays(points, triangles, normals)
    out = np.empty((len(p), len(t)))
    _pair_loop(_kind(kind), float(h), p, t, n, 1, out)
    return out

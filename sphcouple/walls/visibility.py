"""Which walls a fluid particle must not see: the boundary elements and vertex particles that a wall separates from
it inside its kernel support (thin structures: the far face of a gate thinner than 2h).

The shadow formula of `gamma2d` (divergence theorem over every segment within 2h, sigma_s = -1 for a ray coming
back into the fluid through s) gives the kernel mass of ALL the fluid in the support disc B = B(r_a, 2h), on every
side of every wall in it. The kernel domain of particle a should be D_a, the fluid of B that r_a reaches without
crossing a wall or leaving B. Dropping every re-entry element instead ("what straight rays see") is wrong round
convex corners: from (0.5, 0.5) dx over a step (body x > 0, y < 0) the fluid below the corner is real, the
fluid-fluid sum counts it, and the rays reach it only through the body. Neither is what a test on the element
alone can decide (a particle is behind the step's left face and behind a thin plate's far face alike); the wall's
connectivity inside B does.

Rule (one predicate, `hidden`, used by every wall loop). Cut the wall inside B into arcs: maximal runs of
consecutive elements of a polyline joined at vertices strictly inside B. An arc both of whose ends leave B (its end
vertices lie on or outside the circle |r - r_a| = 2h; not an open polyline end inside B, not a closed loop inside B)
is a *cut*: a simple curve from circle to circle, it splits B in two, and no path of fluid inside B joins the two
parts. A target -- an element s, represented by its point q_s closest to r_a; a vertex particle v at q = r_v; or
any point q -- is hidden from a when some cut that does not hold it (s not in the arc; v not an end of one of its
elements) is crossed an odd number of times by the segment r_a -> q. Crossings are counted with a half-open
convention (an end exactly on the line r_a q counts on its positive side), so a segment through a vertex of the
arc counts one crossing if the arc passes through and two if it only touches: the parity is exact.

Why it is sound: s does not meet a cut that does not hold it, so s n B (connected) lies on one side of it and its
closest point decides for the whole element; D_a is bounded by whole visible elements, gamma_a = 1 - sum over
visible s of the shadow deficit is the kernel mass of a's side of every cut (Gbar = 0 on the circle), and
sum over visible s of n_s I_s its gradient. Thin plate, away from its ends: the near face's arc leaves B on both
sides, the far face is beyond it: hidden, with its vertices and anything beyond (a floor past the plate, which a
is IN FRONT of). Near the plate's end (the end cap inside B) the two faces and the cap are one arc: the far side
is joined to a round the end and stays visible, as the fluid-fluid sum sees it. Convex corner of a thick body:
the two faces meeting at the corner are one arc, nothing is hidden. A small body wholly inside B hides nothing.

Cost: a hidden target needs a to be behind some element within 2h (n_s . (r_a - e0) < 0): the segment r_a -> q
either first crosses an element from its back (a is behind it) or enters a body, which it leaves through an
element crossed from its back or ends on a wall approached from behind (a behind the target element, or behind an
element through a target vertex); every such element meets the segment, so lies within 2h. `passes.fluid_gamma`
flags those particles (`behind`, for an element with a non-zero shadow deficit) once per evaluation, and every
loop calls `hidden` only for flagged particles: in a tank, none.

Limits: separation by several polylines together (a gate touching the floor as a separate wall) is not seen;
fluid-fluid pairs are not filtered (a wall thinner than 2h - dx lets the fluid on its two sides interact:
`Scene.build` rejects such a set-up, see `passes.first_pair_through_walls`).

`vis`, the tuple every loop passes (`WallSystem.vis`, built by `WallSystem.prepare`): (flags, cell_of, seg_count,
seg_lo, seg_hi, seg_shift, e_start, e_order, ep0, ep1, e_prev, e_next, ev0, ev1, eshift, radius2): the particles'
flags and cells, the cell tables through which the elements near a particle are found (an element crossing the
segment r_a -> q lies within 2h + L/2 of r_a, the grid's reach), the elements' end points, their neighbours
through e0 / e1 (-1: open end), their vertex indices, their end shifts (periodic closure) and (2h)^2.
"""
from numba import njit

from ..cells import segment_range


@njit(cache=True, inline="always")
def behind(xa, ya, e0x, e0y, nx, ny):
    """n_s . (r_a - e0) < 0: a is behind the element's line. A particle behind some element within 2h is flagged
    (`passes.fluid_gamma`); nothing can be hidden from the others (module docstring)."""
    return (xa - e0x) * nx + (ya - e0y) * ny < 0.0


@njit(cache=True, inline="always")
def element_offset(xa, ya, e0x, e0y, e1x, e1y):
    """r_a - q_s: from the point of the segment e0-e1 closest to (xa, ya) to (xa, ya)."""
    tx = e1x - e0x
    ty = e1y - e0y
    t = ((xa - e0x) * tx + (ya - e0y) * ty) / (tx * tx + ty * ty)
    t = min(max(t, 0.0), 1.0)
    return xa - (e0x + t * tx), ya - (e0y + t * ty)


@njit(cache=True, inline="always")
def crosses(ax, ay, qx, qy, e0x, e0y, e1x, e1y):
    """Whether the segment a-q crosses the element e0-e1: its ends on opposite sides of the line a q (an end on
    the line counts as positive, the same for both elements through it) and a, q strictly on opposite sides of
    the element's line (a crossing at a or q is none)."""
    ux = qx - ax
    uy = qy - ay
    if (ux * (e0y - ay) - uy * (e0x - ax) >= 0.0) == (ux * (e1y - ay) - uy * (e1x - ax) >= 0.0):
        return False
    tx = e1x - e0x
    ty = e1y - e0y
    da = tx * (ay - e0y) - ty * (ax - e0x)
    dq = tx * (qy - e0y) - ty * (qx - e0x)
    return (da > 0.0 and dq < 0.0) or (da < 0.0 and dq > 0.0)


@njit(cache=True, inline="always")
def hidden(vis, a, ax, ay, rx, ry, s, v):
    """Whether a wall separates particle a (at (ax, ay), the frame of its cell's tables) from the target at
    r_a - (rx, ry): element s (and v = -1), vertex particle v (s = -1), or a point (both -1). (rx, ry) is the pair
    vector from the target to a in any frame (`element_offset` for an element). See the module docstring.

    Call it as ``flagged and hidden(...)``, flagged = vis[0][a] read outside the pair loop where there is one:
    only flagged particles can have hidden targets, and the tuple is then taken apart on their path alone (built
    or taken apart for every particle, a tuple of arrays cost ~15% of the fused rate loop: measured)."""
    # the tuple is unpacked here, in the caller's (possibly parallel) loop body: a parfor cannot pass it on whole
    return _separated(ax, ay, ax - rx, ay - ry, s, v, vis[1][a], *vis[2:])


@njit(cache=True, inline="always")
def element_hidden(vis, a, ax, ay, xa, ya, s):
    """`hidden` for element s, with (xa, ya) the image of a in the frame of the elements' stored coordinates (call
    it as ``flagged and element_hidden(...)`` too)."""
    ep0, ep1 = vis[8], vis[9]
    rx, ry = element_offset(xa, ya, ep0[s, 0], ep0[s, 1], ep1[s, 0], ep1[s, 1])
    return hidden(vis, a, ax, ay, rx, ry, s, -1)


@njit(cache=True)
def _separated(ax, ay, qx, qy, s_t, v_t, c, seg_count, seg_lo, seg_hi, seg_shift, e_start, e_order, ep0, ep1,
               e_prev, e_next, ev0, ev1, eshift, radius2):
    """Whether a cut (module docstring) not holding the target separates a from q: the arcs of the elements that
    the segment a-q crosses, found through cell c's tables (images: element + segment shift)."""
    for k in range(seg_count[c]):
        ox = seg_shift[c, k, 0]
        oy = seg_shift[c, k, 1]
        lo, hi = segment_range(e_start, seg_lo, seg_hi, c, k)
        for j in range(lo, hi):
            s = e_order[j]
            if s == s_t:
                continue
            if crosses(ax, ay, qx, qy, ep0[s, 0] + ox, ep0[s, 1] + oy, ep1[s, 0] + ox, ep1[s, 1] + oy):
                if _cut_separates(ax, ay, qx, qy, s, ox, oy, s_t, v_t, ep0, ep1, e_prev, e_next, ev0, ev1, eshift,
                                  radius2):
                    return True
    return False


@njit(cache=True)
def _cut_separates(ax, ay, qx, qy, s0, ox, oy, s_t, v_t, ep0, ep1, e_prev, e_next, ev0, ev1, eshift, radius2):
    """Whether the arc through element s0 (image offset (ox, oy)) is a cut of B(a, 2h) that does not hold the
    target and that the segment a-q crosses an odd number of times."""
    m = ep0.shape[0]
    s, sx, sy = s0, ox, oy
    for _ in range(m):  # back to the arc's first element
        inside = (ep0[s, 0] + sx - ax) ** 2 + (ep0[s, 1] + sy - ay) ** 2 < radius2
        p = e_prev[s]
        if p < 0 or not inside:
            if inside:
                return False  # an open end inside B: the fluid goes round it
            break
        sx -= eshift[p, 0]
        sy -= eshift[p, 1]
        s = p
        if s == s0:
            return False  # a closed loop inside B
    count = 0
    for _ in range(m):  # forward to its last element: holds the target? crossings
        if s == s_t or ev0[s] == v_t or ev1[s] == v_t:
            return False
        if crosses(ax, ay, qx, qy, ep0[s, 0] + sx, ep0[s, 1] + sy, ep1[s, 0] + sx, ep1[s, 1] + sy):
            count += 1
        inside = (ep1[s, 0] + sx - ax) ** 2 + (ep1[s, 1] + sy - ay) ** 2 < radius2
        n = e_next[s]
        if n < 0 or not inside:
            if inside:
                return False
            break
        sx += eshift[s, 0]
        sy += eshift[s, 1]
        s = n
    return count % 2 == 1

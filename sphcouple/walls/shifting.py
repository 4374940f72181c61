"""The walls' part of particle shifting (`rates.shifting_displacement`): boundary elements and vertex particles.

Fickian shifting moves a particle down the gradient of its kernel sum, dr_a = -C h^2 sum_b V_b grad w_ab (Lind et
al. 2012, J. Comput. Phys. 231:1499). Next to a wall the fluid-only sum is truncated: it points into the fluid with
about the magnitude of grad gamma_a, and the shift pushes the particle into the wall. With the walls the sum is the
residual that `sphcouple.packing` drives to zero,

    R_a = sum_b V_b grad w_ab - grad gamma_a     (b over fluid and vertex particles, grad gamma_a = sum_s I_as n_s),

zero on a lattice in equilibrium with its walls (away from them it is the fluid sum). It is also the direction of
the force of a uniform pressure p0, G^gamma_a{p0}/rho = (2 p0 / (rho gamma_a)) R_a, so the shift and the pressure
share their fixed point; a scene with walls therefore shifts by dr_a = -C h^2 R_a without the tensile term of
`effects.ParticleShifting`, whose fixed point differs wherever the neighbours are not symmetric (next to a wall
and in the rows behind): there the pressure and the shift push against each other every step, a pump of the mean
pressure (docs/walls.md). Near the wall R_a is restoring: -grad gamma_a grows as the wall comes closer while the
fluid part does not, so the shift does not carry a particle into a wall (no limiter is needed: in the lid-driven
box, the sloshing tank and the dam break, one that kept every shift from bringing a particle closer than dx/2 to
an element never acted).

The free-surface test counts the kernel mass the walls take: S_a = sum_b V_b w_ab + (1 - gamma_a), b over fluid
and vertex particles, is about 1 at a wall and falls only where a free surface cuts the support.

`walls` is the tuple `FluidSystem._shifting_walls` builds: (gamma, v_start, v_order, vpos, vV, enorm, p_start,
p_end, p_elem, p_shift, p_integral) (the element pairs of `pair_table`) followed by the `visibility` tuple (flat,
as in `passes.wall_rates`).
"""
from numba import njit

from ..cells import segment_range, shifted
from .passes import add_grad_gamma, add_vertex_sums


@njit(cache=True, inline="always")
def wall_shift_sums(a, c, pos, seg_count, seg_lo, seg_hi, seg_shift, kind, inv_h, w_norm, grad_norm, radius2,
                    walls):
    """(S, m_x, m_y, m_z) the walls add to particle a's shifting sums: S = sum_v V_v w_av + (1 - gamma_a) and
    m = sum_v V_v grad_a w_av - grad gamma_a (vertex particles v, elements s; those hidden from a left out;
    grad_norm and I_as without the lattice factor, as the fluid sum of the shift)."""
    gamma, v_start, v_order, vpos, vV, enorm, p_start, p_end, p_elem, p_shift, p_integral = walls[:11]
    flagged = walls[11][a] != 0
    S = 1.0 - gamma[a]
    mx = 0.0
    my = 0.0
    mz = 0.0
    for k in range(seg_count[c]):
        xa, ya, za = shifted(pos, a, seg_shift, c, k, -1.0)
        lo, hi = segment_range(v_start, seg_lo, seg_hi, c, k)
        S, mx, my, mz = add_vertex_sums(a, xa, ya, za, lo, hi, pos, v_order, vpos, vV, kind, inv_h, w_norm, grad_norm,
                                        radius2, flagged, walls[11:], S, mx, my, mz)
    mx, my, mz = add_grad_gamma(a, c, pos, seg_shift, p_start, p_end, p_elem, p_shift, p_integral, enorm, -1.0,
                                flagged, walls[11:], mx, my, mz)
    return S, mx, my, mz

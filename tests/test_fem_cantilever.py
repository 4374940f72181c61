"""A vertical circular pile clamped at its base: the beam theory of `fem.cantilever` (Euler-Bernoulli frequency and
tip deflection, Timoshenko's shear term), then the 3-D Hex2 pile (`fem.mesh.cylinder`, clamped on "bottom") against
it: the first bending pair of natural frequencies and the tip deflection under a uniform lateral load on "side"."""
import functools
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from fem.cantilever import (first_frequency, shear_coefficient, static_tip_deflection,  # noqa: E402
                            young_for_frequency)
from fem.material import LinearElastic  # noqa: E402
from fem.mesh import cylinder  # noqa: E402
from fem.modal import natural_frequencies  # noqa: E402
from fem.static import solve_static  # noqa: E402
from fem.structure import Structure  # noqa: E402

R, L, E, RHO, NU = 0.05, 1.0, 1e8, 2000.0, 0.3      # slender pile, L / D = 10
EI = E * np.pi * R ** 4 / 4.0
Q = 10.0                                             # lateral load per unit length (N/m) along x


# --- the formulas ---------------------------------------------------------------------------------------------
def test_constant_load_gives_q_l4_over_8_ei_and_the_shear_term():
    assert abs(static_tip_deflection(E, R, L, Q) / (Q * L ** 4 / (8.0 * EI)) - 1.0) < 1e-10
    assert abs(static_tip_deflection(E, R, L, lambda s: Q) / (Q * L ** 4 / (8.0 * EI)) - 1.0) < 1e-10
    kGA = shear_coefficient(NU) * E / (2.0 * (1.0 + NU)) * np.pi * R ** 2
    timoshenko = Q * L ** 4 / (8.0 * EI) + Q * L ** 2 / (2.0 * kGA)
    assert abs(static_tip_deflection(E, R, L, Q, nu=NU) / timoshenko - 1.0) < 1e-10
    assert np.isclose(shear_coefficient(0.3), 7.8 / 8.8, rtol=1e-15)


def test_varying_loads_give_the_handbook_tip_deflections():
    """Load rising linearly to q at the tip: 11 q L^4 / (120 E I); uniform q on 0 <= z <= a only (a pile in water of
    depth a): q a^3 (4 L - a) / (24 E I) (e.g. Roark's Formulas, table 8.1)."""
    assert abs(static_tip_deflection(E, R, L, lambda s: Q * s / L) / (11.0 * Q * L ** 4 / (120.0 * EI)) - 1) < 1e-10
    a = 0.6
    w = static_tip_deflection(E, R, L, lambda s: Q * (s < a))
    assert abs(w / (Q * a ** 3 * (4.0 * L - a) / (24.0 * EI)) - 1.0) < 1e-10


def test_young_for_frequency_inverts_first_frequency():
    for added in (0.0, 12.5):
        f1 = first_frequency(E, RHO, R, L, added_mass_per_length=added)
        assert abs(young_for_frequency(f1, RHO, R, L, added_mass_per_length=added) / E - 1.0) < 1e-12
    m = RHO * np.pi * R ** 2
    assert np.isclose(first_frequency(E, RHO, R, L, 12.5), first_frequency(E, RHO, R, L) * np.sqrt(m / (m + 12.5)),
                      rtol=1e-14)


@pytest.mark.parametrize("call, match", [
    (lambda: first_frequency(-1.0, RHO, R, L), "E must"),
    (lambda: first_frequency(E, 0.0, R, L), "rho must"),
    (lambda: first_frequency(E, RHO, R, float("nan")), "length must"),
    (lambda: first_frequency(E, RHO, R, L, added_mass_per_length=-1.0), "added_mass_per_length"),
    (lambda: young_for_frequency(0.0, RHO, R, L), "f1 must"),
    (lambda: static_tip_deflection(E, "0.05", L, Q), "radius must"),
    (lambda: static_tip_deflection(E, R, L, Q, nu=0.5), "Poisson"),
])
def test_bad_input_is_a_clear_value_error(call, match):
    with pytest.raises(ValueError, match=match):
        call()


# --- the fem pile ---------------------------------------------------------------------------------------------
@functools.lru_cache(maxsize=None)
def pile():
    """The Hex2 pile, 2 x 2 x 2 n_radial^2 = 16 hexahedra per layer, 8 layers (about 12 s to assemble, shared: the
    static test leaves its solution in u and its load in f_facets, the modal test reads only K and M)."""
    return Structure(cylinder(R, L, 2, 8), LinearElastic.from_young(rho=RHO, E=E, nu=NU), order=2, clamps="bottom")


def lateral_facet_forces(wetted, q, length):
    """Forces per facet (n_facets, 3) of a traction along x uniform on the lateral surface, q per unit length of the
    pile: each facet takes q L times its share of the surface (the side facets are flat rectangles: the area is half
    the norm of the cross product of the diagonals; corners cyclic)."""
    c = wetted.structure.mesh.p[:, wetted.corners].transpose(1, 2, 0)        # (n_facets, 4, 3)
    area = 0.5 * np.linalg.norm(np.cross(c[:, 2] - c[:, 0], c[:, 3] - c[:, 1]), axis=1)
    F = np.zeros((wetted.n_facets, 3))
    F[:, 0] = q * length * area / area.sum()
    return F


def test_pile_first_bending_pair_matches_euler_bernoulli():
    """The x and y bending modes are a degenerate pair; measured f1 / f_EB - 1 = -0.87 % (n_radial 2, n_height 8,
    Q2). The 16-gon cross-section alone gives -1.3 % (sqrt of I / A against the circle's), shear and rotary inertia
    lower it a little more; the coarse mesh along z stiffens it (n_height 16: -1.26 %, 32: -1.39 %; n_radial 3,
    n_height 16: -0.55 %). Tolerance 2 %."""
    f, _ = natural_frequencies(pile(), 2)
    f_eb = first_frequency(E, RHO, R, L)
    print(f"f = {f[0]:.6f}, {f[1]:.6f} Hz, Euler-Bernoulli {f_eb:.6f} Hz, rel {f[0] / f_eb - 1:+.2e}")
    assert abs(f[1] / f[0] - 1.0) < 1e-6
    assert np.all(np.abs(f / f_eb - 1.0) < 0.02)


def test_pile_tip_deflection_under_uniform_lateral_load_matches_euler_bernoulli():
    """Uniform traction along x on "side", q = 10 N/m, solved by `solve_static`: measured w_tip / (q L^4 / 8 E I) - 1
    = +4.1 % (+3.3 % against Timoshenko's beam, shear +0.73 %). The 16-gon cross-section has 5.1 % less I than the
    circle (+5.4 % deflection); the coarse mesh along z stiffens it (n_height 16: +4.9 %, 32: +5.2 %; n_radial 3,
    n_height 16: +1.9 %; n_radial 4, n_height 16: +0.87 %). Tolerance 6 %, and the fem pile must deflect more."""
    s = pile()
    w = s.wetted("side")
    w.apply_facet_forces(lateral_facet_forces(w, Q, L))
    assert np.isclose(s.external_force().sum(), Q * L, rtol=1e-12)      # Hex2 dofs: only x takes load
    info = solve_static(s)
    tip = s.displacement_at([[0.0, 0.0, L]])[0]
    w_eb, w_t = static_tip_deflection(E, R, L, Q), static_tip_deflection(E, R, L, Q, nu=NU)
    print(f"tip u = {tip}, Euler-Bernoulli {w_eb:.6e} (rel {tip[0] / w_eb - 1:+.2e}), "
          f"Timoshenko {w_t:.6e} (rel {tip[0] / w_t - 1:+.2e})")
    assert info["residual"] < 1e-8                                   # one LU solve (measured 7e-10)
    assert 0.0 < tip[0] / w_eb - 1.0 < 0.06
    assert np.all(np.abs(tip[1:]) < 1e-9 * tip[0])


def test_first_mode_and_its_modal_fraction():
    """The first mode satisfies the clamped-free conditions (phi and its slope 0 at the clamp, its curvature 0
    at the tip, by finite differences) and phi(L) = 2; the modal fraction is 1 for the whole length, rises with
    depth, and is below 0.1 for the lower half (the tip carries the mode)."""
    from fem.cantilever import first_mode, modal_fraction
    L, e = 2.0, 1e-4
    phi = lambda z: float(first_mode(z, L))  # noqa: E731
    assert abs(phi(0.0)) < 1e-12 and abs(phi(e) - phi(0.0)) / e < 1e-3
    assert phi(L) == pytest.approx(2.0, rel=1e-9)
    curvature = (phi(L) - 2 * phi(L - e) + phi(L - 2 * e)) / e ** 2
    assert abs(curvature) < 1e-3 * (1.875 / L) ** 2 * 2
    assert modal_fraction(L, L) == 1.0 and modal_fraction(3 * L, L) == 1.0
    f = [modal_fraction(d, L) for d in (0.25 * L, 0.5 * L, 0.75 * L)]
    assert 0 < f[0] < f[1] < f[2] < 1 and f[1] < 0.1


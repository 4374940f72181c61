"""Beam theory of a uniform circular cantilever (a pile clamped at z = 0, free at z = L): the reference values
for the 3-D ``fem.mesh.cylinder`` pile.

Solid circle of radius r: A = pi r^2, I = pi r^4 / 4. Euler-Bernoulli: the first bending frequency (Blevins 1979,
Formulas for Natural Frequency and Mode Shape, table 8-1) and the static tip deflection (the unit-load method, e.g.
Gere & Timoshenko, Mechanics of Materials), the latter optionally with the shear term of Timoshenko's beam, shear
coefficient kappa = 6 (1 + nu) / (7 + 6 nu) for the solid circle (Cowper 1966, J. Appl. Mech. 33:335).
"""
import numbers

import numpy as np
from scipy.integrate import quad

__all__ = ["BETA1_L", "first_frequency", "young_for_frequency", "static_tip_deflection", "shear_coefficient",
           "first_mode", "modal_fraction"]

BETA1_L = 1.875104068711961   # the first root of cos(x) cosh(x) = -1 (clamped-free beam)


def _positive(**values):
    for name, v in values.items():
        if isinstance(v, bool) or not isinstance(v, numbers.Real) or not (v > 0 and np.isfinite(v)):
            raise ValueError(f"{name} must be a finite number > 0, got {v!r}")


def _mass_per_length(rho, radius, added_mass_per_length):
    if isinstance(added_mass_per_length, bool) or not isinstance(added_mass_per_length, numbers.Real) \
            or not (added_mass_per_length >= 0 and np.isfinite(added_mass_per_length)):
        raise ValueError(f"added_mass_per_length must be a finite number >= 0, got {added_mass_per_length!r}")
    return rho * np.pi * radius ** 2 + added_mass_per_length


def first_frequency(E, rho, radius, length, added_mass_per_length=0.0):
    """f1 = (beta1 L)^2 / (2 pi L^2) sqrt(E I / m) (Hz), beta1 L = 1.8751, I = pi r^4 / 4, m = rho pi r^2 + m_a
    (Euler-Bernoulli; Blevins 1979, table 8-1). The added mass per length m_a (e.g. of the surrounding water) is
    taken uniform along the whole length."""
    _positive(E=E, rho=rho, radius=radius, length=length)
    m = _mass_per_length(rho, radius, added_mass_per_length)
    return BETA1_L ** 2 / (2.0 * np.pi * length ** 2) * np.sqrt(E * np.pi * radius ** 4 / 4.0 / m)


def young_for_frequency(f1, rho, radius, length, added_mass_per_length=0.0):
    """The inverse of ``first_frequency``: E = m / I (2 pi f1 L^2 / (beta1 L)^2)^2 for the first frequency f1."""
    _positive(f1=f1, rho=rho, radius=radius, length=length)
    m = _mass_per_length(rho, radius, added_mass_per_length)
    return m / (np.pi * radius ** 4 / 4.0) * (2.0 * np.pi * f1 * length ** 2 / BETA1_L ** 2) ** 2


def shear_coefficient(nu):
    """Timoshenko's shear coefficient of a solid circle, kappa = 6 (1 + nu) / (7 + 6 nu) (Cowper 1966)."""
    if isinstance(nu, bool) or not isinstance(nu, numbers.Real) or not -1.0 < nu < 0.5:
        raise ValueError(f"Poisson ratio nu must lie in (-1, 0.5), got {nu!r}")
    return 6.0 * (1.0 + nu) / (7.0 + 6.0 * nu)


def static_tip_deflection(E, radius, length, load_per_length, nu=None):
    """Tip deflection under a lateral load q(z) per unit length, 0 <= z <= L (a callable or a constant), by the
    unit-load method (virtual work with a unit tip load): bending, Euler-Bernoulli,

        w_b = int_0^L q(s) s^2 (3 L - s) / (6 E I) ds     (= q L^4 / (8 E I) for a constant q);

    with ``nu`` given, plus Timoshenko's shear term w_s = int_0^L q(s) s ds / (kappa G A), G = E / (2 (1 + nu)),
    kappa = ``shear_coefficient(nu)`` (= q L^2 / (2 kappa G A) for a constant q). Integrated by scipy's quad."""
    _positive(E=E, radius=radius, length=length)
    q = load_per_length if callable(load_per_length) else (lambda s, c=float(load_per_length): c)
    EI = E * np.pi * radius ** 4 / 4.0
    w = quad(lambda s: q(s) * s ** 2 * (3.0 * length - s), 0.0, length, epsabs=0.0, epsrel=1e-13)[0] / (6.0 * EI)
    if nu is not None:
        kGA = shear_coefficient(nu) * E / (2.0 * (1.0 + nu)) * np.pi * radius ** 2
        w += quad(lambda s: q(s) * s, 0.0, length, epsabs=0.0, epsrel=1e-13)[0] / kGA
    return w


def first_mode(z, length):
    """The first clamped-free mode shape phi(z) = cosh bz - cos bz - s (sinh bz - sin bz), b = beta1 / L,
    s = (cosh bL + cos bL) / (sinh bL + sin bL) (Blevins 1979, table 8-1), for z in [0, L]; phi(L) = 2."""
    _positive(length=length)
    b = BETA1_L / length
    sig = (np.cosh(BETA1_L) + np.cos(BETA1_L)) / (np.sinh(BETA1_L) + np.sin(BETA1_L))
    bz = b * np.asarray(z, dtype=float)
    return np.cosh(bz) - np.cos(bz) - sig * (np.sinh(bz) - np.sin(bz))


def modal_fraction(depth, length):
    """int_0^depth phi^2 dz / int_0^L phi^2 dz for the first mode: the share of the modal mass below `depth`, so
    that an added mass m_a per length on 0 <= z <= depth acts on the first mode as m_a times this fraction spread
    uniformly (Rayleigh's quotient with the dry mode shape: f1_wet = f1 / sqrt(1 + fraction m_a / m))."""
    _positive(depth=depth, length=length)
    if depth >= length:
        return 1.0
    f = lambda z: first_mode(z, length) ** 2  # noqa: E731
    return quad(f, 0.0, depth)[0] / quad(f, 0.0, length)[0]


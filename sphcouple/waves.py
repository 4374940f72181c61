"""Water waves for wavemakers: the linear dispersion relation, the paddles' first-order transfer functions, the
piston's second-order correction, and a ramped paddle signal.

    k = wavenumber(period, depth)                        # omega^2 = g k tanh(k d)
    S = height / piston_height_per_stroke(k * depth)     # the piston stroke (peak to peak) for a wave height
    stroke = paddle_signal(S, period, ramp=2 * period)   # t -> (X(t), X'(t)) for walls.wavemaker.Piston
    b = piston_second_order_amplitude(height, k, depth)  # the second harmonic that suppresses the free one
    stroke = paddle_signal(S, period, ramp=2 * period, second_harmonic=b)

Transfer functions (Biesel 1951; Dean & Dalrymple 1991, "Water Wave Mechanics for Engineers and Scientists",
section 6.3): the height H of the progressive wave far from a paddle of stroke S (peak to peak at the mean water
level) in depth d, with kd = k d,

    piston:             H / S = 2 (cosh 2kd - 1) / (sinh 2kd + 2kd)
    flap (bed hinge):   H / S = 4 sinh kd / kd (kd sinh kd - cosh kd + 1) / (sinh 2kd + 2kd)

Shallow water (kd -> 0): H/S -> kd (piston), kd / 2 (flap); deep water: 2 (piston), 2 (1 - 1/kd) (flap).

A paddle moving at one frequency also makes, at second order, a free wave at 2 omega travelling at its own speed
beside the Stokes wave's bound harmonic; the wave's shape then changes along the flume. Madsen (1971, "On the
generation of long waves", J. Geophys. Res. 76) suppresses it for a piston with a second paddle harmonic,

    X(t) = (S/2) sin(omega t) + b sin(2 omega t),   b = H^2 / (32 d) (3 cosh kd / sinh^3 kd - 2 / m1),   m1 = H/S,

valid where second-order Stokes theory holds, the Ursell number U = H L^2 / d^3 below 8 pi^2 / 3 (about 26).
"""
import math

G = 9.81

URSELL_LIMIT = 8.0 * math.pi**2 / 3.0

__all__ = ["wavenumber", "piston_height_per_stroke", "flap_height_per_stroke", "piston_second_order_amplitude",
           "ursell_number", "URSELL_LIMIT", "paddle_signal", "piston_wave", "group_velocity"]


def wavenumber(period, depth, g=G):
    """k (1/m) of the linear wave of `period` (s) in `depth` (m): the root of omega^2 = g k tanh(k d), omega =
    2 pi / period, by Newton's method in x = k d from Fenton & McKee's (1990, Coastal Eng. 14:499) explicit
    approximation, to round-off."""
    if not (math.isfinite(period) and period > 0 and math.isfinite(depth) and depth > 0 and g > 0):
        raise ValueError(f"wavenumber needs a positive period, depth and g, got {period!r}, {depth!r}, {g!r}")
    y = (2.0 * math.pi / period) ** 2 * depth / g                    # x tanh x = y
    x = y / math.tanh(y ** 0.75) ** (2.0 / 3.0)
    for _ in range(50):
        t = math.tanh(x)
        step = (x * t - y) / (t + x * (1.0 - t * t))
        x -= step
        if abs(step) <= 4.0 * 2.0 ** -52 * x:
            break
    return x / depth


def piston_height_per_stroke(kd):
    """H / S of a piston wavemaker at relative depth kd (module docstring)."""
    _check_kd(kd)
    return 2.0 * (math.cosh(2.0 * kd) - 1.0) / (math.sinh(2.0 * kd) + 2.0 * kd)


def piston_wave(depth, period, height):
    """(k, L, omega, S) of the target wave of a piston flume: the wavenumber (`wavenumber`), the wavelength, the
    frequency and the piston stroke for the height (`piston_height_per_stroke`)."""
    k = wavenumber(period, depth)
    return k, 2.0 * math.pi / k, 2.0 * math.pi / period, height / piston_height_per_stroke(k * depth)


def group_velocity(k, depth, period):
    """c_g = (L / 2T) (1 + 2kd / sinh 2kd) (m/s) of the linear wave of wavenumber k and `period` in `depth`: the
    speed a wave front travels (Dean & Dalrymple 1991, section 4.6)."""
    kd = k * depth
    return 0.5 * (2.0 * math.pi / k) / period * (1.0 + 2.0 * kd / math.sinh(2.0 * kd))


def flap_height_per_stroke(kd):
    """H / S of a flap wavemaker hinged at the bed, S its stroke at the mean water level (module docstring)."""
    _check_kd(kd)
    return (4.0 * math.sinh(kd) / kd * (kd * math.sinh(kd) - math.cosh(kd) + 1.0)
            / (math.sinh(2.0 * kd) + 2.0 * kd))


def piston_second_order_amplitude(height, k, depth):
    """b (m): the amplitude of the piston's second harmonic that suppresses the free second-order wave of a wave of
    `height` and wavenumber `k` in `depth` (Madsen 1971; module docstring). Positive in shallow water, negative in
    deep."""
    if not (math.isfinite(height) and height > 0 and math.isfinite(depth) and depth > 0):
        raise ValueError(f"piston_second_order_amplitude needs a positive height and depth, got {height!r}, {depth!r}")
    kd = k * depth
    _check_kd(kd)
    return height**2 / (32.0 * depth) * (3.0 * math.cosh(kd) / math.sinh(kd) ** 3
                                         - 2.0 / piston_height_per_stroke(kd))


def ursell_number(height, wavelength, depth):
    """U = H L^2 / d^3: the wave's nonlinearity against its dispersion; second-order Stokes theory (and the
    second-order paddle) holds for U < URSELL_LIMIT = 8 pi^2 / 3."""
    return height * wavelength**2 / depth**3


def paddle_signal(stroke, period, ramp=0.0, second_harmonic=0.0):
    """t -> (X, dX/dt): the paddle displacement X(t) = (stroke / 2) r(t) sin(omega t) + b r(t)^2 sin(2 omega t),
    omega = 2 pi / period, b = `second_harmonic` (`piston_second_order_amplitude`), with the ramp
    r(t) = (1 - cos(pi t / ramp)) / 2 for t < ramp and 1 after (r and r' continuous; no ramp if 0). The second
    harmonic, quadratic in the first, is ramped by r^2."""
    if not (math.isfinite(stroke) and math.isfinite(period) and period > 0 and math.isfinite(ramp) and ramp >= 0
            and math.isfinite(second_harmonic)):
        raise ValueError(f"paddle_signal needs a finite stroke and second harmonic, a positive period and a "
                         f"ramp >= 0, got {stroke!r}, {second_harmonic!r}, {period!r}, {ramp!r}")
    a, b, omega = 0.5 * stroke, second_harmonic, 2.0 * math.pi / period

    def signal(t):
        if t < ramp:
            r = 0.5 * (1.0 - math.cos(math.pi * t / ramp))
            dr = 0.5 * math.pi / ramp * math.sin(math.pi * t / ramp)
        else:
            r, dr = 1.0, 0.0
        s, c = math.sin(omega * t), math.cos(omega * t)
        s2, c2 = 2.0 * s * c, c * c - s * s
        return (a * r * s + b * r * r * s2,
                a * (dr * s + r * omega * c) + b * r * (2.0 * dr * s2 + 2.0 * omega * r * c2))
    return signal


def _check_kd(kd):
    if not (math.isfinite(kd) and kd > 0):
        raise ValueError(f"the relative depth kd must be positive, got {kd!r}")

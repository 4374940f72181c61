"""Linear (Airy) water waves: the dispersion relation, the wavemakers' first-order transfer functions and a ramped
paddle signal.

    k = wavenumber(period, depth)                        # omega^2 = g k tanh(k d)
    S = height / piston_height_per_stroke(k * depth)     # the piston stroke (peak to peak) for a wave height
    stroke = paddle_signal(S, period, ramp=2 * period)   # t -> (X(t), X'(t)) for walls.wavemaker.Piston

Transfer functions (Biesel 1951; Dean & Dalrymple 1991, "Water Wave Mechanics for Engineers and Scientists",
section 6.3): the height H of the progressive wave far from a paddle of stroke S (peak to peak at the mean water
level) in depth d, with kd = k d,

    piston:             H / S = 2 (cosh 2kd - 1) / (sinh 2kd + 2kd)
    flap (bed hinge):   H / S = 4 sinh kd / kd (kd sinh kd - cosh kd + 1) / (sinh 2kd + 2kd)

Shallow water (kd -> 0): H/S -> kd (piston), kd / 2 (flap); deep water: 2 (piston), 2 (1 - 1/kd) (flap).
"""
import math

G = 9.81

__all__ = ["wavenumber", "piston_height_per_stroke", "flap_height_per_stroke", "paddle_signal"]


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


def flap_height_per_stroke(kd):
    """H / S of a flap wavemaker hinged at the bed, S its stroke at the mean water level (module docstring)."""
    _check_kd(kd)
    return (4.0 * math.sinh(kd) / kd * (kd * math.sinh(kd) - math.cosh(kd) + 1.0)
            / (math.sinh(2.0 * kd) + 2.0 * kd))


def paddle_signal(stroke, period, ramp=0.0):
    """t -> (X, dX/dt): the paddle displacement X(t) = (stroke / 2) r(t) sin(omega t), omega = 2 pi / period, with
    the ramp r(t) = (1 - cos(pi t / ramp)) / 2 for t < ramp and 1 after (r and r' continuous; no ramp if 0)."""
    if not (math.isfinite(stroke) and math.isfinite(period) and period > 0 and math.isfinite(ramp) and ramp >= 0):
        raise ValueError(f"paddle_signal needs a finite stroke, a positive period and a ramp >= 0, got {stroke!r}, "
                         f"{period!r}, {ramp!r}")
    a, omega = 0.5 * stroke, 2.0 * math.pi / period

    def signal(t):
        if t < ramp:
            r = 0.5 * (1.0 - math.cos(math.pi * t / ramp))
            dr = 0.5 * math.pi / ramp * math.sin(math.pi * t / ramp)
        else:
            r, dr = 1.0, 0.0
        s, c = math.sin(omega * t), math.cos(omega * t)
        return a * r * s, a * (dr * s + r * omega * c)
    return signal


def _check_kd(kd):
    if not (math.isfinite(kd) and kd > 0):
        raise ValueError(f"the relative depth kd must be positive, got {kd!r}")

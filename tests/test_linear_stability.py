"""sphcouple.linear_stability: the Jacobian's spectrum of a state at rest.

- Periodic box at uniform pressure, no dissipation: the hexagonal lattice is neutrally stable (every eigenvalue on
  the imaginary axis, to the finite differences' error) and carries the acoustic modes of the box at
  omega = c k; the square lattice at h/dx 1.3 is a saddle (a real positive eigenvalue, the rearrangement that
  tests/test_packing.py sees in time).
- The tank at rest (slow): with delta-SPH and its vertex-particle terms no mode grows at 20 rows; without
  delta-SPH the wall pressure's feedback makes acoustic modes grow (docs/walls.md).
- 3-D (slow, in time): the cubic and close-packed lattices at h/dx 1.3 rearrange under pressure; the cubic one
  at h/dx 2 does not.
"""
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from sphcouple import Box, Scene
from sphcouple.linear_stability import growth_rates, jacobian

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "cases"))
import hydrostatic  # noqa: E402

L, P0 = 0.25, 4905.0


def _box(lattice):
    scene = Scene(2, 0.025, rho0=1000.0, u_max=math.sqrt(P0 / 1000.0), periodic=Box((0, 0), (L, L)))
    scene.add_fluid(Box((0, 0), (L, L)), pressure=lambda x: np.full(len(x), P0), lattice=lattice)
    return scene.build()


def test_hexagonal_box_is_neutral_and_carries_sound():
    sim = _box("hexagonal")
    before = sim.fluid.pos.copy()
    lam = np.linalg.eigvals(jacobian(sim))
    assert np.array_equal(sim.fluid.pos, before)  # the state is put back
    top = np.abs(lam.imag).max()
    print(f"max Re {lam.real.max():.2e} 1/s against max |Im| {top:.1f} rad/s")
    assert lam.real.max() < 1e-5 * top
    target = sim.fluid.eos.c0 * 2.0 * math.pi / L  # the box's fundamental, in x and in y, both signs
    near = lam[np.abs(np.abs(lam.imag) / target - 1.0) < 0.03]
    print(f"modes within 3% of c0 2 pi / L = {target:.1f}: {np.sort(np.abs(near.imag))}")
    assert len(near) >= 8


def test_square_lattice_is_a_saddle():
    lam = growth_rates(_box("square"), count=1)
    print(f"largest growth rate {lam[0]:.3f}")
    assert lam[0].real > 1.0 and abs(lam[0].imag) < 1e-6 * lam[0].real


def test_refuses_what_it_cannot_linearise():
    sim = _box("hexagonal")
    sim.coupling = object()
    with pytest.raises(ValueError, match="coupling"):
        jacobian(sim)


@pytest.mark.slow
@pytest.mark.parametrize("delta, grows", [(0.1, False), (0.0, True)])
def test_tank_at_rest(delta, grows):
    """20 rows, the case's default set-up (measured 2026-12: largest Re 0.004 with delta 0.1, 2.3 1/s without)."""
    scene, _ = hydrostatic.build(dx=0.025, delta=delta)
    lam = growth_rates(scene.build(), count=4)
    print(f"delta {delta}: largest growth rates {lam}")
    assert (lam[0].real > 0.1) == grows


def _box_3d(lattice, h_over_dx, dx=0.025):
    """A periodic 3-D box at uniform pressure P0 holding whole lattice cells and at least 2.5 kernel supports along
    each axis (cubic: spacing dx; close-packed: `Box.lattice` 'hexagonal', a0 = 2^(1/6) dx, rows at a0 sqrt(3)/2,
    layers at a0 sqrt(2/3), even counts), every particle moved by a random 1e-4 dx."""
    need = 5.0 * 2.0 * h_over_dx * dx * 1.001
    if lattice == "square":
        L = (math.ceil(need / dx) * dx,) * 3
    else:
        a0 = 2.0 ** (1.0 / 6.0) * dx
        spacings = (a0, a0 * math.sqrt(3.0) / 2.0, a0 * math.sqrt(2.0 / 3.0))
        counts = [math.ceil(need / a) for a in spacings]
        counts = [counts[0]] + [k + k % 2 for k in counts[1:]]
        L = tuple(k * a for k, a in zip(counts, spacings))
    scene = Scene(3, dx, h_over_dx=h_over_dx, rho0=1000.0, u_max=math.sqrt(P0 / 1000.0),
                  periodic=Box((0, 0, 0), L))
    scene.add_fluid(Box((0, 0, 0), L), pressure=lambda x: np.full(len(x), P0), lattice=lattice)
    sim = scene.build()
    sim.fluid.pos[:, :3] += 1e-4 * dx * np.random.default_rng(0).standard_normal((sim.fluid.n, 3))
    sim.fluid.pending_evaluation = True
    return sim


@pytest.mark.slow
@pytest.mark.parametrize("lattice, h_over_dx, grows", [("square", 1.3, True), ("hexagonal", 1.3, True),
                                                       ("square", 2.0, False)])
def test_3d_lattices_under_pressure(lattice, h_over_dx, grows):
    """In 3-D (Wendland C2, no dissipation) both the cubic and the close-packed lattice rearrange under a uniform
    pressure at h/dx 1.3: the largest speed that a 1e-4 dx jitter starts grows from t = 0.15 s to 0.6 s x19
    close-packed (3.5e-4 to 6.8e-3 m/s) and x131 cubic (1.9e-3 to 0.25 m/s, saturated; measured 2026-12-17;
    Jacobian of a smaller box: largest growth rates 29.9 1/s cubic, 13.8 1/s close-packed). The cubic lattice at
    h/dx 1.5 and 1.7 grows too, later; at h/dx 2 it stays at its acoustic level (x0.9; 1.6e-4 to 1.9e-4 m/s to
    t = 1.2 s). This is why a 3-D tank at rest at h/dx 1.3 is not still (docs/walls.md). 15-100 s each on one
    thread."""
    sim = _box_3d(lattice, h_over_dx)
    speeds = {}
    for t in (0.15, 0.6):
        sim.run(t)
        speeds[t] = float(np.linalg.norm(sim.velocities, axis=1).max())
    ratio = speeds[0.6] / speeds[0.15]
    print(f"{lattice} h/dx {h_over_dx}: max speed {speeds[0.15]:.2e} -> {speeds[0.6]:.2e} m/s (x{ratio:.1f})")
    assert (ratio > 10.0) if grows else (ratio < 2.0)

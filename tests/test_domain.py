"""The scene's domain (`Scene(domain=Box)`, `domain.Domain`): particles that leave it are removed after their
step, logged with the time and place they went, counted in the mass balance and summary.json, and carried
through checkpoints; bad domains are refused at build time."""
import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "cases"))
import hydrostatic  # noqa: E402
from sphcouple import Box, Scene  # noqa: E402
from sphcouple.checkpoint import read_checkpoint, write_checkpoint  # noqa: E402
from sphcouple.guards import blow_up_reason  # noqa: E402
from sphcouple.probes import MassBalance  # noqa: E402

DX, U, X_OUT = 0.05, 1.0, 1.3


def _translating_block():
    """A 20 x 10 block at rest pressure (p = 0, rho = rho0) moving at U along x: with no pressure difference and
    no viscosity every particle translates exactly, so column i (x = (i + 1/2) dx) leaves x < X_OUT at
    t_i = X_OUT - (i + 1/2) dx."""
    scene = Scene(2, DX, rho0=1.0, u_max=U, domain=Box((-1.0, -1.0), (X_OUT, math.inf)),
                  probes=[MassBalance()])
    scene.add_fluid(Box((0.0, 0.0), (1.0, 0.5)), velocity=(U, 0.0))
    return scene


def test_particles_leaving_the_domain_are_removed_when_they_cross():
    sim = _translating_block().build()
    n0, m = sim.fluid.n, float(sim.fluid.mass[0])
    sim.run(0.5)
    crossed = [i for i in range(20) if X_OUT - (i + 0.5) * DX < 0.5]  # columns 16..19
    assert sim.fluid.n == n0 - 10 * len(crossed)
    t, ids, x = sim.domain.removed_at()
    assert ids.size == 10 * len(crossed) == sim.counts()["particles_removed"]
    column = np.round((x[:, 0] - t * U) / DX - 0.5).astype(int)  # the column each came from
    assert sorted(set(column)) == crossed
    t_cross = X_OUT - (column + 0.5) * DX
    dt = (sim.t - sim.last_dt) / (sim.steps - 1)  # the steps are equal but the last (shortened to land on 0.5)
    assert np.all(t >= t_cross - 1e-12) and np.all(t - t_cross <= dt * 1.0001)
    assert np.all(x[:, 0] >= X_OUT)
    row = sim.sample_probes()
    assert row["mass_left"] == pytest.approx(ids.size * m, rel=1e-12)
    assert abs(row["mass_balance_error"]) < 1e-12


def test_removal_log_survives_a_checkpoint(tmp_path):
    a = _translating_block().build()
    a.run(0.3)  # nothing has left yet: the log is empty
    write_checkpoint(a, tmp_path / "empty.h5")
    a.run(0.4)
    write_checkpoint(a, tmp_path / "some.h5")
    a.run(0.5)
    for name, removed in (("empty.h5", 0), ("some.h5", 20)):
        b = _translating_block().build()
        read_checkpoint(b, tmp_path / name)
        assert b.domain.removed == removed
        if b.t < 0.4:
            b.run(0.4)  # the same stops as the first run (each run lands on its end time exactly)
        b.run(0.5)
        for u, v in zip(a.domain.removed_at(), b.domain.removed_at()):
            np.testing.assert_array_equal(u, v)
        np.testing.assert_array_equal(a.positions, b.positions)


def test_a_run_whose_fluid_all_leaves_stops_with_a_clear_error():
    sim = _translating_block().build()
    with pytest.raises(RuntimeError, match="all 10 fluid particles have left the domain"):
        sim.run(1.4)  # the last column (10 particles, the others removed before) crosses X_OUT at t = 1.275
    assert sim.fluid.n == 10 and sim.domain.removed == 190 and sim.t > 1.27


@pytest.mark.parametrize("domain, match", [(Box((0, 0, 0), (1, 1, 1)), "Box of dimension 2"),
                                           ((0, 1), "Box of dimension 2"),
                                           (Box((0.2, -1), (2, 2)), "outside the domain")])
def test_bad_domains_are_refused(domain, match):
    with pytest.raises(ValueError, match=match):
        scene = Scene(2, DX, rho0=1.0, u_max=U, domain=domain)
        scene.add_fluid(Box((0.0, 0.0), (1.0, 0.5)))
        scene.build()


def test_a_run_blown_up_by_a_particle_that_left_the_walls_says_so():
    f = hydrostatic.build(dx=0.05, packing=None)[0].build().fluid
    f.vel[0, :2] = (0.0, -2.0 * f.eos.c0)
    f.v_max = 2.0 * f.eos.c0
    assert "domain" not in blow_up_reason(f)  # inside the tank: no hint
    f.pos[0, 1] = -3.0  # fell out of the tank
    assert "outside the walls" in blow_up_reason(f) and "Scene(domain=Box" in blow_up_reason(f)

"""One wall pair table a step (`sphcouple.walls.step_pairs`): the table carried to the new particle order is the
one a build there gives, to the bit; a restart continues bit-identically; and the mean of the tables at the step's
ends for the mid-step continuity evaluation changes the run at second order in dt (against two builds a step)."""
import numpy as np

from sphcouple import Box, DensityDiffusion, Gravity, LaminarViscosity, Piston, Scene, SurfaceGeometry, WallSystem
from sphcouple.walls.pair_table import ElementPairs
from sphcouple.waves import paddle_signal

DX, H = 0.04, 0.2


def _paddle_tank(one_table=True):
    """A piston (stroke 3 cm, period 0.5 s, ramped over 0.1 s) in an open 0.48 x 0.2 x 0.4 m tank, water 0.2 m
    deep: flow along the moving and the fixed walls."""
    geo = SurfaceGeometry().add_open_tank((0, 0, 0), (0.48, 0.2, 0.4), DX).finish()
    walls = WallSystem(geo, motion=Piston(geo, 0.3, paddle_signal(0.03, 0.5, ramp=0.1)))
    scene = Scene(3, DX, rho0=1000.0, u_max=2.0, gravity=Gravity((0, 0, -9.81)), viscosity=LaminarViscosity(1e-6),
                  density_diffusion=DensityDiffusion(0.1), walls=walls)
    scene.add_fluid(Box((DX / 2,) * 3, (0.48 - DX / 2, 0.2 - DX / 2, H)),
                    pressure=lambda x: 1000.0 * 9.81 * (H - x[:, 2]), lattice="square")
    sim = scene.build()
    assert sim.fluid.walls.one_table  # 3-D walls, no open boundary, no shifting, not periodic
    sim.fluid.walls.one_table = one_table
    return sim


def _run(sim, t_end, dt):
    while sim.t < t_end - 1e-12:
        sim.step(dt_max=min(dt, t_end - sim.t))
    order = np.argsort(sim.fluid.ids)
    return sim.fluid.rho[order].copy(), sim.fluid.pos[order].copy()


def test_carried_table_is_the_one_a_build_gives():
    sim = _paddle_tank()
    _run(sim, 0.05, 4e-4)
    walls, fluid = sim.fluid.walls, sim.fluid
    carried = walls.tables.current
    assert walls.pairs is carried
    fresh = ElementPairs()
    walls._build_pairs(fluid, fluid.pos, fresh)
    assert fresh.count() > fluid.n  # a tank this small: every particle meets several elements
    for a in range(fluid.n):  # row by row (a build leaves room for its candidates between rows)
        f, c = slice(fresh.start[a], fresh.end[a]), slice(carried.start[a], carried.end[a])
        for name in ("elem", "integral", "deficit"):
            assert np.array_equal(getattr(fresh, name)[f], getattr(carried, name)[c]), (a, name)
    assert np.array_equal(fresh.e_first, carried.e_first)  # by element: the same particles in the same order
    room = int(fresh.e_first[-1])
    assert np.array_equal(fresh.owner[fresh.e_pair[:room]], carried.owner[carried.e_pair[:room]])


def test_restart_continues_bit_identically():
    """Restored at t = 0.4 s from t = 0.45 s, across a change of the elements' shape (the paddle stretches the
    floor: the restored walls' reach is larger than the present one's), the run continues to the bit."""
    sim = _paddle_tank()
    _run(sim, 0.4, 4e-4)
    saved, reach = sim.save_state(), sim.fluid.walls.element_reach
    straight = _run(sim, 0.45, 4e-4)
    assert sim.fluid.walls.element_reach < reach
    sim.restore_state(saved)
    again = _run(sim, 0.45, 4e-4)
    assert np.array_equal(straight[0], again[0]) and np.array_equal(straight[1], again[1])


def test_mean_of_the_end_tables_is_second_order():
    """max |rho(one table) - rho(two tables)| after 0.1 s at fixed dt falls 4 times when dt halves (measured
    4.01 and 4.00 at 4e-4, 2e-4, 1e-4 s over 0.2 s; 6.7e-6 kg/m^3 at 4e-4 s)."""
    diffs = []
    for dt in (4e-4, 2e-4):
        one = _run(_paddle_tank(True), 0.1, dt)
        two = _run(_paddle_tank(False), 0.1, dt)
        diffs.append(np.abs(one[0] - two[0]).max())
    assert diffs[0] > 1e-9  # the difference is the scheme's, not round-off
    assert 3.5 < diffs[0] / diffs[1] < 4.5

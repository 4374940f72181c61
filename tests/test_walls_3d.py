"""3-D walls beyond the balance (tests/test_walls_balance.py): vertex volumes, the thickness rule, the dimension
check, and the water-height gauge on a tank at rest."""
import numpy as np
import pytest

from sphcouple import Box, Gravity, HeightGauge, Scene, SurfaceGeometry, WallGeometry, WallSystem

DX = 0.05


def _tank(packing=None, H=0.3):
    """Water at rest, hydrostatic, in a 0.5 x 0.3 open tank (z up), cubic lattice at dx from the walls."""
    geo = SurfaceGeometry().add_open_tank((0, 0, 0), (0.5, 0.3, 0.5), DX).finish()
    scene = Scene(3, DX, rho0=1000.0, u_max=2.0, gravity=Gravity((0, 0, -9.81)), walls=WallSystem(geo),
                  packing=packing)
    scene.add_fluid(Box((DX / 2, DX / 2, DX / 2), (0.5 - DX / 2, 0.3 - DX / 2, H)),
                    pressure=lambda x: 1000.0 * 9.81 * (H - x[:, 2]), lattice="square")
    return scene.build()


def test_vertex_volumes_fill_the_wall_layer():
    """V_v = dx A_v gamma_v = dx^3 / 2 on the inside of a flat wall split at dx (A_v = dx^2, gamma_v = 1/2)."""
    sim = _tank()
    w = sim.fluid.walls
    v = w.vpos
    inner = (np.abs(v[:, 2]) < 1e-12) & np.all((v[:, :2] > 2 * DX) & (v[:, :2] < np.array([0.5, 0.3]) - 2 * DX),
                                               axis=1)
    assert inner.sum() > 0
    np.testing.assert_allclose(w.vV[inner], 0.5 * DX**3, rtol=1e-9)


def test_thin_wall_refused_in_3d():
    """A plate thinner than 2h standing in the water: Scene.build refuses it and says why."""
    geo = SurfaceGeometry().add_open_tank((0, 0, 0), (0.6, 0.3, 0.5), DX)
    geo.add_box((0.28, -0.01, -0.01), (0.32, 0.31, 0.2), DX, fluid_inside=False).finish()
    scene = Scene(3, DX, rho0=1000.0, u_max=2.0, gravity=Gravity((0, 0, -9.81)), walls=WallSystem(geo))
    scene.add_fluid(Box((DX / 2, DX / 2, DX / 2), (0.25, 0.3 - DX / 2, 0.15)), lattice="square")
    with pytest.raises(ValueError, match="thick"):
        scene.build()


def test_walls_of_the_wrong_dimension_refused():
    """2-D walls in a 3-D scene (and the reverse) are a clear error, not a wrong answer."""
    geo2 = WallGeometry().add_open_tank((0, 0), (1, 1), DX)
    with pytest.raises(ValueError, match="SurfaceGeometry"):
        Scene(3, DX, rho0=1000.0, u_max=1.0, walls=WallSystem(geo2))
    geo3 = SurfaceGeometry().add_open_tank((0, 0, 0), (1, 1, 1), DX)
    with pytest.raises(ValueError, match="WallGeometry"):
        Scene(2, DX, rho0=1000.0, u_max=1.0, walls=WallSystem(geo3))


def test_height_gauge_reads_the_depth_at_rest():
    """HeightGauge on water at rest: it reads the top of the water (the highest particles plus dx/2, the layer
    they own) within dx/10 (0.275 m read as 0.27506, 2026-12-17)."""
    sim = _tank(H=0.3)
    top = sim.fluid.pos[:, 2].max() + DX / 2
    h = HeightGauge({"g": (0.25, 0.15)}, 0.0, 0.5).sample(sim)["g_h"]
    assert abs(h - top) <= 0.1 * DX


@pytest.mark.slow
@pytest.mark.parametrize("breadth", [0.3, 1.0])
def test_side_walls_carry_the_layer_between_the_vertical_edges(tmp_path, breadth):
    """3-D tank, 10 rows, packed and settled, 0.02 s: each side wall carries rho g H_f^2 B_f / 2, the traction of
    the particle layer, H_f = H - dx/2 and B_f = B - dx (the fluid fills [dx/2, B - dx/2] between the vertical
    edges, as [dx/2, H] above the floor), within 3% at both breadths: the walls' faces behave as in 2-D (1.011 at
    10 rows) and the edges lose the half-spacing strip, not more. Measured 2026-12-17: 1.0196 at B = 0.3 (6 dx),
    1.0163 at B = 1.05 (21 dx); against the full breadth B the ratios were 0.850 and 0.968. 3 min on one core."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "cases"))
    import hydrostatic

    m = hydrostatic.main(["--dim", "3", "--dx", "0.05", "--breadth", str(breadth), "--t-end", "0.02", "--out",
                          str(tmp_path), "--quiet"])["metrics"]
    assert m["particles_lost"] == 0
    assert abs(m["side_force_ratio_layer"] - 1) < 0.03
    assert abs(m["bottom_force_over_weight"] - 1) < 0.01

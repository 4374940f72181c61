"""cases/hydrostatic.py: the result contract, and the tank at rest against hydrostatics (issue 3): met at 20 rows
for 2 s, and the 40-row 20 s acceptance run (slow)."""
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "cases"))
import hydrostatic  # noqa: E402

from sphcouple.output import read_probes, read_snapshots  # noqa: E402


def test_hydrostatic_case_contract(tmp_path):
    summary = hydrostatic.main(["--dx", "0.05", "--t-end", "0.3", "--out", str(tmp_path), "--quiet"])
    m = summary["metrics"]
    assert m["particles_lost"] == 0
    assert 0.0 < m["corner_element_ratio"] < 1.5  # present and of the order of the element's own load
    assert summary["counts"]["boundary_elements"] > 0
    probes = read_probes(tmp_path)
    assert {"t", "umax", "hamiltonian", "force_bottom_y", "force_left_x", "force_total_y"} <= set(probes)
    walls = read_snapshots(tmp_path, name="walls")
    t, centres, fields = walls[-1]
    assert centres.shape[0] == summary["counts"]["boundary_elements"]
    assert {"pressure", "force", "normal"} <= set(fields)


def test_tank_at_rest_20_rows(tmp_path):
    """Issue 3 acceptance at a coarse resolution (20 rows, 2 s): no particle leaves, the pressure along the depth
    (row means) is rho g (H - y) within 1% of rho g H below the surface layer, the bottom carries the particles'
    weight and each side wall rho g H_f^2 / 2 (H_f = H - dx/2, the depth of the particle layer: see the case's
    docstring) within 1%, and the largest speed after any step stays below 1% of sqrt(gH). Measured 2026-12:
    profile 0.40%, bottom 1.0012, side 1.0020, largest speed 0.28% (2.37% at t = 0.063 s without the case's
    settling: the free-surface band, which packing leaves in place, adjusts in the first steps)."""
    m = hydrostatic.main(["--dx", "0.025", "--t-end", "2", "--out", str(tmp_path), "--quiet"])["metrics"]
    assert m["particles_lost"] == 0
    assert m["pressure_profile_error"] < 0.01
    assert abs(m["bottom_force_over_weight"] - 1) < 0.01
    assert abs(m["side_force_ratio_layer"] - 1) < 0.01
    assert m["peak_speed_over_sqrt_gH"] < 0.01


@pytest.mark.slow
def test_tank_at_rest_40_rows_20_s(tmp_path):
    """The acceptance run itself: 40 rows, 20 s, every figure of the coarse test above and the particle pressure
    error (largest over the particles below the surface layer) within 1%. Measured 2026-12 (9 min on one core):
    pressure 0.88% (profile 0.71%), bottom 1.0006, side 1.0067, largest speed 0.12%, 0 lost."""
    m = hydrostatic.main(["--dx", "0.0125", "--t-end", "20", "--out", str(tmp_path), "--quiet"])["metrics"]
    assert m["particles_lost"] == 0
    assert m["pressure_error"] < 0.01 and m["pressure_profile_error"] < 0.01
    assert abs(m["bottom_force_over_weight"] - 1) < 0.01
    assert abs(m["side_force_ratio_layer"] - 1) < 0.01
    assert m["peak_speed_over_sqrt_gH"] < 0.01


@pytest.mark.slow
def test_wall_forces_against_the_full_depth_at_80_rows(tmp_path):
    """The wall forces against the issue's literal references, rho g H W on the bottom and rho g H^2 / 2 on each
    side (H from the floor at y = 0), converge at first order in dx/H (docs/walls.md: 20, 40, 80 rows) and are
    within 1% at 80 rows (0.5 s after the case's settling; 4 min on one core). They fall short by the vertex strip
    [0, dx/2] along the floor: it has no weight, and its vertex particles interact neither with each other nor with
    the other walls' elements, so it passes no force from one wall to the next. The fluid particles' own balance
    gives the sides the traction of their layer [dx/2, H]: the lowest side-wall element carries 0.565-0.580 of
    rho g (H - y)|s|, every other one 0.99-1.01. Measured 2026-12, side / bottom ratios: 0.954 / 0.958 at 20 rows,
    0.982 / 0.981 at 40, 0.992 / 0.993 at 80 (corner element 0.565, 0.573, 0.580)."""
    m = hydrostatic.main(["--dx", "0.00625", "--t-end", "0.5", "--out", str(tmp_path), "--quiet"])["metrics"]
    assert m["particles_lost"] == 0
    assert abs(m["side_force_ratio"] - 1) < 0.01
    assert abs(m["bottom_force_ratio"] - 1) < 0.01
    assert abs(m["bottom_force_over_weight"] - 1) < 0.01

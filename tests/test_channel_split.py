"""cases/channel_split.py: Poiseuille flow through an SPH half and a mesh half (`fem.NavierStokes`), coupled by
`interface.MeshFluidCoupling`, both orders."""
import importlib
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "cases"))
channel_split = importlib.import_module("channel_split")


@pytest.mark.parametrize("order", channel_split.ORDERS)
def test_coarse_split_channel_balances_its_interface_every_window(order, tmp_path):
    """10 particles across, 4 mesh cells, t = 2: the mass flux the SPH boundary is given equals the mesh's to
    1e-12 in every window, the mass the SPH vertices take in within 2% in every window, the run stays stable
    (profiles within 3% of U on both sides over the last second, no particle lost)."""
    m = channel_split.main(["--order", order, "--n-across", "10", "--cells", "4", "--t-end", "2", "--average", "1",
                            "--out", str(tmp_path), "--quiet"])["metrics"]
    assert m["flux_balance_error"] <= 1e-12 and m["carried_balance_error"] <= 0.02, m
    assert m["linf_error_sph"] <= 0.03 and m["linf_error_mesh"] <= 0.03, m
    assert m["particles_lost"] == 0 and m["mass_balance_error"] <= 1e-12


@pytest.mark.slow
@pytest.mark.parametrize("order", channel_split.ORDERS)
def test_split_channel_meets_poiseuille_on_both_sides(order, tmp_path):
    """The defaults (20 across, 8 cells, windows of 0.01 s, t = 8, the last 4 s; about 50 s each on one thread):
    the profile within 1% of U on both sides of the interface, the mass flux balanced to 1e-10 every window, the
    two sides' pressure lines within 1% of the drop of each other at the interface (measured 2026-12-18: 0.56%
    and 0.76%, -0.73% for sph-mesh; 0.40% and 0.00%, -0.90% for mesh-sph)."""
    m = channel_split.main(["--order", order, "--out", str(tmp_path), "--quiet"])["metrics"]
    assert m["linf_error_sph"] <= 0.01 and m["linf_error_mesh"] <= 0.01, m
    assert m["flux_balance_error"] <= 1e-10, m
    assert abs(m["pressure_jump"]) <= 0.01, m


def test_split_channel_restarts_bit_identically(tmp_path):
    """Checkpointed at t = 0.1 and continued, the coarse split channel (mesh-sph) repeats the uninterrupted run's
    probe rows to the last bit (the mesh's state travels in the coupling's)."""
    common = ["--order", "mesh-sph", "--n-across", "10", "--cells", "4", "--average", "0.05", "--quiet"]
    whole = channel_split.main(common + ["--t-end", "0.2", "--out", str(tmp_path / "whole")])
    channel_split.main(common + ["--t-end", "0.2", "--checkpoint-every", "0.1", "--out", str(tmp_path / "first")])
    import shutil
    shutil.copy(tmp_path / "first" / "checkpoint.h5", tmp_path / "at_0.1.h5")
    rest = channel_split.main(common + ["--t-end", "0.2", "--restart", str(tmp_path / "at_0.1.h5"),
                                        "--out", str(tmp_path / "rest")])
    a = (tmp_path / "whole" / "probes.csv").read_text().splitlines()
    b = (tmp_path / "rest" / "probes.csv").read_text().splitlines()
    assert b[1:] == a[-(len(b) - 1):] and len(b) > 5
    assert rest["metrics"]["flux_balance_error"] == whole["metrics"]["flux_balance_error"]

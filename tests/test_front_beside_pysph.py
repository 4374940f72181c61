"""The front comparison with PySPH (benchmarks/front_beside_pysph.py) without running PySPH: its reader on files
in PySPH's output format, and the front errors it shares with cases/dam_break.py."""
import json
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import front_beside_pysph as fbp  # noqa: E402


def _write_pysph_output(path, count, t, x, y):
    """One file as PySPH 1.0b2 writes it (np.savez of its particle and solver dicts)."""
    arrays = {"x": x, "y": y, "u": np.zeros_like(x)}
    np.savez(path / f"db_{count:05d}.npz", version=2,
             particles={"fluid": {"arrays": arrays, "properties": {}}, "boundary": {"arrays": {}}},
             solver_data={"t": t, "dt": 1e-4, "count": count})


def test_pysph_front_series_measures_from_the_wall_surface(tmp_path):
    """A 4 x 8 block of spacing 0.25 at x, y = 0.25 ... (walls half a spacing outside): L_eff = 1, the front at
    t = 0 is 0.875 from the wall; a particle raised above the band does not count, the own measure counts it."""
    dx = 0.25
    X, Y = np.meshgrid(dx * np.arange(1, 5), dx * np.arange(1, 9))
    x0, y0 = X.ravel(), Y.ravel()
    _write_pysph_output(tmp_path, 0, 0.0, x0, y0)
    x1, y1 = x0 + 0.5, y0.copy()
    x1[-1], y1[-1] = 3.0, 1.5  # lifted spray, far ahead, above the band (max(0.1 L, 2 dx) = 0.5)
    _write_pysph_output(tmp_path, 120, 0.2, x1, y1)  # written in this order, read by iteration count
    _write_pysph_output(tmp_path, 20, 0.1, x0 + 0.25, y0)
    t, front, L_eff, own, particles = fbp.pysph_front_series(tmp_path, dx)
    assert L_eff == pytest.approx(1.0) and particles == 32
    assert t.tolist() == [0.0, 0.1, 0.2]
    assert front == pytest.approx([0.875, 1.125, 1.375])
    assert own == pytest.approx([1.0, 1.25, 3.0])


def test_pysph_front_series_refuses_an_empty_directory(tmp_path):
    with pytest.raises(fbp.pysph_peer.PySPHRunError, match="no PySPH output"):
        fbp.pysph_front_series(tmp_path, 0.1)


def test_front_errors_against_the_experiments(refdata):
    """A series equal to Koshizuka & Oka's points has no error against them; one 10% ahead everywhere has a
    relative RMS of 10%; the points counted stop at T = 3 and at the end of the series."""
    Tr, Zr = fbp.dam_break.read_reference("koshizuka_oka")
    exact = fbp.dam_break.front_errors(Tr, Zr)
    assert exact["front_rms_koshizuka_oka"] == pytest.approx(0.0, abs=1e-12)
    assert exact["front_points_koshizuka_oka"] == int(np.count_nonzero(Tr <= 3.0))
    ahead = fbp.dam_break.front_errors(Tr, 1.1 * Zr)
    assert ahead["front_rms_relative_koshizuka_oka"] == pytest.approx(0.1, rel=1e-12)
    short = fbp.dam_break.front_errors(Tr[Tr <= 1.6], Zr[Tr <= 1.6])
    assert short["front_points_koshizuka_oka"] == int(np.count_nonzero(Tr <= 1.6))


def test_bad_resolution_is_refused(capsys):
    with pytest.raises(SystemExit):
        fbp.main(["--resolutions", "2", "--no-pysph"])
    assert "at least 4" in capsys.readouterr().err


def test_plot_writes_the_figure(tmp_path, refdata):
    T = np.linspace(0.0, 3.0, 31)
    results = [fbp.row(code, 20, T, 1.0 + T ** 2 / 3, 800, 20) for code in ("sphcouple", "PySPH", "PySPH_inviscid")]
    fbp.plot(results, tmp_path / "front.png")
    assert (tmp_path / "front.png").stat().st_size > 10_000


def test_row_and_results_file(tmp_path, refdata):
    """Z at T = 2 is interpolated, and NaN for a series that ends before; fronts.json is strict JSON (NaN -> null)."""
    T = np.linspace(0.0, 3.0, 31)
    full = fbp.row("sphcouple", 20, T, 1.0 + T, 800, 20)
    short = fbp.row("PySPH", 20, T[:10], 1.0 + T[:10], 861, 21)
    assert full["Z_at_T2"] == pytest.approx(3.0) and np.isnan(short["Z_at_T2"])
    fbp.write_results([full, short], tmp_path / "fronts.json")
    text = (tmp_path / "fronts.json").read_text()
    assert "NaN" not in text
    assert json.loads(text)[1]["Z_at_T2"] is None and json.loads(text)[1]["columns"] == 21


def test_reused_pysph_run_keeps_its_exit_status(tmp_path, refdata):
    """`--reuse` reads a run's files and its run.json: a run that crashed is reported as such, with its last time;
    the stock variant also gives PySPH's own measure."""
    dx = 0.25
    X, Y = np.meshgrid(dx * np.arange(1, 5), dx * np.arange(1, 9))
    for count, t in ((0, 0.0), (20, 0.1)):
        _write_pysph_output(tmp_path, count, t, X.ravel() + 2 * t, Y.ravel())
    (tmp_path / "run.json").write_text('{"command": "python db.py", "exit_status": -11}')
    rows = fbp.pysph("PySPH", 4, tmp_path, reuse=True)
    assert [r["code"] for r in rows] == ["PySPH", "pysph_own"]
    assert all(r["exit_status"] == -11 and r["t_last"] == pytest.approx(0.1) for r in rows)
    assert rows[0]["Z"] == pytest.approx([0.875, 1.075])
    # T ends at 0.44, before Martin & Moyce's first point: no points, NaN, not a number from an empty mean
    assert rows[0]["front_points_martin_moyce"] == 0 and np.isnan(rows[0]["front_rms_martin_moyce"])


FAKE_PYSPH = '''#!{python}
"""A stand-in for PySPH's interpreter: answers the version check, and as the dam break writes two output files
(t = 0 and t = 0.1) into its -d folder and exits with status 3, as a run that crashes."""
import sys
import numpy as np
if sys.argv[1] == "-c":
    print("1.0b2")
    sys.exit(0)
out = sys.argv[sys.argv.index("-d") + 1]
X, Y = np.meshgrid(0.25 * np.arange(1, 5), 0.25 * np.arange(1, 9))
for count, t in ((0, 0.0), (20, 0.1)):
    arrays = {{"x": X.ravel() + 2 * t, "y": Y.ravel()}}
    np.savez(f"{{out}}/db_{{count:05d}}.npz", version=2, particles={{"fluid": {{"arrays": arrays}}}},
             solver_data={{"t": t, "dt": 1e-4, "count": count}})
sys.exit(3)
'''


def test_a_crashed_pysph_run_is_recorded_and_read(tmp_path, monkeypatch, capsys, refdata):
    """A fresh run (a stand-in interpreter that crashes after writing two files): stale files of an earlier run are
    removed first, the crash is printed and kept in run.json, and the rows are read from what it wrote."""
    fake = tmp_path / "fakepy"
    fake.write_text(FAKE_PYSPH.format(python=sys.executable))
    fake.chmod(0o755)
    script = tmp_path / "db.py"
    script.write_text("")
    monkeypatch.setenv(fbp.pysph_peer.DAM_BREAK_ENV, str(script))
    out = tmp_path / "run"
    out.mkdir()
    _write_pysph_output(out, 40, 0.2, np.array([9.0]), np.array([0.1]))  # stale: a later time of another run
    rows = fbp.pysph("PySPH", 4, out, python=str(fake))
    assert "stopped (3)" in capsys.readouterr().out
    assert sorted(p.name for p in out.glob("*.npz")) == ["db_00000.npz", "db_00020.npz"]
    record = json.loads((out / "run.json").read_text())
    assert record["exit_status"] == 3 and "--pfreq 4" in record["command"] and "--tf 0.7" in record["command"]
    assert rows[0]["t_last"] == pytest.approx(0.1) and rows[0]["Z"] == pytest.approx([0.875, 1.075])

"""Dam-break surge front of sphcouple beside PySPH's, against Koshizuka & Oka (1996) and Martin & Moyce (1952).

    python benchmarks/front_beside_pysph.py [--resolutions 20 40 80] [--out runs/front_beside_pysph]
                                            [--no-pysph] [--python PATH] [--reuse]

An accuracy comparison, not a timing: for each nominal resolution n = L/dx it runs

* ours: `cases/dam_break.py --layout column --dx 0.146/n --t-end 0.3` (L = 0.146 m, USAW walls, nu = 1e-6,
  delta-SPH 0.1, Wendland C2 at h/dx 1.3); its column has round(n - 1/2) columns of particles (n at even n: the
  case's vertex-aligned lattice, `_water_column.aligned`);
* PySPH 1.0b2: the peers' dam break (../shared/peers/pysph_dam_break_2d_fixed.py: the stock dam_break_2d, L = 1 m,
  WCSPH, Wendland quintic at hdx 1.3, artificial viscosity alpha 0.1, dummy boundary particles) at --dx 1/n
  (n + 1 columns) to --tf 0.7 s (T > 3), writing its particles every n steps (`PySPH`; about 250 files, 0.7 GB
  at n = 80 with every 20 steps);
* the same PySPH case with the physics of ours, `--alpha 0.0 --delta-sph` (no artificial viscosity, delta-SPH
  0.1: `PySPH_inviscid`);

and measures every front the same way: the distance from the upstream wall surface of the farthest particle centre
within `dam_break.front_band` (max(0.1 L_eff, 2 dx)) of the floor, over L_eff, the column's width in particle
volumes (ours: (columns + 1/2) dx, its first column dx from the wall; PySPH's: columns x dx, its wall surface half
a spacing outside its first column), against T = t sqrt(2 g / L_eff); then `dam_break.front_errors` (RMS over the
measured points with T <= 3). PySPH's own post-processing (`x.max()` over L = 1, every particle) is printed beside
it as `pysph_own`. Writes OUT/fronts.json (series and errors, after every run) and OUT/front_beside_pysph.png
(Z against T, every code at every resolution, beside the experiments) and prints one table row per code and
resolution. A PySPH run that stops early (crash or timeout) keeps its files: its row says how far it got.
"""
from __future__ import annotations

import argparse
import contextlib
import glob
import io
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "cases"))
sys.path.insert(0, str(Path(__file__).resolve().parent))
import dam_break  # noqa: E402
import pysph_peer  # noqa: E402

from sphcouple.output import SUMMARY, read_probes, read_summary  # noqa: E402

G = 9.81
L_OURS = 0.146
PYSPH_T_END = 0.7  # s: T = 3.1 for its L = 1 m column


def pysph_front_series(outdir, dx):
    """(t, front, L_eff, own, particles) of a PySPH dam-break output directory (its *.npz files, read with numpy).

    The wall surfaces are taken half a spacing outside the first fluid column and row at t = 0; `front` is the
    farthest fluid particle centre within `dam_break.front_band` of the floor, from the upstream wall; L_eff = the
    column's width in particle volumes; `own` = PySPH's post-processing, the largest x of all fluid particles;
    `particles` the number of fluid particles."""
    files = sorted(glob.glob(os.path.join(str(outdir), "*.npz")), key=_output_count)
    if not files:
        raise pysph_peer.PySPHRunError(f"no PySPH output (*.npz) in {outdir}")
    t, front, own = [], [], []
    for k, name in enumerate(files):
        with np.load(name, allow_pickle=True) as data:
            arrays = data["particles"].item()["fluid"]["arrays"]
            time = float(data["solver_data"].item()["t"])
        x, y = np.asarray(arrays["x"]), np.asarray(arrays["y"])
        if k == 0:
            wall, floor = x.min() - 0.5 * dx, y.min() - 0.5 * dx
            L_eff = x.max() - x.min() + dx
            band = dam_break.front_band(L_eff, dx)
        t.append(time)
        front.append(float(x[y - floor < band].max() - wall))
        own.append(float(x.max()))
    return np.array(t), np.array(front), float(L_eff), np.array(own), len(x)


def _output_count(name):
    """The iteration count in a PySPH output file name (`..._00120.npz` -> 120)."""
    return int(Path(name).stem.rsplit("_", 1)[-1])


PYSPH_VARIANTS = {"PySPH": [], "PySPH_inviscid": ["--alpha", "0.0", "--delta-sph"]}


def run_pysph_front(dx, outdir, python=None, extra=(), pfreq=20, t_end=PYSPH_T_END, timeout=3600):
    """Run the peers' PySPH dam break at `dx` to `t_end` on one thread with the options `extra`, writing every
    `pfreq` steps into `outdir` (emptied of earlier output first); return (its command line, its exit status or
    "timeout", the tail of its output). A run that stops early (PySPH 1.0b2 as shipped exits with a segmentation
    fault at L/80 here, at t = 0.549 s) keeps the files it wrote, and the caller says where it stopped."""
    py = pysph_peer.pysph_available(python)
    if py is None:
        raise pysph_peer.PySPHNotAvailable(pysph_peer.not_available_message())
    script = pysph_peer.require_dam_break_script()
    outdir = Path(outdir)
    for old in [*outdir.glob("*.npz"), outdir / "run.json"]:
        old.unlink(missing_ok=True)
    cmd = [py, str(script), "--dx", repr(float(dx)), "--tf", repr(float(t_end)), "--pfreq", str(int(pfreq)),
           *extra, "-d", str(outdir)]
    shown = " ".join(["OMP_NUM_THREADS=1", *cmd])
    try:
        res = subprocess.run(cmd, check=False, env=pysph_peer.child_env(1), capture_output=True, text=True,
                             timeout=timeout)
    except subprocess.TimeoutExpired as exc:
        return shown, f"timeout after {timeout} s", str(exc.stdout or "")[-2000:]
    return shown, res.returncode, (res.stdout + res.stderr)[-2000:]


def ours(n, outdir, reuse=False):
    """Our column dam break at dx = L/n (run unless `reuse` and `outdir` holds a finished run; the case's own
    summary line is not printed); (T, Z, fluid particles, columns across the column)."""
    if not (reuse and (Path(outdir) / SUMMARY).exists()):
        with contextlib.redirect_stdout(io.StringIO()):
            dam_break.main(["--layout", "column", "--dx", repr(L_OURS / n), "--t-end", "0.3", "--out", str(outdir),
                            "--no-plot", "--quiet"])
    summary, probes = read_summary(outdir), read_probes(outdir)
    T, Z = probes["T"], probes["Z"]
    p = summary["parameters"]
    return T, Z, summary["counts"]["fluid_particles"], round(p["L"] / p["dx"] - 0.5)


def pysph(code, n, outdir, python=None, reuse=False):
    """PySPH's rows at dx = 1/n (`code` names the variant in PYSPH_VARIANTS; run unless `reuse` and `outdir`
    holds run.json, its command and exit status, from an earlier run): the common measure, and for the stock
    variant its own as `pysph_own`. PySPHRunError if there is no output to read."""
    record = Path(outdir) / "run.json"
    if not (reuse and record.exists()):
        command, status, tail = run_pysph_front(1.0 / n, outdir, python, PYSPH_VARIANTS[code], pfreq=n)
        if status != 0:
            print(f"{code} at 1/{n} stopped ({status}); its output up to then is used:\n{tail[-600:]}", flush=True)
        record.write_text(json.dumps({"command": command, "exit_status": status}))
    t, front, L_eff, own, particles = pysph_front_series(outdir, 1.0 / n)
    extra = dict(json.loads(record.read_text()), t_last=float(t[-1]))
    columns = round(L_eff * n)
    rows = [dict(row(code, n, t * math.sqrt(2 * G / L_eff), front / L_eff, particles, columns), **extra)]
    if not PYSPH_VARIANTS[code]:
        rows.append(dict(row("pysph_own", n, t * math.sqrt(2 * G), own, particles, columns), **extra))
    return rows


def row(code, n, T, Z, particles, columns):
    """One result: the errors of `dam_break.front_errors`, Z at T = 2 (NaN if the series ends before), and the
    series; `n` the nominal L/dx, `columns` the particles across the column."""
    T, Z = np.asarray(T, dtype=float), np.asarray(Z, dtype=float)
    z2 = float(np.interp(2.0, T, Z)) if T[-1] >= 2.0 else math.nan
    return {"code": code, "L_over_dx": n, "columns": columns, "particles": particles, "Z_at_T2": z2,
            **dam_break.front_errors(T, Z), "T": T.tolist(), "Z": Z.tolist()}


def print_row(r):
    """A table line: code, nominal resolution, columns, particles, RMS (relative) against each experiment and the
    points counted, Z(T = 2), the last T."""
    print(f"| {r['code']} | L/{r['L_over_dx']} | {r['columns']} | {r['particles']} | "
          f"{r['front_rms_koshizuka_oka']:.3f} ({100 * r['front_rms_relative_koshizuka_oka']:.1f}%), "
          f"{r['front_points_koshizuka_oka']} | "
          f"{r['front_rms_martin_moyce']:.3f} ({100 * r['front_rms_relative_martin_moyce']:.1f}%), "
          f"{r['front_points_martin_moyce']} | {r['Z_at_T2']:.3f} | {r['T'][-1]:.2f} |", flush=True)


def write_results(results, path):
    """fronts.json, strict JSON: NaN written as null."""
    def clean(v):
        return None if isinstance(v, float) and math.isnan(v) else v
    path.write_text(json.dumps([{k: clean(v) for k, v in r.items()} for r in results]))


def plot(results, path):
    """Z(T) of both codes (the common measure) at every resolution beside the experiments."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    styles = {"sphcouple": "-", "PySPH": "--", "PySPH_inviscid": ":"}
    for r in results:
        if r["code"] in styles:
            ax.plot(r["T"], r["Z"], styles[r["code"]], lw=1.2, label=f"{r['code']} L/{r['L_over_dx']}")
    for name, marker in (("koshizuka_oka", "o"), ("martin_moyce", "s")):
        Tr, Zr = dam_break.read_reference(name)
        ax.plot(Tr, Zr, marker, color="k", mfc="none", label=name.replace("_", " & ").title())
    ax.set(xlabel="T = t sqrt(2g/L)", ylabel="Z = front / L", xlim=(0, 3.2), ylim=(0.9, 4.0),
           title="Surge front: sphcouple (USAW, delta-SPH), PySPH (alpha 0.1; inviscid: alpha 0, delta-SPH)")
    ax.title.set_fontsize(9)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None):
    """Run (or with --reuse read) every resolution's runs, print the table, write fronts.json and the plot."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--resolutions", type=int, nargs="+", default=[20, 40, 80],
                   help="nominal L/dx of each set of runs (ours at dx = 0.146/n m, PySPH at dx = 1/n m)")
    p.add_argument("--out", default="runs/front_beside_pysph")
    p.add_argument("--no-pysph", action="store_true")
    p.add_argument("--python", default=None, help="interpreter with PySPH (default: as pysph_peer finds it)")
    p.add_argument("--reuse", action="store_true",
                   help="read the finished runs already in OUT instead of running them again (PySPH's also "
                        "without PySPH installed)")
    a = p.parse_args(argv)
    if any(n < 4 for n in a.resolutions):
        p.error(f"--resolutions: L/dx must be at least 4, got {a.resolutions}")
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    use_pysph = not a.no_pysph and pysph_peer.pysph_available(a.python) is not None
    if not a.no_pysph and not use_pysph:
        print(pysph_peer.not_available_message())
    print("| code | nominal L/dx | columns | fluid particles | RMS Z Koshizuka-Oka (relative), points | RMS Z "
          "Martin-Moyce (relative), points | Z at T = 2 | last T |\n|---|---|---|---|---|---|---|---|")
    results = []
    for n in a.resolutions:
        T, Z, particles, columns = ours(n, out / f"ours_L{n}", a.reuse)
        results.append(row("sphcouple", n, T, Z, particles, columns))
        print_row(results[-1])
        write_results(results, out / "fronts.json")
        for code in PYSPH_VARIANTS if not a.no_pysph else ():
            pdir = out / f"{code.lower()}_L{n}"
            if not (use_pysph or (a.reuse and (pdir / "run.json").exists())):
                continue
            try:
                rows = pysph(code, n, pdir, a.python, a.reuse)
            except pysph_peer.PySPHRunError as exc:
                print(f"{code} at 1/{n}: {exc}", flush=True)
                continue
            for r in rows:
                results.append(r)
                print_row(r)
            write_results(results, out / "fronts.json")
    plot(results, out / "front_beside_pysph.png")
    print(f"-> {out / 'fronts.json'}, {out / 'front_beside_pysph.png'}")
    return results


if __name__ == "__main__":
    main()

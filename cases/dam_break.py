"""2-D dam break in a tank with USAW walls (issue 3 validation case, `--layout column`).

    python cases/dam_break.py --layout column --dx 0.00365 --t-end 0.4 --out runs/dam_break

column: the L-wide, 2L-high water column of Martin & Moyce (1952) and Koshizuka & Oka (1996), L = 0.146 m, at
the left of a 4L-wide open tank.
marrone: the 2H-wide, H-high column (H = 0.6 m) in a 5.366H-long tank (Marrone et al. 2011, Buchner 2002), with
pressure sensors P1 (y = 0.16 m) and P2 (y = 0.584 m) on the downstream wall: probes P1, P2 (p / (rho g H), the
mean pressure of the boundary elements over an assumed 90 mm sensor face) and t_star = t sqrt(g/H); metrics: P1
first-peak time and magnitude errors against Buchner's measurement, and the mean of P1 over t* in [3, 5.5]. The lattice is aligned with the wall vertices (first row at dx from the walls),
so the simulated column is L_eff = (n + 1/2) dx wide with n = round(L/dx - 1/2); results are made dimensionless
with L_eff. probes.csv: t, front (surge-front distance from the upstream wall: the largest x of the particles
within max(0.1 L_eff, 2 dx) of the floor, m), T = t sqrt(2g/L_eff), Z = front/L_eff. summary.json metrics: RMS of Z against
each reference over its points with T <= 3 (the front position interpolated at the measured T).
"""
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))
from _water_column import G, RHO0, aligned, water_scene  # noqa: E402
from sphcouple.probes import Energies, MaxSpeed  # noqa: E402
from sphcouple.refdata import refdata_dir  # noqa: E402
from sphcouple.runner import case_arguments, run_case  # noqa: E402
from sphcouple.walls.geometry2d import WallGeometry  # noqa: E402
REFERENCES = {"koshizuka_oka": "koshizuka_oka_1996_surge_front_exp.csv",
              "martin_moyce": "martin_moyce_1952_surge_a2.25in_n2_2.csv"}
SENSORS = {"P1": 0.16, "P2": 0.584}  # heights on the downstream wall, m (Marrone et al. 2011 layout, H = 0.6)
SENSOR_HALF_HEIGHT = 0.045  # averaged over +-45 mm: an assumed 90 mm sensor face (not given in refdata)


class WallSensors:
    """`P1`, `P2`: mean pressure of the downstream-wall elements over each sensor face, over rho g H; `t_star`."""

    def __init__(self, elements, H):
        self.elements, self.H = elements, H

    def sample(self, sim):
        """Return the sensor pressures."""
        out = {"t_star": sim.t * math.sqrt(G / self.H)}
        for name, e in self.elements.items():
            out[name] = float(sim.fluid.walls.ep[e].mean()) / (RHO0 * G * self.H)
        return out


class SurgeFront:
    """`front` (largest x of the particles near the floor), `T`, `Z` (dimensionless with L_eff)."""

    def __init__(self, L, dx):
        self.L = L
        self.band = max(0.1 * L, 2.0 * dx)  # at least two particle rows, so one lifted particle is no jump

    def sample(self, sim):
        """Return the front position and its dimensionless forms."""
        x, y = sim.positions[:, 0], sim.positions[:, 1]
        front = float(x[y < self.band].max())
        return {"front": front, "T": sim.t * math.sqrt(2 * G / self.L), "Z": front / self.L}


def build(dx, L=0.146, **options):
    """The dam-break scene (column layout) and L_eff, H_eff; options go to `water_scene`."""
    (_, L_eff), (_, H_eff) = aligned(L, dx), aligned(2 * L, dx)
    geo = WallGeometry().add_open_tank((0.0, 0.0), (4 * L_eff, 3 * L_eff), dx).finish()
    scene = water_scene(geo, dx, L_eff, H_eff, [MaxSpeed(), Energies(), SurgeFront(L_eff, dx)],
                        u_max=math.sqrt(2 * G * H_eff), **options)
    return scene, L_eff, H_eff


def build_marrone(dx, H=0.6, **options):
    """The Marrone/Buchner dam break: column 2H x H at the left of a 5.366H-long tank, sensors on the right wall."""
    (_, W_eff), (_, H_eff) = aligned(2 * H, dx), aligned(H, dx)
    length = 5.366 * H
    geo = WallGeometry().add_open_tank((0.0, 0.0), (length, 2.0 * H), dx).finish()
    right = np.flatnonzero(np.abs(geo.centres[:, 0] - length) < 1e-9 * length)
    sensors = {name: right[np.abs(geo.centres[right, 1] - y) <= max(SENSOR_HALF_HEIGHT, 0.5 * dx)]
               for name, y in SENSORS.items()}
    scene = water_scene(geo, dx, W_eff, H_eff, [MaxSpeed(), Energies(), SurgeFront(H_eff, dx),
                                                WallSensors(sensors, H_eff)], u_max=math.sqrt(2 * G * H_eff),
                        **options)
    return scene, W_eff, H_eff


def read_series(filename, column=1):
    """(first column, column `column`) of a refdata CSV: '#' comment lines, then a header line, then numbers."""
    lines = [ln for ln in (refdata_dir() / filename).read_text().splitlines() if ln.strip() and not ln.startswith("#")]
    data = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])
    return data[:, 0], data[:, column]


def sensor_metrics(sim):
    """P1 first peak (largest value before t* = 4): time and magnitude errors against Buchner (2002)."""
    ts, p1 = np.asarray(sim.probe_history["t_star"]), np.asarray(sim.probe_history["P1"])
    te, pe = read_series("buchner2002_dambreak_pressure_P1_exp.csv")
    win_s, win_e = ts < 4.0, te < 4.0
    i, j = np.argmax(np.where(win_s, p1, -np.inf)), np.argmax(np.where(win_e, pe, -np.inf))
    plateau_s, plateau_e = (ts >= 3.0) & (ts <= 5.5), (te >= 3.0) & (te <= 5.5)
    out = {"P1_peak_t_star": float(ts[i]), "P1_peak": float(p1[i]), "P1_peak_t_star_exp": float(te[j]),
           "P1_peak_exp": float(pe[j]), "P1_peak_time_error": float(ts[i] - te[j]),
           "P1_peak_relative_error": float(p1[i] / pe[j] - 1.0)}
    if plateau_s.any():
        mean_s, mean_e = float(p1[plateau_s].mean()), float(pe[plateau_e].mean())
        out.update(P1_plateau=mean_s, P1_plateau_exp=mean_e, P1_plateau_relative_error=mean_s / mean_e - 1.0)
    return out


def plot_sensors(sim, path):
    """P1 against time beside Buchner's measurement and Marrone's delta-SPH."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    te, pe = read_series("buchner2002_dambreak_pressure_P1_exp.csv")
    ax.plot(te, pe, "k.", ms=3, label="Buchner 2002 (experiment)")
    for col, label in ((2, "Marrone 2011, H/dx = 40"), (4, "Marrone 2011, H/dx = 80"), (3, "Marrone 2011, H/dx = 320")):
        tm, pm = read_series("marrone2011_dambreak_pressure_P1_deltaSPH.csv", col)
        ax.plot(tm, pm, "-", lw=0.8, label=label)
    ax.plot(sim.probe_history["t_star"], sim.probe_history["P1"], "r-", lw=1.2,
            label=f"sphcouple, H/dx = {0.6 / sim.fluid.dx:.0f}")
    ax.set_xlabel("t sqrt(g/H)")
    ax.set_ylabel("P1 / (rho g H)")
    ax.set_xlim(1.5, 7)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def read_reference(name):
    """(T, Z) arrays of a reference front series."""
    return read_series(REFERENCES[name])


def metrics(sim):
    """RMS of Z against each reference over T <= 3 (absolute, and relative to the measured Z)."""
    T = np.asarray(sim.probe_history["T"])
    Z = np.asarray(sim.probe_history["Z"])
    out = {}
    for name in REFERENCES:
        Tr, Zr = read_reference(name)
        keep = (Tr <= 3.0) & (Tr <= T.max())
        Zs = np.interp(Tr[keep], T, Z)
        out[f"front_rms_{name}"] = float(np.sqrt(np.mean((Zs - Zr[keep]) ** 2)))
        out[f"front_rms_relative_{name}"] = float(np.sqrt(np.mean(((Zs - Zr[keep]) / Zr[keep]) ** 2)))
        out[f"front_points_{name}"] = int(keep.sum())
    return out


def plot(sim, path):
    """Front position against the experiments."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(sim.probe_history["T"], sim.probe_history["Z"], "-", label=f"sphcouple, dx = {sim.fluid.dx:g} m")
    for name, marker in zip(REFERENCES, "os"):
        Tr, Zr = read_reference(name)
        ax.plot(Tr, Zr, marker, mfc="none", label=name.replace("_", " & ").title())
    ax.set_xlabel("T = t sqrt(2g/L)")
    ax.set_ylabel("Z = front / L")
    ax.set_xlim(0, 3.5)
    ax.set_ylim(1, 4.2)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None):
    parser = case_arguments(__doc__.splitlines()[0], t_end=0.3, dx=0.146 / 20)
    parser.add_argument("--layout", choices=["column", "marrone"], default="column")
    parser.add_argument("--no-plot", action="store_true")
    a = parser.parse_args(argv)
    out = Path(a.out or "runs/dam_break")
    if a.layout == "marrone":
        return main_marrone(a, out)
    scene, L_eff, H_eff = build(a.dx)
    sim = scene.build()
    params = dict(scene.describe(), layout=a.layout, L=L_eff, H=H_eff, L_nominal=0.146, g=G)
    summary = run_case(sim, case="dam_break", parameters=params, t_end=a.t_end, out=out,
                       probe_every=a.probe_every or a.t_end / 150, snapshot_every=a.snapshot_every or a.t_end / 10,
                       progress=False if a.quiet else None, metrics=metrics,
                       checkpoint_every=a.checkpoint_every, restart=a.restart)
    if not a.no_plot:
        plot(sim, out / "dam_break_front.png")
    m = summary["metrics"]
    print(f"dam_break column dx={a.dx:g} L_eff={L_eff:.4f}: front RMS (Z) Koshizuka-Oka "
          f"{m['front_rms_koshizuka_oka']:.3f} ({100 * m['front_rms_relative_koshizuka_oka']:.1f}%), Martin-Moyce "
          f"{m['front_rms_martin_moyce']:.3f} ({100 * m['front_rms_relative_martin_moyce']:.1f}%), "
          f"wall {summary['wall_seconds']:.1f} s -> {out}")
    return summary


def main_marrone(a, out):
    """The marrone layout: run, sensors, metrics, plot."""
    scene, W_eff, H_eff = build_marrone(a.dx)
    sim = scene.build()
    params = dict(scene.describe(), layout="marrone", L=W_eff, H=H_eff, H_nominal=0.6, g=G, sensors=SENSORS)
    summary = run_case(sim, case="dam_break", parameters=params, t_end=a.t_end, out=out,
                       probe_every=a.probe_every or 0.002, snapshot_every=a.snapshot_every or a.t_end / 10,
                       progress=False if a.quiet else None, metrics=sensor_metrics,
                       checkpoint_every=a.checkpoint_every, restart=a.restart)
    if not a.no_plot:
        plot_sensors(sim, out / "dam_break_P1.png")
    m = summary["metrics"]
    print(f"dam_break marrone dx={a.dx:g} H/dx={H_eff / a.dx:.0f}: P1 peak {m['P1_peak']:.3f} at t*={m['P1_peak_t_star']:.3f} "
          f"(exp {m['P1_peak_exp']:.3f} at {m['P1_peak_t_star_exp']:.3f}: {100 * m['P1_peak_relative_error']:+.1f}%, "
          f"dt* {m['P1_peak_time_error']:+.3f}), wall {summary['wall_seconds']:.1f} s -> {out}")
    return summary


if __name__ == "__main__":
    main()

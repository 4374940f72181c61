"""3-D dam break with a box obstacle (SPHERIC test 2, MARIN; Kleefsman et al. 2005) between 3-D USAW walls.

    python cases/dam_break_3d.py --dx 0.0556 --t-end 6 --out runs/dam_break_3d

Tank 3.22 x 1 x 1 m (x from the downstream wall, z up), open at the top; the water column x in [1.992, 3.22],
0.55 m high, at rest with hydrostatic pressure, released at t = 0 (the gate is gone); a box 0.161 x 0.403 x
0.161 m on the floor at x in [0.6635, 0.8245], centred across the tank. rho0 = 1000, nu = 1e-6, delta-SPH 0.1,
c0 = 10 sqrt(2 g H). The box stands on the floor: the floor is four rectangles round its footprint and the box
five faces (no bottom), so no wall lies inside it; it must be at least 2h thick (`walls.thickness`). The water
is a cubic lattice at dx from the walls (the column is (n + 1/2) dx high and its width across the tank is that
of the lattice; its length along x is (m + 1/2) dx, m columns from the upstream wall), packed against the walls.
A particle about to come within dx/4 of a wall stops approaching it (`WallSystem(min_distance=0.25)`,
`walls.keep_out`): without it, at dx = 1/18, the thin sheet running along a side wall past the box leaked
through that wall from t = 0.72 s (docs/walls.md).
Probes: `H1_h` ... `H4_h` (water heights at the experiment's gauges, `HeightGauge`: where the kernel support
falls through 1/2 along the vertical), `P1_p` ... `P8_p` (pressure at the experiment's sensors on the box:
P1-P4 on its upstream face, P5-P8 on its top, 0.176 m from one side; the element pressure there).
The scene's domain is the tank's footprint with no ceiling (`Scene(domain=...)`): a particle that leaves it is
removed (it would fall without end, and its speed would set the time step), and where it left tells how.
summary.json metrics: `particles_lost` (through a wall: removed below the tank's top, or inside the box),
`particles_over_top` (removed above the tank's top: splash that left the open tank, as water can leave the
experiment's), `wall_stops` (how many times `keep_out` stopped a particle), for each gauge and sensor the RMS
error against the measurement over the run (`H1_rms_error` in m, `P1_rms_error` in Pa; the measurement
interpolated at the probe times), and the first impact's peak on P1 (`P1_peak`, `P1_peak_time`) beside the
measured one (`P1_peak_exp`, `P1_peak_time_exp`).
"""
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))
from _water_column import G, RHO0, aligned  # noqa: E402
from sphcouple import (Box, DensityDiffusion, Gravity, HeightGauge, LaminarViscosity, Packing, PointProbe,  # noqa: E402
                       Scene, SurfaceGeometry, WallSystem)
from sphcouple.probes import Energies, MaxSpeed  # noqa: E402
from sphcouple.refdata import refdata_dir  # noqa: E402
from sphcouple.runner import case_arguments, check_resolution, command_line, run_case, run_options  # noqa: E402

TANK = (3.22, 1.0, 1.0)
GATE, COLUMN_HEIGHT = 1.992, 0.55
BOX_LOWER, BOX_UPPER = (0.6635, 0.2985, 0.0), (0.8245, 0.7015, 0.161)
GAUGES = {"H1": (0.496, 0.5), "H2": (0.992, 0.5), "H3": (1.488, 0.5), "H4": (2.638, 0.5)}
SENSOR_Y = BOX_LOWER[1] + 0.176
SENSORS = {**{f"P{i + 1}": (BOX_UPPER[0], SENSOR_Y, z) for i, z in enumerate((0.021, 0.061, 0.101, 0.141))},
           **{f"P{i + 5}": (x, SENSOR_Y, BOX_UPPER[2]) for i, x in enumerate((0.8035, 0.7635, 0.7235, 0.6835))}}
DATA = "kleefsman2005_spheric_test2_exp.csv"


def walls(dx):
    """The tank's four sides, its floor round the box's footprint, and the box's four sides and top."""
    geo = SurfaceGeometry()
    L, B, T = TANK
    ex, ey, ez = np.eye(3)
    # tank sides, normals into the tank (edge_u x edge_v points inwards: fluid on the "normal" side)
    geo.add_rectangle((0, 0, 0), B * ey, T * ez, dx, name="downstream")
    geo.add_rectangle((L, 0, 0), T * ez, B * ey, dx, name="upstream")
    geo.add_rectangle((0, 0, 0), T * ez, L * ex, dx, name="side_y0")
    geo.add_rectangle((0, B, 0), L * ex, T * ez, dx, name="side_y1")
    (x0, y0, _), (x1, y1, zt) = BOX_LOWER, BOX_UPPER
    for corner, u, v in (((0, 0, 0), x0 * ex, B * ey), ((x1, 0, 0), (L - x1) * ex, B * ey),
                         ((x0, 0, 0), (x1 - x0) * ex, y0 * ey), ((x0, y1, 0), (x1 - x0) * ex, (B - y1) * ey)):
        geo.add_rectangle(corner, u, v, dx, name="floor")
    w, d, hgt = (x1 - x0) * ex, (y1 - y0) * ey, zt * ez
    for corner, u, v in (((x0, y0, 0), hgt, d), ((x1, y0, 0), d, hgt), ((x0, y0, 0), w, hgt),
                         ((x0, y1, 0), hgt, w), ((x0, y0, zt), w, d)):
        geo.add_rectangle(corner, u, v, dx, name="box")
    return geo.finish()


MIN_DISTANCE = 0.25  # in dx: `walls.keep_out` (module docstring)


def build(dx=1.0 / 18, packing="default"):
    """The scene and the column's effective height."""
    rows, H = aligned(COLUMN_HEIGHT, dx)
    geo = walls(dx)
    box_elements = np.array([n == "box" for n in geo.names])[geo.wall_id]
    scene = Scene(3, dx, rho0=RHO0, u_max=math.sqrt(2 * G * H), gravity=Gravity((0.0, 0.0, -G)),
                  viscosity=LaminarViscosity(1e-6), density_diffusion=DensityDiffusion(0.1),
                  walls=WallSystem(geo, min_distance=MIN_DISTANCE),
                  packing=Packing() if packing == "default" else packing,
                  probes=[MaxSpeed(), Energies(), HeightGauge(GAUGES, 0.0, TANK[2]), PointProbe(SENSORS)],
                  domain=Box((0.0, 0.0, 0.0), (TANK[0], TANK[1], math.inf)))
    length = aligned(TANK[0] - GATE, dx)[1]  # columns at dx .. from the upstream wall
    scene.add_fluid(Box((TANK[0] - length, 0.5 * dx, 0.5 * dx), (TANK[0] - 0.5 * dx, TANK[1] - 0.5 * dx, H)),
                    pressure=lambda x: RHO0 * G * (H - x[:, 2]), lattice="square")
    return scene, {"H": H, "length": length, "rows": rows, "box_elements": int(box_elements.sum())}


def measured():
    """{column: (t, values)} of the MARIN measurements (H in m, P in Pa)."""
    lines = [ln for ln in (refdata_dir() / DATA).read_text().splitlines() if ln.strip() and not ln.startswith("#")]
    names = lines[0].split(",")
    data = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])
    return {k: (data[:, 0], data[:, i]) for i, k in enumerate(names) if k != "t"}


def escapes(sim):
    """(particles lost through a wall: removed below the tank's top or inside the box now, particles removed above
    the top: over the open tank's rim)."""
    _, _, gone = sim.domain.removed_at()
    over_top = int(np.count_nonzero(gone[:, 2] > TANK[2]))
    in_box = int(np.count_nonzero(Box(BOX_LOWER, BOX_UPPER).contains(sim.positions)))
    return gone.shape[0] - over_top + in_box, over_top


def metrics(sim):
    """Particles lost; RMS error of every gauge and sensor against the measurement; P1's first peak."""
    lost, over_top = escapes(sim)
    out = {"particles_lost": lost, "particles_over_top": over_top, "wall_stops": int(sim.fluid.walls.stops[0])}
    hist = {k: np.asarray(v) for k, v in sim.probe_history.items()}
    t = hist["t"]
    ref = measured()
    for name in (*GAUGES, *SENSORS):
        key = f"{name}_h" if name in GAUGES else f"{name}_p"
        te, ve = ref[name]
        inside = t <= te[-1]
        error = hist[key][inside] - np.interp(t[inside], te, ve)
        error = error[np.isfinite(error)]
        out[f"{name}_rms_error"] = float(np.sqrt(np.mean(error**2))) if error.size else None
    te, pe = ref["P1"]
    first = te < 1.0  # the first impact on the box's face (0.39-0.45 s in the experiment)
    out["P1_peak_exp"], out["P1_peak_time_exp"] = float(pe[first].max()), float(te[first][np.argmax(pe[first])])
    early = t < 1.0
    if early.any():
        p1 = np.nan_to_num(hist["P1_p"][early], nan=-np.inf)
        out["P1_peak"], out["P1_peak_time"] = float(p1.max()), float(t[early][np.argmax(p1)])
    return out


def plot(sim, path):
    """H1-H4 and P1, P3, P5, P7 against time beside the measurements."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    hist = {k: np.asarray(v) for k, v in sim.probe_history.items()}
    ref = measured()
    fig, axes = plt.subplots(2, 4, figsize=(14, 6), sharex=True)
    for ax, name in zip(axes.ravel(), ("H1", "H2", "H3", "H4", "P1", "P3", "P5", "P7")):
        key, unit, scale = (f"{name}_h", "m", 1.0) if name in GAUGES else (f"{name}_p", "kPa", 1e-3)
        te, ve = ref[name]
        ax.plot(te, ve * scale, "k-", lw=0.6, label="MARIN (Kleefsman et al. 2005)")
        ax.plot(hist["t"], hist[key] * scale, "r-", lw=1.0, label=f"sphcouple, dx = {sim.fluid.dx:.4g} m")
        ax.set_title(name, fontsize=9)
        ax.set_ylabel(unit)
        ax.set_xlim(0.0, max(hist["t"][-1], 0.1))
    for ax in axes[1]:
        ax.set_xlabel("t (s)")
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


MIN_SPACINGS = 9  # over the column's height


def main(argv=None):
    parser = case_arguments(__doc__.splitlines()[0], name="dam_break_3d", t_end=6.0, dx=1.0 / 18)
    parser.add_argument("--no-plot", action="store_true")
    a = parser.parse_args(argv)
    check_resolution(parser, "--dx", a.dx, length=COLUMN_HEIGHT, minimum=MIN_SPACINGS, what="the column's height")
    scene, geom = build(a.dx)
    sim = scene.build()
    params = dict(scene.describe(), tank=TANK, gate=GATE, H=geom["H"], length=geom["length"], box=(BOX_LOWER, BOX_UPPER), gauges=GAUGES,
                  sensors=SENSORS, g=G)
    summary = run_case(sim, **run_options(a), case="dam_break_3d", parameters=params,
                       probe_every=a.probe_every or 0.005, snapshot_every=a.snapshot_every or a.t_end / 30,
                       metrics=metrics,
                       plots=None if a.no_plot else lambda s, w: plot(s, w.add_file("dam_break_3d_gauges.png")))
    if summary["status"] == "complete":
        m = summary["metrics"]
        heights = " ".join(f"{k} {100 * m[f'{k}_rms_error']:.1f} cm" for k in GAUGES if m[f"{k}_rms_error"] is not None)
        print(f"dam_break_3d dx={a.dx:.4g}: lost={m['particles_lost']}, over the top={m['particles_over_top']}, height RMS {heights}; P1 peak "
              f"{m.get('P1_peak', float('nan')) / 1e3:.2f} kPa at {m.get('P1_peak_time', float('nan')):.3f} s (exp "
              f"{m['P1_peak_exp'] / 1e3:.2f} at {m['P1_peak_time_exp']:.3f}), wall {summary['wall_seconds']:.0f} s "
              f"-> {a.out}")
    return summary


if __name__ == "__main__":
    command_line(main)

"""Dam break through an elastic gate (Antoci, Gallati & Sibilla 2007): two-way SPH-FE coupling.

    python cases/flexible_gate.py [--dx 0.002] [--t-end 0.4] [--coupling implicit|explicit] [--out runs/flexible_gate]

Geometry and material as in the reference data (sphcouple/data/refdata, CSV headers of antoci2007_gate_tip_*): a
water column 0.1 m wide and 0.14 m high at the left of a tank 0.2 m long, held by a rubber gate 0.079 m long and
0.005 m thick (rho = 1100 kg/m3, E = 11.96 MPa (`--gate-E`, Pa), nu = 0.4) clamped at its top to a rigid plate
that holds the water
above it. The tank's walls are 0.3 m high instead of the set-up's 0.15 m: the jet under the gate runs up the
downstream wall and would leave a 0.15 m tank (free-falling particles then set the time step); the splash stays
downstream, far from the gate, in 0.4 s. The gate's free end is `--clearance` (default dx/2) above the floor, so that the gate's and the
floor's boundary elements do not overlap. Water: rho = 1000 kg/m3, nu = 1e-6 m2/s, g = 9.81 m/s2,
c0 = 10 sqrt(2 g 0.14), delta-SPH 0.1, Wendland C2 at h/dx 1.3, hexagonal lattice packed against the walls.
Gate: St Venant-Kirchhoff (large rotations), plane strain, P2 triangles on a 2 x 16 grid (`--gate-cells`),
generalised-alpha (rho_inf 0: the mesh's high modes, which the fluid would see as wall jitter, are annihilated;
the gate's first mode, about 15 Hz, is untouched at omega dt_c ~ 0.02) with the coupling window as its step. At
rho_inf 0.5 the light gate's force alternates from window to window (a mode near 1.4 kHz, omega dt_c ~ 1.7):
the largest second difference after 0.01 s is 26% of the mean force against 10% at 0, and the implicit windows
take 3.33 fluid passes instead of 3.03 (the rubber gate 2.55 instead of 2.37, with the same tip RMS; both at
tolerance 1e-4).

Coupling (`interface.StructureCoupling`, docs/interface.md): `implicit` (default: fixed-point iterations per window
with IQN-ILS keeping the last 8 windows' columns behind a QR filter of 1e-2, or `--relaxation aitken`, to a
relative tolerance `--tolerance` 1e-2 of the window's motion: the tip RMS and the work balance of 1e-4, with 1.82
fluid passes a window instead of 2.30, docs/interface.md) or `explicit` (staggered: the fluid on the
structure's predicted motion, then the structure with the fluid's mean forces); `--density-factor 0.1` gives the
light-gate variant. Writes fields.h5/.xdmf (particles, wall elements, the gate's mesh) and flexible_gate_tip.png.

probes.csv: t, tip_x, tip_y (displacement of the gate's free end at its downstream corner, m: the point the
reference data's source script tracks, the particle of largest x and smallest y of the gate), mid_x, mid_y (the
free end's midpoint), particles_in_gate (fluid
particles inside the deformed gate: crossings), and the coupling's balance columns (interface.structure_coupling).
summary.json metrics: RMS of tip_x and tip_y (and of mid_x, mid_y) against the measured points (interpolated at the
measured times),
beside the same RMS of the three published codes (refdata), the balance residuals and the work agreement.
"""
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))
from _water_column import G, RHO0, water_scene  # noqa: E402
from fem import GeneralizedAlpha, Newmark, Structure, StVenantKirchhoff  # noqa: E402
from fem.mesh import rectangle  # noqa: E402
from interface import StructureCoupling  # noqa: E402
from sphcouple.probes import Energies, MaxSpeed  # noqa: E402
from sphcouple.refdata import refdata_dir  # noqa: E402
from sphcouple.runner import (case_arguments, check_resolution, command_line, metric_text, positive,  # noqa: E402
                              run_case, run_options)
from sphcouple.walls.geometry2d import WallGeometry  # noqa: E402

WATER_WIDTH, WATER_HEIGHT = 0.1, 0.14
TANK_LENGTH, TANK_HEIGHT = 0.2, 0.3     # refdata: 0.2 x 0.15; walls raised to keep the splash (docstring)
GATE_LENGTH, GATE_THICKNESS = 0.079, 0.005
GATE_RHO, GATE_E, GATE_NU = 1100.0, 11958923.292, 0.4   # refdata CSV headers (Ng et al. 2020's set-up)
PLATE_TOP = 0.16                                        # the rigid plate above the gate reaches above the water
CODES = {"khayyer2018_isph_sph": "Khayyer 2018 ISPH-SPH", "yang2012_sph_fem": "Yang 2012 SPH-FEM",
         "ng2020_sph_vcpm": "Ng 2020 SPH-VCPM"}


class GateProbe:
    """`tip_x`, `tip_y`: displacement of the free end's downstream corner; `mid_x`, `mid_y`: of its midpoint;
    `particles_in_gate`: fluid particles inside the deformed gate (its wetted outline closed along the clamp)."""

    def __init__(self, coupling, corner, mid):
        self.coupling, self.points = coupling, np.asarray([corner, mid], dtype=float)

    def sample(self, sim):
        """Return the tip displacement and the crossing count."""
        from matplotlib.path import Path as Polygon

        w = self.coupling.wetted
        (ux, uy), (mx, my) = w.displacement_at(self.points)
        pts = w.coordinates(self.coupling.k)                        # (facets, k + 1, 2), current positions
        outline = np.vstack([pts[:, :-1].reshape(-1, 2), pts[-1, -1:]])
        inside = Polygon(outline, closed=True).contains_points(sim.positions)
        return {"tip_x": float(ux), "tip_y": float(uy), "mid_x": float(mx), "mid_y": float(my),
                "particles_in_gate": int(inside.sum())}


def build(dx, coupling="implicit", window=None, relaxation="iqn-ils", density_factor=1.0, stiffness_factor=1.0,
          clearance=None, tank_length=TANK_LENGTH, rho_inf=0.0, tolerance=1e-2, max_iterations=30, plane="strain",
          path="linear", tank_height=TANK_HEIGHT, reuse_windows=8, iqn_filter=1e-2, gate_cells=(2, 16),
          **options):
    """(scene, coupling) of the gate case; `options` go to `water_scene`. `window` defaults to the
    fluid's CFL step at rest rounded to about 5 steps (the explicit scheme needs a window well below the
    gate's added-mass time); `stiffness_factor` and `density_factor` scale E and the gate's density (rigid
    limit and light-gate variants); `plane` is "strain" (a wide plate in cylindrical bending) or "stress";
    `reuse_windows` and `iqn_filter` are IQN-ILS's past windows and QR filter (`interface.schemes.IQNILS`),
    `tolerance` that of the implicit windows (`interface.StructureCoupling`);
    `rho_inf` is the generalised-alpha spectral radius (None: average-acceleration
    Newmark, which keeps the mesh's undamped high modes, seen by the fluid as wall jitter); `gate_cells` is the
    gate's grid (across, along) of P2 triangle pairs (static tip deflection under a uniform load 1.7% below the
    converged mesh's at 2 x 16, 0.5% at 4 x 32; 4 x 32 costs the explicit coupled step 12% instead of 7% at 2 mm)."""
    c = 0.5 * dx if clearance is None else clearance
    x0, x1, y0, y1 = WATER_WIDTH, WATER_WIDTH + GATE_THICKNESS, c, c + GATE_LENGTH
    mesh = rectangle(x0, x1, y0, y1, *gate_cells, "tri")
    mesh = mesh.with_boundaries({"wet": lambda x: x[1] < y1 - 1e-9 * GATE_LENGTH}, boundaries_only=True)
    material = StVenantKirchhoff.from_young(GATE_RHO * density_factor, GATE_E * stiffness_factor, GATE_NU, plane)
    gate = Structure(mesh, material, order=2, clamps=("top",), gravity=(0.0, -G))
    u_max = math.sqrt(2 * G * WATER_HEIGHT)
    if window is None:
        window = 5 * 0.25 * 1.3 * dx / (10 * u_max)
    integrator = (Newmark(gate, window, reuse_jacobian=True) if rho_inf is None
                  else GeneralizedAlpha(gate, window, rho_inf, reuse_jacobian=True))
    scheme = {"explicit": ("explicit", {}),
              "implicit": (relaxation, dict(tolerance=tolerance, max_iterations=max_iterations,
                                            **({"reuse_windows": reuse_windows, "filter": iqn_filter}
                                               if relaxation == "iqn-ils" else {})))}[coupling]
    link = StructureCoupling(gate.wetted("wet"), dx, window, integrator=integrator, scheme=scheme[0],
                             clamp=(0.5 * (x0 + x1), y1), path=path, **scheme[1])
    (chain, _), = link.wall_chains
    plate = np.array([(x1, PLATE_TOP), (x0, PLATE_TOP)])
    geo = (WallGeometry().add_open_tank((0.0, 0.0), (tank_length, tank_height), dx)
           .add_polyline(np.vstack([chain, plate]), dx, fluid_side="right", closed=True, name="gate").finish())
    probes = [MaxSpeed(), Energies(), GateProbe(link, (x1, y0), (0.5 * (x0 + x1), y0))]
    # the block starts dx/2 off the floor, the tank wall and the gate face: the vertex particles own that strip
    # (volume dx^2 gamma_v); a block flush with the walls overfills it and F_s/|s| comes out 5-9% above p_s
    scene = water_scene(geo, dx, WATER_WIDTH - 0.5 * dx, WATER_HEIGHT, probes, u_max=u_max,
                        coupling=link, **options)
    return scene, link


def read_series(name):
    """(t, value) of a refdata CSV: '#' comment lines, a header line, then numbers."""
    lines = [ln for ln in (refdata_dir() / name).read_text().splitlines() if ln.strip() and not ln.startswith("#")]
    data = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])
    return data[:, 0], data[:, 1]


def rms_against_experiment(t, values, axis):
    """RMS of a tip series (t, values) against the measured points of `axis` ('x' or 'y') within t's range."""
    te, ve = read_series(f"antoci2007_gate_tip_{axis}_displacement_experiment.csv")
    keep = (te >= t[0]) & (te <= t[-1])
    if not keep.any():  # a run too short to meet a measured point
        return math.nan, 0
    return float(np.sqrt(np.mean((np.interp(te[keep], t, values) - ve[keep]) ** 2))), int(keep.sum())


def metrics(sim):
    """Tip RMS against the experiment (ours and the published codes'), the balance residuals and the work."""
    h = {k: np.asarray(v) for k, v in sim.probe_history.items()}
    out = {}
    for axis in "xy":
        out[f"tip_{axis}_rms"], out[f"tip_{axis}_points"] = rms_against_experiment(h["t"], h[f"tip_{axis}"], axis)
        out[f"mid_{axis}_rms"] = rms_against_experiment(h["t"], h[f"mid_{axis}"], axis)[0]
        for code in CODES:
            tc, vc = read_series(f"antoci_gate_tip_{axis}_{code}.csv")
            out[f"tip_{axis}_rms_{code}"] = rms_against_experiment(tc, vc, axis)[0]
    scale = max(np.abs(h["fluid_force_x"]).max(), np.abs(h["fluid_force_y"]).max())
    out["balance_mesh_vs_fluid"] = float(max(np.abs(h["mesh_load_x"] - h["fluid_force_x"]).max(),
                                             np.abs(h["mesh_load_y"] - h["fluid_force_y"]).max()) / scale)
    out["balance_fluid_vs_walls"] = float(max(np.abs(h["fluid_force_x"] + h["wall_force_on_fluid_x"]).max(),
                                              np.abs(h["fluid_force_y"] + h["wall_force_on_fluid_y"]).max()) / scale)
    out["balance_moment"] = float(np.abs(h["moment_mesh"] - h["moment_fluid"]).max() / np.abs(h["moment_fluid"]).max())
    out["work_fluid"], out["work_structure"] = float(h["work_fluid"][-1]), float(h["work_structure"][-1])
    out["work_relative_difference"] = float(abs(h["work_fluid"][-1] - h["work_structure"][-1])
                                            / abs(h["work_structure"][-1]))
    out["particles_in_gate_max"] = int(h["particles_in_gate"].max())
    out.update(sim.coupling.report())  # fluid passes per window (mean, max) and the wall time shares
    return out


def plot(sim, path):
    """Tip x and y displacement against the experiment and the three published codes."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, axis in zip(axes, "xy"):
        te, ve = read_series(f"antoci2007_gate_tip_{axis}_displacement_experiment.csv")
        ax.plot(te, 1e3 * ve, "ko", mfc="none", label="Antoci 2007 (experiment)")
        for code, label in CODES.items():
            tc, vc = read_series(f"antoci_gate_tip_{axis}_{code}.csv")
            ax.plot(tc, 1e3 * vc, "--", lw=0.9, label=label)
        ax.plot(sim.probe_history["t"], 1e3 * np.asarray(sim.probe_history[f"tip_{axis}"]), "r-", lw=1.4,
                label=f"sphcouple, dx = {1e3 * sim.fluid.dx:g} mm")
        ax.set_xlabel("t (s)")
        ax.set_ylabel(f"tip {axis} displacement (mm)")
        ax.set_xlim(0, 0.4)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


MIN_SPACINGS = 10  # along the gate: its wetted faces need elements for the pressure to bend it


def main(argv=None):
    parser = case_arguments(__doc__.splitlines()[0], name="flexible_gate", t_end=0.4, dx=0.002)
    parser.add_argument("--coupling", choices=["explicit", "implicit"], default="implicit",
                        help="implicit (default: IQN-ILS iterations per window) or explicit (one pass)")
    parser.add_argument("--relaxation", choices=["iqn-ils", "aitken", "constant"], default="iqn-ils")
    parser.add_argument("--reuse-windows", type=int, default=8,
                        help="IQN-ILS: past windows kept in the Jacobian (default 8: 2.30 fluid passes a window "
                             "on the rubber gate at 2 mm and tolerance 1e-4, 3.00 on the light one; 3.7 and 8.0 "
                             "with none at rho_inf 0.5)")
    parser.add_argument("--iqn-filter", type=float, default=1e-2,
                        help="IQN-ILS: QR filter, columns nearly dependent on newer ones below it are dropped "
                             "(default 1e-2; with 1e-10 and 3 past windows the light gate is unstable)")
    parser.add_argument("--tolerance", type=positive, default=1e-2,
                        help="implicit: relative tolerance on the window's interface motion (default 1e-2)")
    parser.add_argument("--window", type=positive, default=None, help="coupling window, s (default: about 5 fluid steps)")
    parser.add_argument("--density-factor", type=positive, default=1.0, help="gate density factor (0.1: light gate)")
    parser.add_argument("--tank-height", type=positive, default=TANK_HEIGHT,
                        help=f"height of the tank's walls, m (default {TANK_HEIGHT}; the reference set-up's is 0.15)")
    parser.add_argument("--plane", choices=["strain", "stress"], default="strain",
                        help="2-D idealisation of the gate (default plane strain: a wide plate in cylindrical bending)")
    parser.add_argument("--gate-E", type=positive, default=GATE_E,  # Pa
                        help=f"the gate's Young's modulus, Pa (default {GATE_E:.6g}, the reference data's)")
    parser.add_argument("--rho-inf", type=float, default=0.0, help="generalised-alpha spectral radius (default 0)")
    parser.add_argument("--clearance", type=positive, default=None, help="gap under the gate's free end (default dx/2)")
    parser.add_argument("--gate-cells", type=int, nargs=2, default=(2, 16), metavar=("ACROSS", "ALONG"),
                        help="the gate's grid of P2 triangle pairs (default 2 16: 1.7%% stiff in static bending; "
                             "4 32: 0.5%%)")
    parser.add_argument("--no-plot", action="store_true")
    a = parser.parse_args(argv)
    check_resolution(parser, "--dx", a.dx, length=GATE_LENGTH, minimum=MIN_SPACINGS, what="the gate's length")
    if not 0.0 <= a.rho_inf <= 1.0:
        parser.error(f"--rho-inf {a.rho_inf:g} must lie in [0, 1] (the spectral radius at infinite frequency)")
    scene, link = build(a.dx, coupling=a.coupling, window=a.window, relaxation=a.relaxation,
                        density_factor=a.density_factor, clearance=a.clearance, rho_inf=a.rho_inf,
                        plane=a.plane, tank_height=a.tank_height, reuse_windows=a.reuse_windows,
                        iqn_filter=a.iqn_filter, tolerance=a.tolerance, stiffness_factor=a.gate_E / GATE_E,
                        gate_cells=tuple(a.gate_cells))
    sim = scene.build()
    params = dict(scene.describe(), water=[WATER_WIDTH, WATER_HEIGHT], rho_water=RHO0, g=G,
                  tank=[TANK_LENGTH, a.tank_height],
                  gate=dict(length=GATE_LENGTH, thickness=GATE_THICKNESS, rho=GATE_RHO * a.density_factor,
                            E=a.gate_E, nu=GATE_NU, plane=a.plane, model="St Venant-Kirchhoff, P2",
                            clearance=0.5 * a.dx if a.clearance is None else a.clearance, rho_inf=a.rho_inf,
                            cells=list(a.gate_cells)),
                  structure=link.structure.counts())
    summary = run_case(sim, **run_options(a), case="flexible_gate", parameters=params,
                       probe_every=a.probe_every or link.window, snapshot_every=a.snapshot_every or a.t_end / 20,
                       metrics=metrics,
                       plots=None if a.no_plot else lambda s, w: plot(s, w.add_file("flexible_gate_tip.png")))
    if summary["status"] == "complete":
        m = summary["metrics"]
        print(f"flexible_gate dx={a.dx:g} {a.coupling}: tip RMS x {metric_text(m['tip_x_rms'], '.1f', 1e3)} mm, y "
              f"{metric_text(m['tip_y_rms'], '.1f', 1e3)} mm (Yang 2012 {1e3 * m['tip_x_rms_yang2012_sph_fem']:.1f} / "
              f"{1e3 * m['tip_y_rms_yang2012_sph_fem']:.1f} mm); balance {m['balance_mesh_vs_fluid']:.1e} / "
              f"{m['balance_fluid_vs_walls']:.1e}, work {100 * m['work_relative_difference']:.2f}%, "
              f"crossings {m['particles_in_gate_max']}, wall {summary['wall_seconds']:.0f} s -> {a.out}")
    return summary


if __name__ == "__main__":
    command_line(main)

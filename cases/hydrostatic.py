"""Hydrostatic tank: water at rest in an open tank with USAW walls, 2-D or 3-D (a validation case of the walls).

    python cases/hydrostatic.py --dx 0.0125 --t-end 20 --out runs/hydrostatic
    python cases/hydrostatic.py --dim 3 --dx 0.025 --t-end 10 --out runs/hydrostatic_3d

Tank W = 2H wide (3-D: and --breadth B deep, default H/2, the vertical is z; --periodic-y: periodic along y
instead of walled, no vertical edges), water depth H = (n + 1/2) dx with n = round(H0/dx - 1/2) rows, the first row at dx from the
walls (vertex-aligned lattice); rho0 = 1000, g = 9.81, nu = 1e-6, delta-SPH 0.1, c0 = 10 sqrt(gH). The packed
state is settled (`Simulation.settle`, --settle s of damped pseudo-time, default 1) before t = 0.
summary.json metrics (at t_end unless said): particles_lost (outside the tank); pressure_error (largest
|p - rho0 g (H - y)| / (rho0 g H) over the particles below the surface layer, y < H - 3 dx),
pressure_error_median, and pressure_profile_error (the same for the mean pressure of each particle row, binned by
dx in y: the pressure along the depth; y stands for the vertical coordinate, z in 3-D); umax_over_sqrt_gH (now), peak_speed_over_sqrt_gH and peak_speed_time (the
largest speed after any step of the run, and when); bottom_force_ratio (sum of F_s on the bottom / (rho0 g H W))
and bottom_force_over_weight (/ the particles' weight); side_force_ratio (mean of both side walls /
(rho0 g H^2 B / 2), B = 1 in 2-D) and side_force_ratio_layer (/ (rho0 g H_f^2 B_f / 2) with H_f = H - dx/2: the fluid
particles fill [dx/2, H]; the vertex strip [0, dx/2] below them is weightless and its particles do not interact
with each other, so no horizontal force crosses it and the side walls carry the traction of the layer alone; in
3-D the same holds along the vertical edges, where the fluid fills [dx/2, B - dx/2]: B_f = B - dx);
corner_element_ratio (the lowest side-wall elements' -F_s . n_s / (rho0 g (H - y_s) |s|), mean of both sides: where
that strip's share is missing, docs/walls.md).
"""
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))
from _water_column import G, RHO0, aligned, water_scene  # noqa: E402
from sphcouple import Box  # noqa: E402
from sphcouple.probes import Energies, MaxSpeed, WallForces  # noqa: E402
from sphcouple.runner import (case_arguments, check_resolution, command_line, positive, run_case,  # noqa: E402
                              run_options)
from sphcouple.walls.geometry2d import WallGeometry  # noqa: E402
from sphcouple.walls.surface import SurfaceGeometry  # noqa: E402


def build(dx=0.025, depth=0.5, width=None, outline=None, dim=2, breadth=None, periodic_y=False, **options):
    """The tank scene and its geometry dict (H, W, B, element groups); `width` is W (default 2H); in 3-D
    (`dim` 3) `breadth` is B (y, default H/2, aligned with dx like the depth), and `periodic_y` replaces the walls
    y = 0, B by a periodic direction (a tank without vertical edges); `outline` (2-D), a function (W, height) ->
    the open tank's polyline points (left wall down, floor, right wall up; each edge one element), replaces the
    tank split into elements of about dx; options go to `water_scene`."""
    rows, H = aligned(depth, dx)
    W = 2.0 * H if width is None else width
    B = 1.0
    if dim == 3 and periodic_y:
        B = aligned(0.5 * H if breadth is None else breadth, dx)[1] + 0.5 * dx
        ex, ey, ez = np.eye(3)
        geo = (SurfaceGeometry().add_rectangle((0.0, 0.0, 0.0), W * ex, B * ey, dx)
               .add_rectangle((0.0, 0.0, 0.0), B * ey, 1.5 * H * ez, dx)
               .add_rectangle((W, 0.0, 0.0), 1.5 * H * ez, B * ey, dx).identify_periodic(1, 0.0, B).finish())
        block = (W - 0.5 * dx, B)
        options.update(lower=(0.5 * dx, 0.0, 0.5 * dx), periodic=Box((-H, 0.0, -H), (W + H, B, 2.5 * H)),
                       periodic_axes=(1,))
    elif dim == 3:
        B = aligned(0.5 * H if breadth is None else breadth, dx)[1] + 0.5 * dx
        geo = SurfaceGeometry().add_open_tank((0.0, 0.0, 0.0), (W, B, 1.5 * H), dx).finish()
        block = (W - 0.5 * dx, B - 0.5 * dx)
    elif outline is None:
        geo = WallGeometry().add_open_tank((0.0, 0.0), (W, 1.5 * H), dx).finish()
        block = W - 0.5 * dx
    else:
        geo = WallGeometry().add_polyline(outline(W, 1.5 * H), 1.5 * H + W).finish()
        block = W - 0.5 * dx
    c = geo.centres
    groups = {"bottom": np.abs(c[:, -1]) < 1e-9 * W, "left": np.abs(c[:, 0]) < 1e-9 * W,
              "right": np.abs(c[:, 0] - W) < 1e-9 * W}
    scene = water_scene(geo, dx, block, H, [MaxSpeed(), Energies(), WallForces(groups)],
                        u_max=math.sqrt(G * H), **options)
    return scene, {"H": H, "W": W, "B": B, "rows": rows, "groups": groups, "periodic_y": bool(dim == 3 and periodic_y)}


def metrics(sim, geom):
    """The named results (summary.json `metrics`) of the tank (see the module docstring)."""
    H, W, B, dx = geom["H"], geom["W"], geom["B"], sim.fluid.dx
    dim = sim.fluid.dim
    x, y = sim.positions[:, 0], sim.positions[:, -1]
    lost = (x < 0) | (x > W) | (y < 0)
    if dim == 3:
        lost |= (sim.positions[:, 1] < 0) | (sim.positions[:, 1] > B)
    lost = int(np.count_nonzero(lost))
    below = y < H - 3 * dx
    dev = (sim.pressure[below] - RHO0 * G * (H - y[below])) / (RHO0 * G * H)
    rows = np.floor(y[below] / dx).astype(np.int64)
    per_row = np.bincount(rows)
    filled = per_row > 0
    profile = np.bincount(rows, weights=dev)[filled] / per_row[filled]
    F = sim.fluid.walls.force
    bottom = -F[geom["groups"]["bottom"], dim - 1].sum()
    side = 0.5 * (-F[geom["groups"]["left"], 0].sum() + F[geom["groups"]["right"], 0].sum())
    corner = 0.5 * (-_lowest_x(sim, geom["groups"]["left"], H) + _lowest_x(sim, geom["groups"]["right"], H))
    weight = sim.fluid.mass.sum() * G
    B_f = B - dx if dim == 3 and not geom["periodic_y"] else B  # the layer's breadth: [dx/2, B - dx/2] in 3-D
    sqrt_gH = math.sqrt(G * H)
    return {"particles_lost": lost, "pressure_error": float(np.abs(dev).max()),
            "pressure_error_median": float(np.median(np.abs(dev))),
            "pressure_profile_error": float(np.abs(profile).max()),
            "umax_over_sqrt_gH": sim.fluid.max_speed() / sqrt_gH,
            "peak_speed_over_sqrt_gH": sim.peak_speed / sqrt_gH, "peak_speed_time": sim.peak_speed_time,
            "bottom_force_ratio": float(bottom / (RHO0 * G * H * W * B)),
            "bottom_force_over_weight": float(bottom / weight),
            "side_force_ratio": float(side / (0.5 * RHO0 * G * H**2 * B)),
            "side_force_ratio_layer": float(side / (0.5 * RHO0 * G * (H - 0.5 * dx) ** 2 * B_f)),
            "corner_element_ratio": float(corner)}


def _lowest_x(sim, group, H):
    """F_s,x / (rho0 g (H - y_s) |s|) of the lowest elements of `group` (a side wall; |s| its length or area),
    summed over the lowest row (3-D)."""
    walls = sim.fluid.walls
    up = walls.dim - 1
    idx = np.flatnonzero(group)
    low = idx[walls.ecen[idx, up] <= walls.ecen[idx, up].min() + 1e-9 * H]
    measure = walls.geometry.measures[low]
    return walls.force[low, 0].sum() / (RHO0 * G * ((H - walls.ecen[low, up]) * measure).sum())


MIN_ROWS = 10  # particle rows over the water depth


def main(argv=None):
    parser = case_arguments(__doc__.splitlines()[0], name="hydrostatic", t_end=2.0, dx=0.025)
    parser.add_argument("--depth", type=positive, default=0.5, help="target water depth H0, m")
    parser.add_argument("--dim", type=int, choices=(2, 3), default=2, help="2-D or 3-D tank")
    parser.add_argument("--breadth", type=positive, default=None, help="3-D: tank breadth B (y), m (default H/2)")
    parser.add_argument("--periodic-y", action="store_true",
                        help="3-D: no walls at y = 0, B but a periodic direction (a tank without vertical edges; "
                             "B must hold 2.5 kernel supports)")
    parser.add_argument("--settle", type=float, default=1.0,
                        help="damped relaxation before t = 0, s of pseudo-time (velocities damped with a time of "
                             "SETTLE/25; 0: none): the free-surface band, which packing leaves in place, adjusts "
                             "there instead of in the run (20 rows: largest speed 2.4%% of sqrt(gH) at t = 0.06 s "
                             "without it, 0.28%% with 1 s)")
    a = parser.parse_args(argv)
    if not (math.isfinite(a.settle) and a.settle >= 0):
        parser.error(f"--settle {a.settle:g} must be a finite time >= 0 (0: no settling)")
    check_resolution(parser, "--dx", a.dx, length=a.depth, minimum=MIN_ROWS, what="the water depth")
    if a.dim == 3:
        check_resolution(parser, "--dx", a.dx, length=a.breadth or 0.5 * a.depth, minimum=4,
                         what="the tank breadth")
    if a.periodic_y and a.dim != 3:
        parser.error("--periodic-y is for a 3-D tank (--dim 3)")
    scene, geom = build(dx=a.dx, depth=a.depth, dim=a.dim, breadth=a.breadth, periodic_y=a.periodic_y)
    sim = scene.build()
    if a.settle > 0 and a.restart is None:
        sim.settle(a.settle, a.settle / 25)
    params = dict(scene.describe(), H=geom["H"], W=geom["W"], rows=geom["rows"], g=G, settle=a.settle)
    if a.dim == 3:
        params.update(B=geom["B"], periodic_y=geom["periodic_y"])
    summary = run_case(sim, **run_options(a), case="hydrostatic", parameters=params,
                       probe_every=a.probe_every or a.t_end / 100, snapshot_every=a.snapshot_every or a.t_end / 10,
                       metrics=lambda s: metrics(s, geom))
    if summary["status"] == "complete":
        m = summary["metrics"]
        print(f"hydrostatic {a.dim}-D dx={a.dx} H={geom['H']:.4f}: lost={m['particles_lost']} "
              f"p_err={100 * m['pressure_error']:.2f}% (median {100 * m['pressure_error_median']:.2f}%, "
              f"profile {100 * m['pressure_profile_error']:.2f}%) umax={100 * m['umax_over_sqrt_gH']:.2f}% "
              f"(peak {100 * m['peak_speed_over_sqrt_gH']:.2f}% at t={m['peak_speed_time']:.3g}) sqrt(gH) "
              f"bottom/weight={m['bottom_force_over_weight']:.4f} side={m['side_force_ratio']:.4f} "
              f"(layer {m['side_force_ratio_layer']:.4f}) -> {a.out}")
    return summary


if __name__ == "__main__":
    command_line(main)

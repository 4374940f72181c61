"""The SPH-structure interface (interface.StructureCoupling) on the flexible-gate scene at a coarse resolution:
per-window force and moment balance, walls riding on the mesh, determinism, exact restarts of implicit
iterations, and the errors of a wrong set-up."""
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "cases"))
import flexible_gate  # noqa: E402
from fem import Newmark  # noqa: E402
from interface import StructureCoupling  # noqa: E402
from sphcouple.walls.geometry2d import WallGeometry  # noqa: E402
from sphcouple.walls.system import WallSystem  # noqa: E402

DX = 0.004


def _run(windows=None, t_end=None, **options):
    """Build the gate at DX (no packing: faster set-up) and run `windows` windows or to `t_end`."""
    scene, link = flexible_gate.build(DX, packing=None, **options)
    sim = scene.build()
    sim.run(t_end if t_end is not None else windows * link.window, probe_every=link.window)
    return sim, link, {k: np.asarray(v) for k, v in sim.probe_history.items()}


@pytest.mark.parametrize("coupling", ["explicit", "implicit"])
def test_force_and_moment_balance_every_window(coupling):
    """sum of nodal loads = sum of mean F_s = -(force of the structure's elements on the fluid, from the fluid's
    momentum change) to 1e-12 of the force scale, every window; moments of nodal loads and of F_s alike. The
    cost report counts the fluid passes the windows made (1 each explicit, the probes' iterations implicit) and
    splits the windows' wall time into shares that add up to 1."""
    _, link, h = _run(8, coupling=coupling)
    report = link.report()
    passes = h["coupling_iterations"][1:]  # row 0 is the start, before any window
    assert report["fluid_passes_per_window"] == pytest.approx(passes.mean(), rel=1e-12)
    assert report["fluid_passes_per_window_max"] == passes.max()
    assert report["fluid_passes"] == passes.sum()
    if coupling == "explicit":
        assert passes.max() == 1
    shares = [report[f"wall_share_{k}"] for k in ("fluid", "structure", "interface")]
    assert all(0.0 < x < 1.0 for x in shares) and sum(shares) == pytest.approx(1.0, abs=1e-12)
    assert report["wall_share_fluid"] > 0.5  # the fluid's steps dominate a window
    assert len(h["t"]) == 9
    scale = np.abs(np.stack([h["fluid_force_x"], h["fluid_force_y"]])).max()
    assert scale > 10.0  # the hydrostatic push on the gate, about 80 N/m
    for d in "xy":
        assert np.abs(h[f"mesh_load_{d}"] - h[f"fluid_force_{d}"]).max() <= 1e-12 * scale
        assert np.abs(h[f"fluid_force_{d}"] + h[f"wall_force_on_fluid_{d}"]).max() <= 1e-12 * scale
    assert np.abs(h["moment_mesh"] - h["moment_fluid"]).max() <= 1e-12 * np.abs(h["moment_fluid"]).max()
    if coupling == "implicit":
        assert h["coupling_iterations"][1:].max() >= 2  # it iterates (a window may converge on its first pass)


@pytest.mark.parametrize("path", ["linear", "hermite"])
def test_walls_ride_on_the_mesh(path):
    """At the end of a converged implicit window the structure's vertex particles sit at the mesh's split points
    (consistent mapping, to the coupling tolerance) and move at the window's mean velocity (the linear path, whose
    interface vector is the displacement alone) or at the mesh's velocity there (the Hermite path, whose vector
    holds the end velocity too); the other walls have not moved."""
    sim, link, _ = _run(3, coupling="implicit", tolerance=1e-10, max_iterations=60, path=path)
    walls = sim.fluid.walls
    pts = link.wetted.coordinates(link.k)
    start = link._start[0].reshape(pts.shape)
    moved = np.abs(pts - start).max()
    assert moved > 1e-7
    assert np.abs(walls.vpos[link._vertices, :2] - pts).max() <= 1e-8 * moved
    velocity = (pts - start) / link.window if path == "linear" else link.wetted.velocities(link.k)
    assert np.abs(walls.vvel[link._vertices, :2] - velocity).max() <= 1e-8 * np.abs(velocity).max()
    others = np.setdiff1d(np.arange(len(walls.vpos)), link._vertices.ravel())
    assert np.array_equal(walls.vpos[others, :2], walls.geometry.vertices[others])
    assert np.abs(link.structure.u).max() > 1e-7  # the gate has moved


def test_same_scene_same_numbers():
    """Deterministic: two runs of the same scene give bit-identical probes."""
    _, _, a = _run(3, coupling="implicit")
    _, _, b = _run(3, coupling="implicit")
    for k in a:
        assert np.array_equal(a[k], b[k]), k


def test_restore_state_continues_bit_identically():
    """Simulation.save_state / restore_state (what an implicit window does every iteration) put the fluid and
    its walls back exactly: the repeated window gives the same particles to the last bit."""
    scene, link = flexible_gate.build(DX, packing=None, coupling="explicit")
    sim = scene.build()
    sim.run(2 * link.window)
    saved, structure, v_last = sim.save_state(), link.structure.state(), link._v_last.copy()
    link.advance(sim)
    first = sim.fluid.pos.copy(), sim.fluid.rho.copy(), sim.fluid.walls.force.copy()
    sim.restore_state(saved)
    link.structure.set_state(structure)
    link.integrator.accept()
    link._v_last = v_last
    link.advance(sim)
    assert np.array_equal(first[0], sim.fluid.pos) and np.array_equal(first[1], sim.fluid.rho)
    assert np.array_equal(first[2], sim.fluid.walls.force)


def test_set_up_errors():
    """A wall that does not contain the wetted boundary, a wrong integrator step, a bad window or scheme."""
    scene, link = flexible_gate.build(DX, packing=None)
    walls = WallSystem(WallGeometry().add_open_tank((0.0, 0.0), (0.2, 0.3), DX).finish())
    scene.walls = walls
    scene.fluids = [scene.fluids[0]]
    with pytest.raises(ValueError, match="no vertex at the wetted boundary"):
        scene.build()
    s = link.structure
    with pytest.raises(ValueError, match="dt = window"):
        StructureCoupling(link.wetted, DX, 1e-4, integrator=Newmark(s, 2e-4))
    with pytest.raises(ValueError, match="window must be a positive"):
        StructureCoupling(link.wetted, DX, 0.0)
    with pytest.raises(ValueError, match="unknown coupling scheme"):
        StructureCoupling(link.wetted, DX, 1e-4, scheme="gauss-seidel")


@pytest.mark.slow  # about 100 s: the default suite's 15 minutes (the work balance below stays in it)
def test_rigid_limit_hydrostatic_force_and_static_deflection():
    """A gate 1000 times stiffer: the water stays at rest, the mean horizontal force on the gate over the second
    half of 0.2 s equals rho g int_c^(c+L) (H - y) dy within 1.5%, and the mean tip displacement equals a static
    FE solve under that hydrostatic traction (and the gate's weight) within 2%. Measured 2026-12-17 at dx 4 mm:
    force 0.989 of it, the first-order deficit in dx/H of wall forces that the tank's side walls show too
    (docs/walls.md); 0.994 while the vertices of the gate's 2.5 mm sub-elements carried the mass of 4 mm ones."""
    from fem import solve_static

    scene, link = flexible_gate.build(DX, coupling="implicit", stiffness_factor=1e3)
    sim = scene.build()
    T = 0.2
    sim.run(T, probe_every=link.window)
    h = {k: np.asarray(v) for k, v in sim.probe_history.items()}
    late = h["t"] > T / 2
    c, L, H, g = 0.5 * DX, flexible_gate.GATE_LENGTH, flexible_gate.WATER_HEIGHT, flexible_gate.G
    force = flexible_gate.RHO0 * g * (H * L - ((c + L) ** 2 - c ** 2) / 2)
    assert abs(h["fluid_force_x"][late].mean() / force - 1.0) <= 0.015
    assert h["umax"][late].max() <= 0.02 * np.sqrt(g * H)
    # the static solve: pressure rho g (H - y) on the upstream face, split finely
    s, w = link.structure, link.wetted
    pts = w.reference_coordinates(20)
    a, b = pts[:, :-1], pts[:, 1:]
    mid, seg = 0.5 * (a + b), b - a
    upstream = np.abs(mid[..., 0] - flexible_gate.WATER_WIDTH) < 1e-12
    p = flexible_gate.RHO0 * g * (H - mid[..., 1]) * upstream
    outward = np.stack([seg[..., 1], -seg[..., 0]], axis=-1)      # the structure is on the left of the chain
    s.u[:] = 0.0
    w.apply_facet_forces((-p[..., None] * outward).reshape(-1, 2))
    solve_static(s)
    static_tip = w.displacement_at(np.array([[flexible_gate.WATER_WIDTH + flexible_gate.GATE_THICKNESS, c]]))
    assert abs(h["tip_x"][late].mean() / static_tip[0, 0] - 1.0) <= 0.02


def test_work_of_the_fluid_equals_work_received_by_the_structure():
    """Implicit coupling over the gate's first swing (0.06 s, tip moving about 20 mm): the work of the fluid's
    element forces on the moving elements (fluid side) and the work of the nodal loads on the structure's
    displacements (structure side) agree within 1% of the latter."""
    _, _, h = _run(t_end=0.06, coupling="implicit")
    assert h["tip_x"][-1] > 0.005
    assert abs(h["work_fluid"][-1] - h["work_structure"][-1]) <= 0.01 * abs(h["work_structure"][-1])


def test_describe_records_the_scheme_options_and_the_integrator():
    """summary.json and the checkpoint check see the coupling's options: IQN-ILS's past windows and filter, the
    tolerance, and the generalised-alpha parameters that rho_inf sets, so that a checkpoint written with other
    ones is refused rather than resumed under these."""
    _, a = flexible_gate.build(DX, packing=None)
    _, b = flexible_gate.build(DX, packing=None, reuse_windows=0, iqn_filter=1e-10)
    _, c = flexible_gate.build(DX, packing=None, rho_inf=0.5)
    da, db, dc = a.describe(), b.describe(), c.describe()
    assert da["scheme_options"] == {"tolerance": 1e-2, "atol": 1e-12, "max_iterations": 30, "on_max": "warn",
                                    "omega0": 0.1, "reuse_windows": 8, "filter": 1e-2}
    assert db["scheme_options"]["reuse_windows"] == 0 and db["scheme_options"]["filter"] == 1e-10
    assert da["integrator_parameters"] != dc["integrator_parameters"] and len(da["integrator_parameters"]) == 4
    assert da["integrator_parameters"] == db["integrator_parameters"]

"""Two-way coupling of the SPH walls with a mesh structure through its wetted boundary (docs/interface.md).

The wetted facets of the mesh carry SPH boundary elements and vertex particles: in 2-D each facet is split into k
equal sub-elements (in the facet parameter s) of length <= dx, whose end points are vertex particles; in 3-D the walls
refine the facets into triangles (`SurfaceGeometry.add_mesh_boundary`), each vertex particle keeping its facet and
reference coordinates there. Both are a `fem.wetted.InterfaceMap`: the rest is the same in 2-D and 3-D. One
coupling window [t0, t1]:

    x = u1 - u0 of the wetted dofs (with dt_c v1 on the Hermite path), guessed from the last window's mean
        acceleration (`_predict`)
    repeat (the scheme: explicit = once; implicit = fixed-point iterations, Aitken or IQN-ILS):
        fluid, from its state at t0: the vertex particles move from the structure's position at t0 to that of x
            at t1 (consistent mapping; `path`: straight at the mean velocity, or the cubic Hermite through both
            ends' velocities), sub-cycling with its own dt clipped to t1, while
            the impulse of each element's reaction F_s is summed with the trapezoidal rule of the kick-drift-kick
            integrator (the exact momentum the fluid gave away)
        structure, from its accepted state at t0: facet loads = mean F_s over the window, mapped conservatively
            (`fem.wetted`), one time step of length t1 - t0 -> x_tilde
        x = scheme.iterate(x_tilde)
    accept

Balance per window (`sample`, probes.csv; * = x, y[, z]): `fluid_force_*` (sum of the mean F_s of the structure's
elements: what the fluid puts on the structure), `mesh_load_*` (sum of the nodal loads the mesh received),
`wall_force_on_fluid_*` (the force of the structure's elements on the fluid, measured from the fluid's momentum:
dP/dt - M g + (mean F_s of the other walls), the momentum a damping zone took out left aside), `moment_fluid` (of
the mean F_s at their sub-elements' mean points) and `moment_mesh` (of the nodal loads at the nodes), both about the
clamp and in the window-end configuration (2-D: the z moment; 3-D: the vector, `moment_fluid_x`, ...,
`moment_mesh_z`),
`power_fluid` (the window's sum over fluid steps of each element's impulse times its path velocity at the step's
middle, over dt_c: the fluid's side), `power_structure` (f_load . du / dt_c,
the structure's side), their running integrals `work_fluid`, `work_structure`, `energy_structure` (kinetic +
strain) and `hamiltonian_fluid`, with `coupling_iterations` and `coupling_residual`.

Cost of the windows (`report`, summary.json metrics): `fluid_passes_per_window` (the mean number of times the
fluid is advanced over a window: 1 explicit, the iterations implicit), `fluid_passes_per_window_max`,
`fluid_passes` (all of them), and the shares of the windows' wall time spent in the fluid (`advance_fluid`, with
the walls' path and the force sums of its sub-steps), the structure (its solve and accept) and the interface
(everything else: the fluid's save and restore, the force map, the scheme, the balance).
"""
import math
import time

import numpy as np
from scipy.spatial import cKDTree
from threadpoolctl import threadpool_limits

from fem.wetted import moment

from .schemes import ExplicitCoupling, make_scheme, scheme_options


class StructureCoupling:
    """Couple a structure to the fluid through one wetted boundary.

    Parameters
    ----------
    wetted : `fem.WettedBoundary` of the structure (2-D or 3-D).
    dx : particle spacing of the scene (2-D: sets k = ceil(longest facet / dx) sub-elements per facet; 3-D: the
        walls' refinement decides, the dx given to `SurfaceGeometry.add_mesh_boundary`).
    window : coupling window dt_c (s): the structure's time step; the fluid sub-cycles inside it.
    integrator : a `fem.Newmark` / `fem.GeneralizedAlpha` of the structure with dt = window (default: Newmark,
        average acceleration).
    scheme : "explicit", "constant", "aitken" or "iqn-ils" (`interface.schemes.make_scheme`), or a scheme object;
        `scheme_options` go to make_scheme (tolerance, max_iterations, omega0, ...).
    clamp : point about which moments are taken (default: the mean position of the clamped dofs' nodes).
    path : how the vertex particles move inside a window: "linear" (default: straight from the t0 to the t1
        position at the mean velocity (x1 - x0)/dt_c, so the fluid's work sum F_s . v_s dt equals the structure's
        F . du exactly and the mesh's velocity noise never reaches the fluid) or "hermite" (the cubic through
        both ends' positions and velocities: smoother, but it passes the integrator's velocity oscillations of a
        light structure to the fluid).
    wall_name : 3-D: the name of the walls' mesh boundary (default: the wetted boundary's name, which
        `add_mesh_boundary` gives it by default).

    The walls of the scene must contain the wetted boundary. 2-D: `wall_chains` (reference positions, fluid on the
    right of the travel direction), built with `WallGeometry.add_polyline(points, dx, fluid_side="right")` or
    spliced into a tank's wall (`structures=`), alone or joined to rigid walls; `attach` finds the vertices and
    elements by position. 3-D: `SurfaceGeometry.add_mesh_boundary(structure.mesh, wetted.name, dx)` (the fluid
    outside the structure); `attach` takes its vertex particles with their facets and reference coordinates
    (`facet_weights`) and its elements with their source facets, and checks the positions.
    """

    def __init__(self, wetted, dx, window, *, integrator=None, scheme="explicit", clamp=None, path="linear",
                 wall_name=None, **scheme_options):
        if not (math.isfinite(dx) and dx > 0):
            raise ValueError(f"dx must be positive, got {dx!r}")
        if not (math.isfinite(window) and window > 0):
            raise ValueError(f"the coupling window must be a positive time, got {window!r}")
        if path not in ("linear", "hermite"):
            raise ValueError(f"path must be 'linear' or 'hermite', got {path!r}")
        self.wetted, self.structure, self.window, self.path = wetted, wetted.structure, float(window), path
        self.dim = wetted.dim
        self.wall_name = wetted.name if wall_name is None else wall_name
        if self.dim == 2:
            ref = wetted.reference_coordinates(1)
            longest = float(np.linalg.norm(ref[:, 1] - ref[:, 0], axis=1).max())
            self.k = max(1, math.ceil(longest / dx - 1e-9))
        else:
            self.k = None  # the walls split the facets
        if integrator is None:
            from fem import Newmark
            integrator = Newmark(self.structure, self.window)
        if integrator.s is not self.structure or abs(integrator.dt - self.window) > 1e-12 * self.window:
            raise ValueError(f"the integrator must step this structure with dt = window = {self.window:g} "
                             f"(it has dt = {integrator.dt:g})")
        self.integrator = integrator
        self.scheme = make_scheme(scheme, **scheme_options) if isinstance(scheme, str) else scheme
        self.implicit = not isinstance(self.scheme, ExplicitCoupling)
        self.clamp = np.asarray(clamp if clamp is not None else self._clamp_centre(), dtype=float)
        self._dofs = np.unique(wetted.dofs)
        self.windows = 0
        self._v_last = None
        self._linear_velocities = None
        self.record = {}
        self._work_fluid = self._work_structure = 0.0
        self._passes = self._passes_max = 0
        self._seconds = {"fluid": 0.0, "structure": 0.0, "total": 0.0}  # this process's windows (not checkpointed)

    def _clamp_centre(self):
        s = self.structure
        if s.clamped.size == 0:
            return np.zeros(self.dim)
        return s.basis.doflocs[:, s.clamped].mean(axis=1)

    # --- geometry for the scene ---------------------------------------------------------------------------
    @property
    def wall_chains(self):
        """2-D: [(points (P, 2), closed)], the wetted boundary's split points in reference position, chain by chain
        (the structure on the left of the travel direction, the fluid on the right)."""
        if self.dim != 2:
            raise ValueError("wall_chains are 2-D: in 3-D add the wetted boundary to the walls with "
                             f"SurfaceGeometry.add_mesh_boundary(structure.mesh, {self.wetted.name!r}, dx)")
        pts = self.wetted.reference_coordinates(self.k)
        tol = 1e-9 * float(np.abs(pts).max() + 1.0)
        chains, start = [], 0
        for f in range(1, self.wetted.n_facets + 1):
            if f == self.wetted.n_facets or np.linalg.norm(pts[f, 0] - pts[f - 1, -1]) > tol:
                chain = np.vstack([pts[start:f, :-1].reshape(-1, 2), pts[f - 1, -1:]])
                closed = np.linalg.norm(chain[0] - chain[-1]) <= tol
                chains.append((chain[:-1] if closed else chain, bool(closed)))
                start = f
        return chains

    # --- binding to the fluid ---------------------------------------------------------------------------
    def attach(self, sim):
        """Find the structure's vertices and elements in the walls of `sim` (2-D: `_chain_in_walls`, 3-D:
        `_surface_in_walls`), make the walls follow the structure and start the structure from the fluid's loads at
        t0 (called by the Simulation). Limits BLAS to one thread in this process (threadpoolctl) for the rest of it."""
        walls = sim.fluid.walls
        if walls is None:
            raise ValueError("a structure coupling needs walls that contain the wetted boundary (2-D: the "
                             "coupling's wall_chains; 3-D: SurfaceGeometry.add_mesh_boundary)")
        # the mesh solves are small: BLAS threads would only spin after each one and take the cores from Numba's
        # parallel loops (measured: the 2-thread coupled step 2.5 times slower at 15k particles); one BLAS thread
        self._blas_limit = threadpool_limits(1, user_api="blas")
        geo, d = walls.geometry, self.dim
        if geo.dim != d:
            raise ValueError(f"{geo.dim}-D walls for a {d}-D structure")
        tol = 1e-6 * sim.fluid.dx
        if d == 2:
            self._vertices, self._elements, self._map = _chain_in_walls(self.wetted, self.k, geo, tol)
        else:
            self._vertices, self._elements, self._map = _surface_in_walls(self.wetted, self.wall_name, geo, tol)
        inside = self.wetted.owner_centroids[self._map.element_facets]
        if np.any(np.einsum("ij,ij->i", geo.centres[self._elements] - inside, geo.normals[self._elements]) <= 0):
            raise ValueError("the coupled wall's fluid side points into the structure (2-D: add wall_chains with "
                             "fluid_side='right')")
        self._others = np.setdiff1d(np.arange(geo.n_elements), self._elements)
        self._corners = geo.elements[self._elements]                       # (E, d) vertex indices
        self._pos_buf, self._vel_buf = geo.vertices.copy(), np.zeros_like(geo.vertices)
        self._flat = self._vertices.ravel()
        if getattr(walls.motion, "__self__", None) is self:
            raise ValueError("these walls already follow this structure coupling: build a new scene (and coupling) "
                             "for each simulation")
        self._rest = geo.vertices.copy()
        self._rest_tol = 1e-9 * (float(np.abs(self._rest).max()) or 1.0)
        self._others_motion = _check_others_motion(walls.motion, self._flat, self._rest, self._rest_tol, sim.t)
        walls.motion = self._motion
        self._map.apply_forces(walls.force[self._elements, :d])
        self.integrator.initialise()
        self._start = self._split_state(self.structure.u, self.structure.v)
        self._end = self._start
        self._t0 = sim.t
        walls.move_to(sim.t)
        force = walls.force[self._elements, :d]  # at t0 the instantaneous balance (exact by construction)
        self.record = self._balance(sim, force, -force.sum(axis=0), 0.0, self.structure.u.copy(), 0, 0.0)

    def _split_state(self, u, v):
        """(positions, velocities) of the structure's vertex particles, (P, d) each, from full dof vectors u, v."""
        m = self._map
        return m.reference + m.values(u), m.values(v)

    def _motion(self, t):
        """Vertex positions and velocities at time t (`WallSystem.motion`): the structure's vertex particles on
        their path over the window (`path`), the other vertices at rest or where the walls' own motion puts them
        (a wavemaker beside the structure; buffers reused: the walls copy them)."""
        dt = self.window
        tau = (t - self._t0) / dt
        (p0, v0), (p1, v1) = self._start, self._end
        pos, vel = self._pos_buf, self._vel_buf
        if self._others_motion is not None:
            pos[:], vel[:] = self._others_motion(t)
            _check_off_the_structure(pos, vel, self._flat, self._rest, self._rest_tol, t)
        if self.path == "linear":
            pos[self._flat] = p0 + tau * (p1 - p0)
            vel[self._flat] = (p1 - p0) / dt
            return pos, vel
        h00, h10, h01, h11 = 2 * tau**3 - 3 * tau**2 + 1, tau**3 - 2 * tau**2 + tau, 3 * tau**2 - 2 * tau**3, tau**3 - tau**2
        g00, g10, g11 = (6 * tau**2 - 6 * tau) / dt, 3 * tau**2 - 4 * tau + 1, 3 * tau**2 - 2 * tau
        pos[self._flat] = h00 * p0 + h10 * dt * v0 + h01 * p1 + h11 * dt * v1
        vel[self._flat] = g00 * (p0 - p1) + g10 * v0 + g11 * v1
        return pos, vel

    def element_velocities(self, t):
        """Velocities (E, d) of the structure's elements on their path at time t (mean of their corners;
        constant over the window on the linear path)."""
        if self.path == "linear" and self._linear_velocities is not None:
            return self._linear_velocities
        out = self._motion(t)[1][self._corners].mean(axis=1)
        if self.path == "linear":
            self._linear_velocities = out
        return out

    # --- one window ---------------------------------------------------------------------------------------
    def _x(self):
        """The scheme's interface vector: what the fluid reads of the structure over a window. On the linear path the
        window's displacement of the wetted dofs, u1 - u0 (the fluid moves at (u1 - u0) / dt_c and never sees v1);
        on the Hermite path also dt_c times their end velocity, (u1 - u0, dt_c v1). Both parts are lengths moved in a
        window, so that the residual |x~ - x| / |x~| measures the window's motion (u itself would hide it, and v in
        m/s would swamp it)."""
        s = self.structure
        du = s.u[self._dofs] - self._u0
        return du if self.path == "linear" else np.concatenate([du, self.window * s.v[self._dofs]])

    def _predict(self):
        """The window-end guess of the interface vector: second order in the mean accelerations of the wetted dofs
        over the last window, u0 + dt v0 + dt^2/2 a_mean, v0 + dt a_mean (Piperno & Farhat 2001; the Newmark
        acceleration a0 would carry the undamped high modes of the mesh into the fluid)."""
        s, dt = self.structure, self.window
        v0 = s.v[self._dofs]
        a = (v0 - self._v_last) / dt if self._v_last is not None else np.zeros_like(v0)
        self._v_last = v0.copy()
        du = dt * v0 + 0.5 * dt * dt * a
        return du if self.path == "linear" else np.concatenate([du, dt * (v0 + dt * a)])

    def _end_state(self, x):
        """The vertex particles' (positions, velocities) at the window end from an interface vector x (on the
        linear path the velocity is the path's, x / dt_c)."""
        s, n = self.structure, len(self._dofs)
        u, v = s.u.copy(), s.v.copy()
        u[self._dofs] = self._u0 + x[:n]
        v[self._dofs] = (x[n:] if self.path == "hermite" else x[:n]) / self.window
        return self._split_state(u, v)

    def advance(self, sim):
        """Advance fluid and structure by one window (see the module docstring)."""
        from sphcouple.clock import advance_fluid

        s, integ = self.structure, self.integrator
        clock = self._seconds
        start = time.perf_counter()
        t0, t1 = sim.t, sim.t + self.window
        u0 = s.u.copy()
        self._t0, self._u0 = t0, u0[self._dofs]
        self._start = self._split_state(s.u, s.v)
        x = self._predict()
        saved = sim.save_state() if self.implicit else None
        p0 = sim.fluid.momentum() - sim.fluid.damping_impulse[:self.dim]  # every iteration starts from this state
        self.scheme.begin_window(x)
        while True:
            if saved is not None and self.scheme.iterations > 0:
                sim.restore_state(saved)
            self._end = self._end_state(x)
            self._linear_velocities = None
            acc = _WindowSums(sim, self)
            tick = time.perf_counter()
            elapsed = advance_fluid(sim, t1, acc.add)
            clock["fluid"] += time.perf_counter() - tick
            mean_force = acc.impulse / elapsed
            self._map.apply_forces(mean_force)
            tick = time.perf_counter()
            integ.solve()
            clock["structure"] += time.perf_counter() - tick
            x, done = self.scheme.iterate(self._x())
            if done:
                break
        tick = time.perf_counter()
        integ.accept()
        clock["structure"] += time.perf_counter() - tick
        self.windows += 1
        self._passes += self.scheme.iterations
        self._passes_max = max(self._passes_max, self.scheme.iterations)
        d = self.dim
        g = np.asarray(sim.fluid.gravity.vector())[:d] if sim.fluid.gravity is not None else np.zeros(d)
        p1 = sim.fluid.momentum()[:d] - sim.fluid.damping_impulse[:d]
        on_fluid = (p1 - p0[:d]) / elapsed - sim.fluid.mass.sum() * g
        on_fluid += acc.others / elapsed
        self.record = self._balance(sim, mean_force, on_fluid, acc.work / elapsed, u0, self.scheme.iterations,
                                    self.scheme.residual_history[-1])
        clock["total"] += time.perf_counter() - start

    def report(self):
        """The cost of the windows so far (module docstring): the fluid passes (all, per window, the most in one) and
        the wall time shares of fluid, structure and interface in this process's windows (nan before the first)."""
        clock, nan = self._seconds, float("nan")
        total = clock["total"]
        share = {k: clock[k] / total if total > 0 else nan for k in ("fluid", "structure")}
        return {"fluid_passes": int(self._passes),
                "fluid_passes_per_window": self._passes / self.windows if self.windows else nan,
                "fluid_passes_per_window_max": int(self._passes_max) if self.windows else nan,
                "wall_share_fluid": share["fluid"], "wall_share_structure": share["structure"],
                "wall_share_interface": 1.0 - share["fluid"] - share["structure"] if total > 0 else nan}

    def _balance(self, sim, mean_force, on_fluid, power_fluid, u0, iterations, residual):
        """The probe columns of the last window (module docstring)."""
        s, w = self.structure, self.wetted
        f = s.f_facets
        arm = self._map.moment_points() - self.clamp
        power_structure = float(f @ (s.u - u0)) / self.window
        self._work_fluid += power_fluid * self.window
        self._work_structure += power_structure * self.window
        e = s.energy()
        return {**_columns("fluid_force", mean_force.sum(axis=0)),
                **_columns("mesh_load", [f[dofs].sum() for dofs in w.node_dofs]),
                **_columns("wall_force_on_fluid", on_fluid),
                **_columns("moment_fluid", moment(arm, mean_force)),
                **_columns("moment_mesh", w.load_moment(f, self.clamp)),
                "power_fluid": float(power_fluid), "power_structure": power_structure,
                "work_fluid": self._work_fluid, "work_structure": self._work_structure,
                "energy_structure": e["kinetic"] + e["strain"], "hamiltonian_fluid": sim.fluid.hamiltonian(),
                "coupling_iterations": int(iterations), "coupling_residual": float(residual)}

    # --- checkpoints ---------------------------------------------------------------------------------------
    def state(self):
        """Copies of everything the next window reads (taken between windows): the structure, its integrator and
        the scheme (`state()` of each), the window-start path (`_t0`, `_start`, `_end`), the last window's wetted
        velocities, the running works, the fluid passes (total, largest), the window count and the last window's
        balance record."""
        return {"structure": self.structure.state(), "integrator": self.integrator.state(),
                "scheme": self.scheme.state(), "windows": self.windows, "record": dict(self.record),
                "v_last": None if self._v_last is None else self._v_last.copy(),
                "work": (self._work_fluid, self._work_structure), "t0": self._t0,
                "passes": (self._passes, self._passes_max),
                "start": tuple(a.copy() for a in self._start), "end": tuple(a.copy() for a in self._end)}

    def set_state(self, state):
        """Restore a `state()` (same structure and wetted boundary)."""
        self.structure.set_state(state["structure"])
        self.integrator.set_state(state["integrator"])
        self.scheme.set_state(state["scheme"])
        self.windows, self.record = int(state["windows"]), dict(state["record"])
        self._v_last = None if state["v_last"] is None else state["v_last"].copy()
        self._work_fluid, self._work_structure = state["work"]
        self._passes, self._passes_max = (int(n) for n in state["passes"])
        self._t0 = state["t0"]
        self._start, self._end = (tuple(a.copy() for a in state[k]) for k in ("start", "end"))

    def sample(self, sim):
        """The balance columns of the last window (a probe: the run loop samples it at window ends)."""
        return dict(self.record)

    def write_snapshot(self, writer, t):
        """The mesh (vertices, cells) at its current position with u and v at the vertices, as snapshot 'mesh'."""
        self.structure.write_snapshot(writer, t)

    def describe(self):
        """Parameters for summary.json (and what a checkpoint must match): the window, the split, the scheme with
        its options (`schemes.scheme_options`: tolerance, IQN-ILS's past windows and filter, ...), the integrator
        with its parameters (generalised-alpha's alpha_m, alpha_f, beta, gamma, which rho_inf sets), the clamp and
        the path."""
        relaxation = getattr(self.scheme, "relaxation", None)
        integ = self.integrator
        return {"window": self.window, "sub_elements_per_facet": self.k, "facets": self.wetted.n_facets,
                "scheme": type(self.scheme).__name__,
                "relaxation": type(relaxation).__name__ if self.implicit else None,
                "scheme_options": scheme_options(self.scheme),
                "integrator": type(integ).__name__,
                "integrator_parameters": [float(getattr(integ, k)) for k in ("am", "af", "beta", "gamma")
                                          if hasattr(integ, k)],
                "clamp": self.clamp.tolist(), "path": self.path}


class _WindowSums:
    """Sums over a window's fluid steps: the impulse of the structure's elements (per element, trapezoidal as the
    kick-drift-kick integrator exchanges momentum), that of the other walls (total), and the work of the structure's
    elements, each step's impulse times the elements' path velocity at the step's middle (for the linear path
    exactly impulse . (x1 - x0) / dt_c). The reactions to `walls.keep_out` (`WallSystem.impulse`, part of F_s in
    the step they happen) are a jump of the fluid's momentum within that step: each counts once, dt times, in its
    step, and the trapezoid takes F_s without them."""

    def __init__(self, sim, coupling):
        self.sim, self.coupling, walls = sim, coupling, sim.fluid.walls
        self.walls, self.elements, self.others_idx = walls, coupling._elements, coupling._others
        self.d = coupling.dim
        self.impulse = np.zeros((len(self.elements), self.d))
        self.others = np.zeros(self.d)
        self.work = 0.0
        self._last = self._now()

    def _now(self):
        """F_s less the keep_out reactions now: (the structure's elements' (K, d), the other walls' total (d,))."""
        f = self.walls.force - self.walls.impulse
        return f[self.elements, :self.d], f[self.others_idx, :self.d].sum(axis=0)

    def add(self, dt):
        """Add the step of length dt that has just been taken (it ends at sim.t)."""
        now = self._now()
        (f0, o0), (f1, o1) = self._last, now
        jump = self.walls.impulse
        step = 0.5 * dt * (f0 + f1) + dt * jump[self.elements, :self.d]
        self.impulse += step
        self.others += 0.5 * dt * (o0 + o1) + dt * jump[self.others_idx, :self.d].sum(axis=0)
        self.work += float(np.sum(step * self.coupling.element_velocities(self.sim.t - 0.5 * dt)))
        self._last = now


def _columns(name, value):
    """Probe columns of a value: {name: value} for a scalar (a 2-D moment), {name_x: , name_y: [, name_z: ]} for
    the components of a vector."""
    if np.ndim(value) == 0:
        return {name: float(value)}
    return {f"{name}_{axis}": float(v) for axis, v in zip("xyz", value)}


def _chain_in_walls(wetted, k, geo, tol):
    """2-D: (vertices (n_facets, k + 1), elements (n_facets k,), map): the walls' vertices at the k + 1 split points
    of every facet (found by position, within tol), the wall elements joining consecutive ones, and their
    `fem.wetted.InterfaceMap` (`WettedBoundary.layout(k)`)."""
    layout = wetted.layout(k)
    ref = layout.reference
    dist, vidx = cKDTree(geo.vertices).query(ref)
    if np.any(dist > tol):
        x = ref[np.argmax(dist)]
        raise ValueError(f"the walls have no vertex at the wetted boundary's point {tuple(np.round(x, 9))}: "
                         f"build the wall from coupling.wall_chains (same dx)")
    vertices = vidx.reshape(wetted.n_facets, k + 1)
    pairs = {(int(a), int(b)): e for e, (a, b) in enumerate(geo.elements)}
    elements = []
    for f in range(wetted.n_facets):
        for j in range(k):
            a, b = int(vertices[f, j]), int(vertices[f, j + 1])
            e = pairs.get((a, b), pairs.get((b, a)))
            if e is None:
                raise ValueError(f"no wall element joins the wetted boundary's points {ref[f * (k + 1) + j]} and "
                                 f"{ref[f * (k + 1) + j + 1]}: build the wall from wall_chains")
            elements.append(e)
    return vertices, np.array(elements), layout


def _surface_in_walls(wetted, name, geo, tol):
    """3-D: (vertices (P,), elements (E,), map): the vertex particles and elements of the walls' mesh boundary
    `name` (`SurfaceGeometry.add_mesh_boundary` of the wetted boundary), each vertex at the reference coordinates of
    its facet (from `facet_weights`), each element in its source facet with its corners' coordinates there, and
    their `fem.wetted.InterfaceMap`; raises if the walls' boundary is not this one (positions within tol)."""
    hint = f"add it with SurfaceGeometry.add_mesh_boundary(structure.mesh, {wetted.name!r}, dx, name={name!r})"
    if name not in geo.names:
        raise ValueError(f"the walls have no mesh boundary named {name!r} (they have {geo.names}): {hint}")
    fw = geo.facet_weights(name)
    wall = next(w for w, n in enumerate(geo.names) if n == name and np.any(geo.source_facet[geo.wall_id == w] >= 0))
    elements = np.flatnonzero(geo.wall_id == wall)
    facets = geo.source_facet[elements]
    row = np.full(geo.n_vertices, -1)
    row[fw.vertices] = np.arange(len(fw.vertices))
    corners = row[geo.elements[elements]].ravel()                   # (E 3,) rows of fw
    if max(fw.facets.max(), facets.max()) >= wetted.n_facets or np.any(corners < 0):
        raise ValueError(f"the walls' mesh boundary {name!r} has other facets than the wetted boundary "
                         f"{wetted.name!r} ({wetted.n_facets} facets): {hint}")
    try:
        coords = wetted.facet_coordinates(fw.facets, fw.nodes, fw.weights)
        corner_coords = wetted.facet_coordinates(np.repeat(facets, 3), fw.nodes[corners], fw.weights[corners])
    except ValueError as err:
        raise ValueError(f"the walls' mesh boundary {name!r} is not the wetted boundary {wetted.name!r}: "
                         f"{hint}") from err
    layout = wetted.interface_map(fw.facets, coords, facets, corner_coords.reshape(-1, 3, 2))
    dist = np.linalg.norm(geo.vertices[fw.vertices] - layout.reference, axis=1)
    if np.any(dist > tol):
        raise ValueError(f"the walls' mesh boundary {name!r} lies up to {dist.max():.3g} from the wetted boundary "
                         f"{wetted.name!r} of this structure's mesh: {hint}")
    return fw.vertices, elements, layout


def _check_others_motion(motion, structure_vertices, rest, tol, t0):
    """The walls' own motion (None: fixed walls), which the coupling keeps for the vertices off the structure;
    ValueError if it slides elements (a third return value: `walls.motion.SlidingWalls`) or, now or later
    (`_check_off_the_structure`, at every call), moves the structure's vertices (they are the coupling's)."""
    if motion is None:
        return None
    if isinstance(getattr(motion, "__self__", None), StructureCoupling):
        raise ValueError("the walls already follow another structure coupling; one coupling per scene")
    out = motion(t0)
    if len(out) != 2:
        raise ValueError("the walls' motion gives element velocities (sliding walls): a structure coupling can "
                         "only run beside a motion of the vertex particles (positions, velocities)")
    pos, vel = (np.asarray(a, dtype=float).reshape(rest.shape) for a in out)
    _check_off_the_structure(pos, vel, structure_vertices, rest, tol, t0)
    return motion


def _check_off_the_structure(pos, vel, structure_vertices, rest, tol, t):
    """ValueError if the walls' own motion moves the structure's vertex particles at time t (by more than tol)."""
    i = structure_vertices
    if np.abs(pos[i] - rest[i]).max() > tol or np.abs(vel[i]).max() > 0.0:
        raise ValueError(f"the walls' prescribed motion moves the structure's vertex particles (at t = {t:g}); the "
                         f"coupling sets them: keep the prescribed motion off the structure (a Piston's x_far "
                         f"before it)")

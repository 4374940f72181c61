"""Implicit time integration of M a + C v + f_int(u) = f_ext for a ``Structure``.

One family, the generalised-alpha method (Chung & Hulbert 1993, J. Appl. Mech. 60:371), with
Newmark (1959) as the case alpha_m = alpha_f = 0:

    (1 - am) M a1 + am M a0 + C [(1 - af) v1 + af v0] + (1 - af) f_int(u1) + af f_int(u0) = f_ext,
    u1 = u0 + dt v0 + dt^2 [(1/2 - beta) a0 + beta a1],   v1 = v0 + dt [(1 - gamma) a0 + gamma a1],

with f_ext held constant over the step (the coupling window).  The unknown u1 is found by Newton
iterations with the Jacobian  (1 - am)/(beta dt^2) M + (1 - af) gamma/(beta dt) C + (1 - af) K_T(u1);
for a linear material that matrix is constant and factorised once (scipy ``splu``).
Rayleigh damping C = alpha M + beta_K K (K the reference stiffness) is optional.

Coupling use: ``predict()`` (explicit end-of-window guess into the structure state), ``solve()``
(the window from the last accepted state with the current loads; may be repeated in implicit
coupling iterations), ``accept()`` (commit, t += dt); ``step()`` = ``solve(); accept()``.
"""
import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

__all__ = ["GeneralizedAlpha", "Newmark", "rayleigh_coefficients", "amplification_matrix", "spectral_radius"]


def rayleigh_coefficients(zeta: float, f1: float, f2: float) -> tuple[float, float]:
    """(alpha, beta) of C = alpha M + beta K giving damping ratio ``zeta`` at frequencies f1 and f2 (Hz).

    zeta(w) = alpha / (2 w) + beta w / 2  (Chopra 2012, sec. 11.4).
    """
    w1, w2 = 2 * np.pi * f1, 2 * np.pi * f2
    return 2 * zeta * w1 * w2 / (w1 + w2), 2 * zeta / (w1 + w2)


class GeneralizedAlpha:
    """Generalised-alpha integrator of Chung & Hulbert (1993) with spectral radius ``rho_inf`` in [0, 1]:

    am = (2 rho - 1)/(rho + 1), af = rho/(rho + 1), gamma = 1/2 - am + af, beta = (1 - am + af)^2 / 4.

    Second-order accurate, unconditionally stable; the high-frequency limit of the spectral radius of
    the amplification matrix is ``rho_inf`` (1: no dissipation, 0: annihilation in one step).
    ``rayleigh=(alpha, beta)`` adds C = alpha M + beta K.  Newton: stop when |du| <= rtol |u1 - u0| + atol
    (norms on the free dofs), at most ``max_iter`` iterations.  ``reuse_jacobian=True`` (nonlinear materials)
    keeps the factorised Jacobian across iterations and steps (modified Newton); when an iteration contracts |du|
    by less than half, the rest of that step is full Newton (and its last factorisation is kept): the same
    converged state (to rtol), far fewer factorisations when the windows are short (the coupling's case).
    """

    def __init__(self, structure, dt: float, rho_inf: float = 1.0, *, rayleigh=None,
                 rtol: float = 1e-8, atol: float = 1e-14, max_iter: int = 25, reuse_jacobian: bool = False,
                 _params=None):
        if not dt > 0:
            raise ValueError(f"dt must be > 0, got {dt!r}")
        if _params is None:
            if not 0.0 <= rho_inf <= 1.0:
                raise ValueError(f"rho_inf must lie in [0, 1], got {rho_inf!r}")
            am, af, beta, gamma = _alpha_params(rho_inf)
        else:
            am, af, beta, gamma = _params
        self.s, self.dt = structure, float(dt)
        self.am, self.af, self.beta, self.gamma = am, af, beta, gamma
        self.rtol, self.atol, self.max_iter = rtol, atol, int(max_iter)
        s = structure
        if rayleigh is not None:
            ra, rb = (float(x) for x in rayleigh)
            if ra < 0 or rb < 0:
                raise ValueError(f"Rayleigh coefficients must be >= 0, got {rayleigh!r}")
            self.C = (ra * s.M + rb * s.K).tocsr()
        else:
            self.C = None
        fr = s.free
        self._fr = fr
        self._Mff = s.M[fr][:, fr].tocsc()
        self._Cff = None if self.C is None else self.C[fr][:, fr].tocsc()
        self.cm = (1.0 - am) / (beta * dt * dt)
        self.cc = (1.0 - af) * gamma / (beta * dt)
        self._lu = None                                   # constant Jacobian factorisation (linear case)
        self.reuse_jacobian = bool(reuse_jacobian)
        self._reused = None                               # the kept factorisation (modified Newton)
        self._reused_at = None                            # the u1 it was factorised at (checkpoints)
        self._kern = s.kernel if s.nonlinear else None
        if self._kern is not None:                        # M and C data on the tangent's sparsity pattern
            self._JMC = self.cm * self._kern.data_of(s.M)
            if self.C is not None:
                self._JMC = self._JMC + self.cc * self._kern.data_of(self.C)
        if not s.nonlinear:
            self._lu = splu(self._jacobian(s.K[fr][:, fr]))
        self._start = None
        self.predictor_start = False                      # Newton from u0 (default) or from u0 + dt v0
        self.newton_iterations = []                       # iterations of each solve()

    def _jacobian(self, Kff):
        J = self.cm * self._Mff + (1.0 - self.af) * Kff
        if self._Cff is not None:
            J = J + self.cc * self._Cff
        return sp.csc_matrix(J)

    # --- state --------------------------------------------------------------------------------
    def initialise(self) -> None:
        """Take the structure's (t, u, v) as the start state; a0 from M a0 = f_ext - f_int(u0) - C v0."""
        s, fr = self.s, self._fr
        r = s.external_force() - s.internal_force(s.u)
        if self.C is not None:
            r -= self.C @ s.v
        a = np.zeros(s.N)
        a[fr] = splu(self._Mff).solve(r[fr])
        s.a = a
        self._start = s.state()
        self._fint0 = s.internal_force(s.u)

    def predict(self) -> None:
        """Put an explicit guess of the window-end state into the structure (u = u0 + dt v0 + dt^2/2 a0,
        v = v0 + dt a0), so that the wetted boundary reports predicted positions and velocities."""
        if self._start is None:
            self.initialise()
        st, dt, s = self._start, self.dt, self.s
        s.u = st["u"] + dt * st["v"] + 0.5 * dt * dt * st["a"]
        s.v = st["v"] + dt * st["a"]
        s.a = st["a"].copy()
        s.t = st["t"] + dt

    def solve(self) -> int:
        """Solve the window [t0, t0 + dt] from the accepted start state with the current loads;
        the structure then holds the end state (not yet accepted).  Returns Newton iterations."""
        if self._start is None:
            self.initialise()
        s, st, fr, dt = self.s, self._start, self._fr, self.dt
        am, af, beta, gamma = self.am, self.af, self.beta, self.gamma
        u0, v0, a0 = st["u"], st["v"], st["a"]
        f_ext = s.external_force()
        # everything of the residual that does not depend on u1
        a_star = -(u0 + dt * v0) / (beta * dt * dt) - (0.5 - beta) / beta * a0   # a1 = u1/(b dt^2) + a_star
        v_star = v0 + dt * (1.0 - gamma) * a0 + gamma * dt * a_star                # v1 = gamma/(b dt) u1 + v_star
        r0 = am * (s.M @ a0) + (1.0 - am) * (s.M @ a_star) + af * self._fint0 - f_ext
        if self.C is not None:
            r0 += self.C @ (af * v0 + (1.0 - af) * v_star)
        # Newton start: u0 (exact in one step for a linear material) or u0 + dt v0 (predictor_start)
        u1 = u0.copy() if (self._lu is not None or not self.predictor_start) else u0 + dt * v0
        it, du_last, full = 0, None, False
        while True:
            it += 1
            R = r0 + (self.cm * (s.M @ u1))
            if self.C is not None:
                R += self.cc * (self.C @ u1)
            R += (1.0 - af) * s.internal_force(u1)
            lu = self._lu if self._lu is not None else self._nonlinear_factor(u1, fresh=full)
            du = lu.solve(-R[fr])
            u1[fr] += du
            if self._lu is not None:
                break
            norm_du = np.linalg.norm(du)
            if norm_du <= self.rtol * np.linalg.norm((u1 - u0)[fr]) + self.atol:
                break
            if self.reuse_jacobian and du_last is not None and norm_du > 0.5 * du_last:
                full = True                               # slow contraction: full Newton for the rest of this step
            du_last = norm_du
            if it >= self.max_iter:
                raise RuntimeError(f"Newton did not converge in {self.max_iter} iterations at t = {st['t'] + dt} "
                                   f"(|du| = {norm_du:.3e}); reduce dt or loads")
        s.u = u1
        s.a = u1 / (beta * dt * dt) + a_star
        s.v = gamma / (beta * dt) * u1 + v_star
        s.t = st["t"] + dt
        self.newton_iterations.append(it)
        return it

    def _nonlinear_factor(self, u1, fresh=False):
        """LU of the Jacobian at u1, or the kept one (``reuse_jacobian``, unless ``fresh``)."""
        if self.reuse_jacobian and self._reused is not None and not fresh:
            return self._reused
        if self._kern is not None:
            lu = splu(self._kern.matrix(self._JMC + (1.0 - self.af) * self._kern.tangent_data(u1)))
        else:
            lu = splu(self._jacobian(self.s.tangent_free(u1)))
        if self.reuse_jacobian:
            self._reused, self._reused_at = lu, u1.copy()
        return lu

    def accept(self) -> None:
        """Commit the structure's current state as the start of the next window."""
        self._start = self.s.state()
        self._fint0 = self.s.internal_force(self.s.u)

    def step(self) -> int:
        """``solve()`` then ``accept()``; returns Newton iterations."""
        it = self.solve()
        self.accept()
        return it

    def state(self) -> dict:
        """Copies of what the next ``solve()`` reads (checkpoint): the accepted start state, its internal force,
        the Newton counts, and the u1 at which the kept Jacobian (``reuse_jacobian``) was factorised, or None."""
        kept = self._reused_at if self._reused is not None else None
        return {"start": _copied(self._start),
                "fint0": None if self._start is None else self._fint0.copy(),
                "jacobian_at": None if kept is None else kept.copy(), "newton_iterations": list(self.newton_iterations)}

    def set_state(self, state: dict) -> None:
        """Restore a ``state()``; the kept Jacobian is factorised again at the same u1, so that the restarted
        Newton iterations repeat the uninterrupted ones bit for bit."""
        self._start = _copied(state["start"])
        self._fint0 = None if state["fint0"] is None else state["fint0"].copy()
        self.newton_iterations = list(state["newton_iterations"])
        self._reused = self._reused_at = None
        if state["jacobian_at"] is not None and self.reuse_jacobian:
            self._nonlinear_factor(state["jacobian_at"].copy())

    def restore(self) -> None:
        """Put the accepted start state back into the structure (undo predict/solve)."""
        if self._start is not None:
            self.s.set_state(self._start)


class Newmark(GeneralizedAlpha):
    """Newmark (1959) method; default beta = 1/4, gamma = 1/2: average acceleration (trapezoidal rule),
    second order, unconditionally stable and energy conserving for linear undamped problems
    (Hughes 2000, sec. 9.1)."""

    def __init__(self, structure, dt: float, beta: float = 0.25, gamma: float = 0.5, **kw):
        if not (beta > 0 and gamma >= 0.5):
            raise ValueError(f"Newmark needs beta > 0 and gamma >= 1/2, got beta={beta}, gamma={gamma}")
        super().__init__(structure, dt, _params=(0.0, 0.0, float(beta), float(gamma)), **kw)


def _copied(state):
    """A copy of a structure state dict (arrays copied), or None."""
    return None if state is None else {k: v.copy() if isinstance(v, np.ndarray) else v for k, v in state.items()}


def _alpha_params(rho_inf):
    am = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0)
    af = rho_inf / (rho_inf + 1.0)
    return am, af, 0.25 * (1.0 - am + af) ** 2, 0.5 - am + af


def amplification_matrix(omega_dt: float, rho_inf: float | None = None, *, beta=0.25, gamma=0.5,
                         am=0.0, af=0.0) -> np.ndarray:
    """Amplification matrix A of the undamped single-dof oscillator u'' + omega^2 u = 0,
    (u, dt v, dt^2 a)_{n+1} = A (u, dt v, dt^2 a)_n, for the generalised-alpha method
    (Chung & Hulbert 1993, eq. 11-20); pass ``rho_inf`` or Newmark-style (beta, gamma, am, af)."""
    if rho_inf is not None:
        am, af, beta, gamma = _alpha_params(rho_inf)
    W2 = float(omega_dt) ** 2
    A = np.array([[1.0, 0.0, -beta], [0.0, 1.0, -gamma], [(1 - af) * W2, 0.0, 1 - am]])
    B = np.array([[1.0, 1.0, 0.5 - beta], [0.0, 1.0, 1 - gamma], [-af * W2, 0.0, -am]])
    return np.linalg.solve(A, B)


def spectral_radius(omega_dt: float, rho_inf: float | None = None, **kw) -> float:
    """Spectral radius of ``amplification_matrix`` (max |eigenvalue|); tends to rho_inf as omega dt -> infinity."""
    return float(np.max(np.abs(np.linalg.eigvals(amplification_matrix(omega_dt, rho_inf, **kw)))))

"""Cantilever natural frequency vs Euler-Bernoulli, free-vibration period, Newmark energy conservation,
generalised-alpha high-frequency dissipation, SVK tangent consistency."""
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from fem.material import LinearElastic, StVenantKirchhoff  # noqa: E402
from fem.mesh import rectangle  # noqa: E402
from fem.modal import natural_frequencies  # noqa: E402
from fem.structure import Structure  # noqa: E402
from fem.timestep import GeneralizedAlpha, Newmark, amplification_matrix, spectral_radius  # noqa: E402

L, H, E, NU, RHO = 1.0, 0.02, 1e7, 0.3, 1000.0        # slender plate, L/h = 50, plane strain
BETA1 = 1.875104068711961


def f_euler_bernoulli():
    """f1 = (beta1 L)^2 / (2 pi L^2) sqrt(E' I / (rho A)), E' = E / (1 - nu^2) in plane strain."""
    EI = E / (1 - NU ** 2) * H ** 3 / 12.0
    return BETA1 ** 2 / (2 * np.pi) * np.sqrt(EI / (RHO * H * L ** 4))


def plate(nx=50, ny=2, kind="tri", material=None):
    return Structure(rectangle(0.0, L, -H / 2, H / 2, nx, ny, kind),
                     material or LinearElastic.from_young(RHO, E, NU), clamps="left")


def test_first_frequency_matches_euler_bernoulli():
    f, _ = natural_frequencies(plate(), 3)
    print(f"f1 = {f[0]:.6f} Hz, Euler-Bernoulli {f_euler_bernoulli():.6f} Hz, rel {f[0] / f_euler_bernoulli() - 1:+.2e}; "
          f"f2/f1 = {f[1] / f[0]:.4f} (EB {(4.694091132974175 / BETA1) ** 2:.4f})")
    assert abs(f[0] / f_euler_bernoulli() - 1.0) < 0.02
    # second bending mode: (beta2 / beta1)^2 = 6.267
    assert abs(f[1] / f[0] / (4.694091132974175 / BETA1) ** 2 - 1.0) < 0.02


def test_free_vibration_period_matches_first_mode():
    s = plate()
    f, modes = natural_frequencies(s, 1)
    T = 1.0 / f[0]
    s.u = 1e-3 * modes[:, 0] / np.abs(modes[:, 0]).max()
    st = Newmark(s, dt=T / 100)
    tip = s.wetted("right")
    t, y = [0.0], [tip.displacement_at([[L, 0.0]])[0, 1]]
    for _ in range(300):
        st.step()
        t.append(s.t)
        y.append(tip.displacement_at([[L, 0.0]])[0, 1])
    t, y = np.array(t), np.array(y)
    c = np.nonzero(np.sign(y[:-1]) != np.sign(y[1:]))[0]
    tc = t[c] - y[c] * (t[c + 1] - t[c]) / (y[c + 1] - y[c])
    period = 2 * np.mean(np.diff(tc))
    print(f"free-vibration period {period:.6f} s, 1/f1 {T:.6f} s (rel {period / T - 1:+.2e}), "
          f"vs Euler-Bernoulli {period * f_euler_bernoulli() - 1:+.2e}")
    assert abs(period / T - 1.0) < 2e-3                    # Newmark period elongation (w dt)^2 / 12 = 3e-4
    assert abs(period * f_euler_bernoulli() - 1.0) < 0.02


def test_newmark_average_acceleration_conserves_energy():
    s = plate(nx=25, ny=2, kind="quad")
    rng = np.random.default_rng(0)
    x = s.basis.doflocs[0]
    s.u[s.free] = 1e-3 * (x[s.free] / L) ** 2          # smooth bend (in x and y dofs)
    s.v[s.free] = 1e-3 * rng.standard_normal(s.free.size)  # rough: excites the highest modes too
    st = Newmark(s, dt=1e-3)
    e0 = s.energy()["total"]
    drift = 0.0
    for _ in range(1000):
        st.step()
        drift = max(drift, abs(s.energy()["total"] / e0 - 1.0))
    print(f"Newmark average acceleration, {s.N} dofs, 1000 steps: max |E/E0 - 1| = {drift:.2e}")
    assert drift <= 1e-8


def _highest_mode(s):
    fr = s.free
    w2, phi = scipy.linalg.eigh(s.K[fr][:, fr].toarray(), s.M[fr][:, fr].toarray())
    return np.sqrt(w2), phi


@pytest.mark.parametrize("rho_inf", [0.5, 0.8])
def test_generalized_alpha_damps_highest_mode_as_spectral_radius_says(rho_inf):
    s = plate(nx=10, ny=1, kind="quad")
    w, phi = _highest_mode(s)
    dt = 2 * np.pi / w[0] / 50
    W = w[-1] * dt                                       # highest mode: omega dt >> 1
    assert W > 100
    s.u[s.free] = phi[:, -1]
    st = GeneralizedAlpha(s, dt, rho_inf)
    Mff = s.M[s.free][:, s.free]

    def modal_state():
        proj = lambda z: phi[:, -1] @ (Mff @ z[s.free])
        return np.array([proj(s.u), dt * proj(s.v), dt * dt * proj(s.a)])

    st.initialise()
    X = [modal_state()]
    for _ in range(60):
        st.step()
        X.append(modal_state())
    X = np.array(X)
    A = amplification_matrix(W, rho_inf)
    # every step is the single-dof generalised-alpha map of that mode
    assert np.allclose(X[1:], X[:-1] @ A.T, rtol=1e-7, atol=1e-9 * np.abs(X[0]).max())
    assert abs(spectral_radius(W, rho_inf) / rho_inf - 1.0) < 0.01
    # and the lowest mode is (nearly) undamped: radius 1 - O((w dt)^4)
    assert spectral_radius(w[0] * dt, rho_inf) > 1.0 - 1e-4
    # the highest mode decays at rate rho_inf per step; the amplification matrix has a (near) triple
    # root -rho_inf as omega dt -> oo, so |X_n| ~ n^2 rho^n and the 60-step mean rate sits a few % above
    assert np.all(np.linalg.norm(X, axis=1) <= (np.arange(61) + 1.0) ** 2 * rho_inf ** np.arange(61)
                  * np.linalg.norm(X[0]) * 1.01)
    rate = (np.linalg.norm(X[-1]) / np.linalg.norm(X[0])) ** (1 / 60)
    print(f"rho_inf={rho_inf}: omega_max dt={W:.3g}, spectral radius={spectral_radius(W, rho_inf):.5f}, "
          f"measured decay per step over 60 steps={rate:.5f}")
    assert abs(rate / rho_inf - 1.0) < 0.08


def test_newmark_does_not_damp_highest_mode():
    assert abs(spectral_radius(1e4, beta=0.25, gamma=0.5) - 1.0) < 1e-12


def test_svk_tangent_is_consistent_and_small_strain_limit_is_linear():
    mat = StVenantKirchhoff.from_young(RHO, E, NU)
    s = plate(nx=8, ny=2, material=mat)
    rng = np.random.default_rng(2)
    u = 1e-2 * rng.standard_normal(s.N)
    du = rng.standard_normal(s.N)
    h = 1e-6
    fd = (s.internal_force(u + h * du) - s.internal_force(u - h * du)) / (2 * h)
    assert np.linalg.norm(fd - s.tangent(u) @ du) <= 1e-7 * np.linalg.norm(fd)
    assert abs(s.tangent(0 * u) - s.K).max() <= 1e-12 * abs(s.K).max()
    # strain energy derivative is the internal force
    de = (s.strain_energy(u + h * du) - s.strain_energy(u - h * du)) / (2 * h)
    assert abs(de - s.internal_force(u) @ du) <= 1e-6 * abs(de)


def test_svk_dynamic_newton_converges_quadratically():
    mat = StVenantKirchhoff.from_young(RHO, 3e8, NU)
    s = Structure(rectangle(0.0, L, -H / 2, H / 2, 20, 2, "tri"), mat, clamps="left", gravity=(0.0, -9.81))
    st = GeneralizedAlpha(s, dt=0.05, rho_inf=0.8)
    for _ in range(10):
        st.step()
    assert max(st.newton_iterations) <= 8
    assert s.wetted("right").displacement_at([[L, 0.0]])[0, 1] < -0.01      # large deflection, falls


def test_modified_newton_reaches_the_same_state_with_fewer_factorisations():
    """reuse_jacobian keeps the LU across iterations and steps: same large-deflection trajectory to Newton's
    tolerance, and fewer factorisations than iterations."""
    mat = StVenantKirchhoff.from_young(RHO, 3e8, NU)
    runs = []
    for reuse in (False, True):
        s = Structure(rectangle(0.0, L, -H / 2, H / 2, 20, 2, "tri"), mat, clamps="left", gravity=(0.0, -9.81))
        st = GeneralizedAlpha(s, dt=0.01, rho_inf=0.8, rtol=1e-10, reuse_jacobian=reuse)
        calls = []
        original = st._nonlinear_factor

        def counting(u, fresh=False, _f=original, _c=calls, _st=st):
            _c.append(fresh or _st._reused is None)
            return _f(u, fresh=fresh)
        st._nonlinear_factor = counting
        for _ in range(30):
            st.step()
        runs.append((s.u.copy(), sum(calls), len(calls)))
    (u_full, _, _), (u_mod, factorised, iterations) = runs
    assert np.abs(u_mod - u_full).max() <= 1e-7 * np.abs(u_full).max()
    assert np.abs(u_full).max() > 1e-3
    assert factorised < iterations


def test_rayleigh_damping_gives_the_requested_damping_ratio():
    from fem.timestep import rayleigh_coefficients
    s = plate()
    f, modes = natural_frequencies(s, 2)
    zeta = 0.02
    ab = rayleigh_coefficients(zeta, f[0], f[1])
    s.u = 1e-3 * modes[:, 0] / np.abs(modes[:, 0]).max()
    T = 1.0 / f[0]
    st = Newmark(s, dt=T / 100, rayleigh=ab)
    tip = s.wetted("right")
    y = [tip.displacement_at([[L, 0.0]])[0, 1]]
    for _ in range(400):
        st.step()
        y.append(tip.displacement_at([[L, 0.0]])[0, 1])
    y = np.array(y)
    peaks = [i for i in range(1, len(y) - 1) if y[i] > y[i - 1] and y[i] >= y[i + 1] and y[i] > 0]
    delta = np.log(y[peaks[0]] / y[peaks[-1]]) / (len(peaks) - 1)     # logarithmic decrement
    assert abs(delta / (2 * np.pi * zeta / np.sqrt(1 - zeta ** 2)) - 1.0) < 0.02


def test_predict_solve_accept_restore_for_implicit_coupling():
    """solve() always starts from the accepted state, so coupling iterations can repeat it; predict() and
    restore() never change the accepted state."""
    mat = StVenantKirchhoff.from_young(RHO, 3e8, NU)
    s = Structure(rectangle(0.0, L, -H / 2, H / 2, 10, 1, "quad"), mat, clamps="left")
    w = s.wetted("top")
    st = GeneralizedAlpha(s, dt=0.01, rho_inf=0.9)
    F = np.tile([0.0, -1.0], (w.n_facets * 2, 1))
    w.apply_facet_forces(F)
    st.step()
    st.predict()
    x_pred = w.coordinates(2).copy()
    st.solve()
    u_first = s.u.copy()
    w.apply_facet_forces(3 * F)
    st.solve()
    assert not np.allclose(s.u, u_first)
    w.apply_facet_forces(F)
    st.solve()
    assert np.array_equal(s.u, u_first) or np.allclose(s.u, u_first, rtol=1e-12, atol=1e-15)
    st.restore()
    assert np.isclose(s.t, 0.01)
    assert not np.allclose(x_pred, w.coordinates(2))

"""The seed's operators: skew-adjointness of G and D, and agreement with a brute-force O(N^2) sum."""
import numpy as np

from sphcouple import LaminarViscosity
from sphcouple.kernels import kernel_dfdq_over_q
from sphcouple.operators import divergence, gradient, inner, laplacian

from conftest import disordered_fluid


def test_skew_adjoint_G_D(dim):
    """<G{p}, v> + <p, D{v}> = 0 to round-off on random fields in a disordered periodic box."""
    sim = disordered_fluid(dim, n_side=14 if dim == 2 else 8)
    f = sim.fluid
    rng = np.random.default_rng(1)
    p = rng.normal(size=f.n)
    v = rng.normal(size=(f.n, dim))
    G, D = gradient(f, p), divergence(f, v)
    gv, pd = inner(f, G, v), inner(f, p, D)
    vol = f.mass / f.rho
    scale = np.dot(vol, np.linalg.norm(G, axis=1) * np.linalg.norm(v, axis=1)) + np.dot(vol, np.abs(p * D))
    assert abs(gv) > 1e-3 * scale  # the two products are not trivially zero
    assert abs(gv + pd) <= 1e-12 * scale


def _brute_force(f, p, v):
    """O(N^2) minimum-image reference of G{p}, D{v}, L{v} (grad w with the fluid's lattice factor)."""
    n, d, h = f.n, f.dim, f.h
    x = f.pos[:, :d]
    G = np.zeros((n, d))
    D = np.zeros(n)
    L = np.zeros((n, d))
    for a in range(n):
        r = x[a] - x
        r -= np.round(r)  # unit periodic box
        q = np.linalg.norm(r, axis=1) / h
        nb = (q < 2.0) & (np.arange(n) != a)
        F = f._grad_norm * np.array([kernel_dfdq_over_q(f.kernel.kind, qq) for qq in q[nb]])
        grad = F[:, None] * r[nb]
        m, rho = f.mass[nb], f.rho[nb]
        G[a] = f.rho[a] * ((m * (p[a] / f.rho[a] ** 2 + p[nb] / rho**2))[:, None] * grad).sum(0)
        D[a] = -((m * ((v[a] - v[nb]) * grad).sum(1)).sum()) / f.rho[a]
        L[a] = 2.0 * (((m / rho) * F)[:, None] * (v[a] - v[nb])).sum(0)
    return G, D, L


def test_operators_match_brute_force(dim):
    """The cell-list pair loops find exactly the pairs of an all-pairs search (periodic images included)."""
    sim = disordered_fluid(dim, n_side=9 if dim == 2 else 8, viscosity=LaminarViscosity(0.01))
    f = sim.fluid
    rng = np.random.default_rng(2)
    p = rng.normal(size=f.n)
    v = rng.normal(size=(f.n, dim))
    G, D, L = _brute_force(f, p, v)
    for name, ours, ref in (("G", gradient(f, p), G), ("D", divergence(f, v), D), ("L", laplacian(f, v), L)):
        assert np.abs(ours - ref).max() <= 1e-11 * np.abs(ref).max(), name

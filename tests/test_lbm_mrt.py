"""The compiled collision operators against dense reference operators built
here from their definitions, and the linear stability of the rest state.

Reference MRT: Suga et al. (2015) moment polynomials, Gram-Schmidt
orthogonalised in the lattice-weighted inner product, with the paper's
relaxation rates; collision f* = f - M^-1 [S M (f - feq) - (I - S/2) M Fbar]
(Guo forcing in moment space). A single periodic cell streams onto itself, so
one step of a 1x1x1 lattice is one pure collision.
"""
import numpy as np
import pytest

from rockscour import _core

C = np.array([(q % 3 - 1, (q // 3) % 3 - 1, q // 9 - 1) for q in range(27)], float)
W1 = {0: 2 / 3, 1: 1 / 6, -1: 1 / 6}
W = np.array([W1[int(a)] * W1[int(b)] * W1[int(c)] for a, b, c in C])


def suga_polynomials():
    x, y, z = C.T
    c2 = x * x + y * y + z * z
    rows = [np.ones(27), x, y, z, c2, 2 * x * x - y * y - z * z, y * y - z * z,
            x * y, y * z, z * x, 3 * c2 * x, 3 * c2 * y, 3 * c2 * z,
            4.5 * c2 ** 2 * x, 4.5 * c2 ** 2 * y, 4.5 * c2 ** 2 * z,
            1.5 * c2 ** 2, 4.5 * c2 ** 3,
            3 * (2 * x * x - y * y - z * z) * c2, 3 * (y * y - z * z) * c2,
            3 * x * y * c2, 3 * y * z * c2, 3 * z * x * c2,
            x * (y * y - z * z), y * (z * z - x * x), z * (x * x - y * y), x * y * z]
    return np.array(rows)


def gram_schmidt(rows, weights):
    out = []
    for r in rows:
        v = r.copy()
        for u in out:
            v -= (np.sum(weights * v * u) / np.sum(weights * u * u)) * u
        assert np.sum(weights * v * v) > 1e-10, "dependent moment polynomial"
        out.append(v)
    return np.array(out)


def suga_rates(tau):
    s_nu = 1 / tau
    s_q = 8 * (2 - s_nu) / (8 - s_nu)
    return np.array([0, 0, 0, 0, 1.54, s_nu, s_nu, s_nu, s_nu, s_nu, s_q, s_q, s_q,
                     1.83, 1.83, 1.83, 1.4, 1.61, 1.98, 1.98, 1.98, 1.98, 1.98,
                     1.74, 1.74, 1.74, 1.74])


def dense_collision_matrix(tau, weighted=True):
    M = gram_schmidt(suga_polynomials(), W if weighted else np.ones(27))
    return np.linalg.solve(M, np.diag(suga_rates(tau)) @ M)


def equilibrium(rho, u):
    cu = C @ u
    return W * rho * (1 + 3 * cu + 4.5 * cu ** 2 - 1.5 * u @ u)


def guo(u, F):
    cu = C @ u
    return W * (3 * (C @ F - u @ F) + 9 * cu * (C @ F))


def one_cell(collision, tau, gravity=(0.0, 0.0, 0.0)):
    s = _core.FluidSettings()
    s.shape = [1, 1, 1]
    s.tau = tau
    s.collision = getattr(_core.CollisionModel, collision)
    s.gravity = list(gravity)
    return _core.FluidLattice(s)


def random_state(rng):
    u = rng.uniform(-0.05, 0.05, 3)
    return equilibrium(1.0 + rng.uniform(-0.05, 0.05), u) * (1 + rng.uniform(-0.05, 0.05, 27))


# The random single-cell states reach lattice Mach 0.15 on purpose (a wide test of the algebra).
@pytest.mark.filterwarnings("ignore::rockscour.MachWarning")
@pytest.mark.parametrize("tau", [0.51, 0.6, 1.0, 2.5])
@pytest.mark.parametrize("gravity", [(0.0, 0.0, 0.0), (1e-3, -2e-3, 5e-4)])
@pytest.mark.parametrize("collision", ["mrt", "bgk"])
def test_collision_matches_dense_reference(collision, tau, gravity):
    rng = np.random.default_rng(7)
    g = np.array(gravity)
    K = dense_collision_matrix(tau) if collision == "mrt" else np.eye(27) / tau
    worst = 0.0
    for _ in range(5):
        f = random_state(rng)
        lattice = one_cell(collision, tau, gravity)
        lattice.set_populations(f.reshape(27, 1))
        lattice.step(1)
        rho = f.sum()
        F = rho * g
        u = (C.T @ f + 0.5 * F) / rho
        Fbar = guo(u, F)
        expected = f - K @ (f - equilibrium(rho, u)) + (np.eye(27) - 0.5 * K) @ Fbar
        got = lattice.populations()[:, 0]
        worst = max(worst, np.max(np.abs(got - expected)) / np.max(np.abs(expected)))
    print(f"{collision} tau={tau} gravity={gravity}: max relative deviation {worst:.2e}")
    assert worst < 1e-13


def test_dense_operator_is_block_diagonal_in_hermite_classes():
    """The claim MrtSuga.hpp is built on: Suga's weighted-orthogonal moments
    each lie in one symmetry class of the tensor Hermite basis."""
    P = {0: lambda c: np.ones_like(c), 1: lambda c: c, 2: lambda c: 3 * c * c - 1}
    T = np.array([P[a](C[:, 0]) * P[b](C[:, 1]) * P[c](C[:, 2])
                  for c in range(3) for b in range(3) for a in range(3)])
    K = dense_collision_matrix(0.7)
    KT = T @ K @ np.linalg.inv(T)  # K acting on tensor-basis moments
    cls = [tuple(sorted((a, b, c))) for c in range(3) for b in range(3) for a in range(3)]
    off_class = max(abs(KT[i, j]) for i in range(27) for j in range(27) if cls[i] != cls[j])
    print("largest coupling between classes", off_class)
    assert off_class < 1e-12


def rest_state_amplification(tau, weighted, n=16):
    """Largest |eigenvalue| of one linearised step (collide, stream) about
    rest, over the Fourier modes of an n^3 periodic box."""
    K = dense_collision_matrix(tau, weighted)
    E = W[:, None] * (1 + 3 * C @ C.T)  # feq linearised: f -> w (rho' + 3 c.j')
    collide = E + (np.eye(27) - K) @ (np.eye(27) - E)
    k = 2 * np.pi * np.arange(n) / n
    kx, ky, kz = np.meshgrid(k, k, k, indexing="ij")
    kv = np.stack([kx.ravel(), ky.ravel(), kz.ravel()], 1)
    stream = np.exp(-1j * kv @ C.T)  # (modes, 27)
    A = stream[:, :, None] * collide[None, :, :]
    return float(np.abs(np.linalg.eigvals(A)).max())


def test_weighted_moments_make_rest_state_stable():
    for tau in (0.52, 0.6, 1.0):
        weighted = rest_state_amplification(tau, True)
        plain = rest_state_amplification(tau, False)
        print(f"tau={tau}: amplification per step, weighted {weighted:.6f}, plain {plain:.6f}")
        assert weighted < 1 + 1e-10
        assert plain > 1.005  # why the plain dot product is not used


def test_fluid_at_rest_stays_at_rest():
    """Round-off noise on a 16^3 rest state decays with the compiled MRT."""
    rng = np.random.default_rng(3)
    s = _core.FluidSettings()
    s.shape = [16, 16, 16]
    s.tau = 0.6
    lattice = _core.FluidLattice(s)
    f = lattice.populations()
    f *= 1 + 1e-6 * rng.standard_normal(f.shape)
    lattice.set_populations(f)
    u0 = np.abs(lattice.velocity()).max()
    lattice.step(600)
    u1 = np.abs(lattice.velocity()).max()
    print(f"max |u| from {u0:.2e} to {u1:.2e} over 600 steps")
    assert u1 < u0


@pytest.mark.parametrize("collision", ["mrt", "bgk"])
def test_vectorised_lines_match_dense_collide_and_stream(collision):
    """On a periodic box wide enough for the SIMD line path (x = 1..nx-2 in
    packs, ends cell by cell), one step equals dense collision per cell
    followed by periodic streaming."""
    nx, ny, nz, tau, g = 21, 5, 4, 0.7, np.array([2e-4, 0.0, -1e-4])
    rng = np.random.default_rng(11)
    s = _core.FluidSettings()
    s.shape = [nx, ny, nz]
    s.tau = tau
    s.collision = getattr(_core.CollisionModel, collision)
    s.gravity = list(g)
    lattice = _core.FluidLattice(s)
    cells = nx * ny * nz
    f = np.array([random_state(rng) for _ in range(cells)]).T  # (27, cells)
    lattice.set_populations(f)
    lattice.step(1)
    K = dense_collision_matrix(tau) if collision == "mrt" else np.eye(27) / tau
    # The stored state is post-collision: a step pulls it, f(x) <- f*(x - c),
    # then collides.
    streamed = np.empty_like(f)
    grid = f.reshape(27, nz, ny, nx)
    for q in range(27):
        cx, cy, cz = C[q].astype(int)
        streamed[q] = np.roll(grid[q], (cz, cy, cx), axis=(0, 1, 2)).ravel()
    expected = np.empty_like(f)
    for i in range(cells):
        fi = streamed[:, i]
        rho = fi.sum()
        u = (C.T @ fi + 0.5 * rho * g) / rho
        expected[:, i] = (fi - K @ (fi - equilibrium(rho, u))
                          + (np.eye(27) - 0.5 * K) @ guo(u, rho * g))
    got = lattice.populations()
    dev = np.max(np.abs(got - expected)) / np.max(np.abs(expected))
    print(f"{collision}: max relative deviation over {cells} cells {dev:.2e}")
    assert dev < 1e-13

"""Conservation: mass to round-off in closed boxes (periodic, walls, solid
cells, forcing, LES); momentum to round-off without force and growing by
exactly M g per step with a body acceleration g."""
import numpy as np
import pytest


def random_state(L, shape, amplitude, seed, mean=(0.0, 0.0, 0.0)):
    nx, ny, nz = shape
    rng = np.random.default_rng(seed)
    u = amplitude * rng.uniform(-1, 1, (3, nz, ny, nx)) + np.reshape(mean, (3, 1, 1, 1))
    L.initialise(1 + 0.01 * rng.uniform(-1, 1, (nz, ny, nx)), u)


def mass_drift(L, steps):
    m0 = L.total_mass()
    L.step(steps)
    m1 = L.total_mass()
    return m0, (m1 - m0) / m0


def test_mass_periodic_mrt_gravity(make_lattice):
    shape = (16, 16, 16)
    L = make_lattice(shape, tau=0.6, collision="mrt", gravity=(1e-5, -2e-5, 3e-5))
    assert L.variant.forcing and not L.variant.walls
    random_state(L, shape, 0.02, seed=10)
    m0, drift = mass_drift(L, 1000)
    print("periodic MRT + gravity: mass", m0, "relative drift after 1000 steps", drift)
    assert abs(drift) < 1e-12


def test_mass_bgk_walls_and_solid(make_lattice):
    shape = (14, 12, 10)
    nx, ny, nz = shape
    L = make_lattice(shape, tau=0.6, collision="bgk",
                     faces={f: "no_slip" for f in ("x-", "x+", "y-", "y+", "z-", "z+")})
    solid = np.zeros((nz, ny, nx), np.uint8)
    solid[3:7, 4:9, 5:9] = 1
    L.set_solid(solid)
    assert (L.cell_kinds()[solid == 1] == 2).all()
    random_state(L, shape, 0.03, seed=11)
    m0, drift = mass_drift(L, 1000)
    fluid_cells = int((solid == 0).sum())
    print("closed BGK box with solid block: fluid cells", fluid_cells, "mass", m0,
          "relative drift", drift)
    assert m0 == pytest.approx(fluid_cells, rel=0.01)  # solid cells not counted
    assert abs(drift) < 1e-12
    u = L.velocity()
    assert np.all(u[:, solid == 1] == 0)


def test_mass_mrt_les(make_lattice):
    shape = (12, 12, 12)
    L = make_lattice(shape, tau=0.6, collision="mrt", les=True)
    assert L.variant.les
    random_state(L, shape, 0.03, seed=12)
    m0, drift = mass_drift(L, 1000)
    print("periodic MRT + LES: mass", m0, "relative drift", drift,
          "max nu_t", L.eddy_viscosity().max())
    assert L.eddy_viscosity().max() > 0
    assert abs(drift) < 1e-12


def momentum(L):
    return np.einsum("zyx,azyx->a", L.density(), L.velocity())


@pytest.mark.parametrize("collision", ["bgk", "mrt"])
def test_momentum_periodic_no_force(collision, make_lattice):
    shape = (12, 10, 8)
    L = make_lattice(shape, tau=0.6, collision=collision)
    random_state(L, shape, 0.02, seed=13, mean=(0.01, -0.006, 0.004))
    p0 = momentum(L)
    L.step(100)
    p1 = momentum(L)
    scale = np.einsum("zyx,azyx->a", L.density(), np.abs(L.velocity()))
    change = np.abs(p1 - p0) / scale
    print(collision, "momentum", p0, "relative change after 100 steps", change)
    assert np.all(change < 1e-12)


@pytest.mark.parametrize("collision", ["bgk", "mrt"])
def test_momentum_grows_by_mass_times_gravity(collision, make_lattice):
    shape = (12, 10, 8)
    g = np.array([2e-6, -1e-6, 3e-6])
    L = make_lattice(shape, tau=0.6, collision=collision, gravity=tuple(g))
    random_state(L, shape, 0.02, seed=14, mean=(0.01, -0.006, 0.004))
    mass = L.total_mass()
    p0 = momentum(L)
    steps = 100
    L.step(steps)
    gained = momentum(L) - p0
    expected = steps * mass * g
    rel = np.abs(gained - expected) / np.abs(expected)
    print(collision, "momentum gained", gained, "expected", expected, "relative error", rel)
    assert np.all(rel < 1e-10)

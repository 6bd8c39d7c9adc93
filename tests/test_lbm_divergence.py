"""Divergence detection: a run that blows up raises DivergenceError naming the
step and the cell where it happened; stable runs never raise."""
import math
import re

import numpy as np
import pytest

from rockscour import DivergenceError, Fluid, _core

MESSAGE = re.compile(r"fluid diverged at step (\d+) in cell \((\d+), (\d+), (\d+)\): "
                     r"density (\S+), speed (\S+) ")
SHAPE = (18, 16, 14)  # distinct extents: an axis mix-up in the reported cell shows


def c_vectors():
    q = np.arange(27)
    return np.stack([q % 3 - 1, (q // 3) % 3 - 1, q // 9 - 1], axis=1)


def pre_collision_moments(populations, shape):
    """Density and velocity the next step sees in every cell of a periodic box:
    the populations pulled from the upstream neighbours, f_q(x) = f*_q(x - c_q)."""
    nx, ny, nz = shape
    f = populations.reshape(27, nz, ny, nx)
    c = c_vectors()
    pulled = np.stack([np.roll(f[q], shift=(c[q, 2], c[q, 1], c[q, 0]), axis=(0, 1, 2))
                       for q in range(27)])
    rho = pulled.sum(axis=0)
    j = np.einsum("qa,qzyx->azyx", c.astype(float), pulled)
    return rho, j / rho


def unstable_lattice():
    """Nearly inviscid BGK (tau = 0.5005) with a strong random velocity field."""
    s = _core.FluidSettings()
    s.shape = list(SHAPE)
    s.collision = _core.CollisionModel.bgk
    s.tau = 0.5005
    s.max_mach = 0.4
    L = _core.FluidLattice(s)
    nx, ny, nz = SHAPE
    rng = np.random.default_rng(1)
    L.initialise(np.ones((nz, ny, nx)), 0.12 * rng.uniform(-1, 1, (3, nz, ny, nx)))
    return L


def test_blow_up_is_caught_at_the_step_it_happens():
    assert issubclass(DivergenceError, RuntimeError)
    assert DivergenceError is _core.DivergenceError
    L = unstable_lattice()
    with pytest.raises(DivergenceError) as info:
        L.step(3000)
    message = str(info.value)
    print(message)
    m = MESSAGE.match(message)
    assert m, message
    step, i, j, k = (int(v) for v in m.groups()[:4])
    density, speed = float(m.group(5)), float(m.group(6))
    assert info.value.step == step and info.value.cell == (i, j, k)  # also as attributes
    nx, ny, nz = SHAPE
    assert 1 < step < 3000 and L.steps == step
    assert 0 <= i < nx and 0 <= j < ny and 0 <= k < nz
    # the reported state is beyond the limits (density in (0, 1000), speed < 1)
    assert not (0 < density < 1000 and speed < 1), message

    # An identical lattice runs step - 1 steps without error and stays finite.
    again = unstable_lattice()
    again.step(step - 1)
    assert again.steps == step - 1
    f = again.populations()
    rho_now, u_now = again.density(), again.velocity()
    assert np.isfinite(f).all() and np.isfinite(rho_now).all() and np.isfinite(u_now).all()
    # BGK without force keeps rho and j in the collision, so these are the
    # moments step - 1 checked: all within the limits.
    speed_now = np.sqrt((u_now ** 2).sum(axis=0))
    print("after step", step - 1, ": max speed", speed_now.max(), "density range",
          rho_now.min(), rho_now.max())
    assert speed_now.max() < 1 and rho_now.min() > 0 and rho_now.max() < 1000

    # What step `step` sees, computed here from the saved populations: the
    # first cell (x fastest) beyond the limits is the one reported.
    rho_next, u_next = pre_collision_moments(f, SHAPE)
    speed_next = np.sqrt((u_next ** 2).sum(axis=0))
    bad = ~((rho_next > 0) & (rho_next < 1000) & (speed_next ** 2 < 1))
    print("cells beyond the limits at step", step, ":", int(bad.sum()))
    assert bad.any()
    first = int(np.flatnonzero(bad.ravel())[0])
    assert first == i + nx * (j + ny * k), (first, (i, j, k))
    for reported, computed in ((density, rho_next[k, j, i]), (speed, speed_next[k, j, i])):
        if math.isfinite(computed):
            assert reported == pytest.approx(computed, rel=1e-5)
        else:
            assert not math.isfinite(reported)

    # The next single step raises with the same step and cell.
    with pytest.raises(DivergenceError) as info2:
        again.step(1)
    print(info2.value)
    assert MESSAGE.match(str(info2.value)).groups()[:4] == m.groups()[:4]


def test_checkpoint_restores_the_run_exactly():
    L = unstable_lattice()
    L.step(20)
    saved = L.populations(zero_centred=True)  # the stored form round-trips bit-exactly
    L.step(10)
    restored = unstable_lattice()
    restored.set_populations(saved, 20, zero_centred=True)
    assert restored.steps == 20
    restored.step(10)
    print("restored steps", restored.steps)
    assert restored.steps == 30
    assert np.array_equal(restored.populations(), L.populations())


def test_speed_limit_setting_is_used():
    s = _core.FluidSettings()
    s.shape = [5, 4, 3]
    s.max_mach = 0.2
    s.divergence_speed_max = 0.05
    L = _core.FluidLattice(s)
    L.initialise_uniform(1.0, (0.0, 0.06, 0.0))
    with pytest.raises(DivergenceError) as info:
        L.step(5)
    print(info.value)
    m = MESSAGE.match(str(info.value))
    assert m.groups()[:4] == ("1", "0", "0", "0")  # first step, first cell
    assert float(m.group(6)) == pytest.approx(0.06, rel=1e-5)
    assert "speed < 0.05" in str(info.value)
    # the same flow under the default limit runs on
    s.divergence_speed_max = 1.0
    L = _core.FluidLattice(s)
    L.initialise_uniform(1.0, (0.0, 0.06, 0.0))
    L.step(5)


def test_density_limit_setting_is_used():
    s = _core.FluidSettings()
    s.shape = [5, 4, 3]
    s.divergence_density_max = 1.5
    L = _core.FluidLattice(s)
    rho = np.ones((3, 4, 5))
    # One dense cell: step 1 pulls 8/27 of it back (rest population) plus
    # 19/27 of unit density from its neighbours: 8/27*3 + 19/27 = 1.59 > 1.5.
    rho[2, 1, 3] = 3.0
    L.initialise(rho, np.zeros((3, 3, 4, 5)))
    with pytest.raises(DivergenceError) as info:
        L.step(3)
    print(info.value)
    m = MESSAGE.match(str(info.value))
    assert m.groups()[:4] == ("1", "3", "1", "2")
    assert "density < 1.5" in str(info.value)
    assert float(m.group(5)) == pytest.approx(8 / 27 * 3 + 19 / 27, rel=1e-5)


def test_fluid_run_raises_divergence():
    # SI wrapper: tau = 0.5005 and a 0.1 lattice velocity field
    f = Fluid((12, 10, 8), dx=1.0, nu=1.0 / 6000.0, dt=1.0, collision="bgk", max_mach=0.4)
    assert f.tau == pytest.approx(0.5005)
    rng = np.random.default_rng(2)
    f.initialise(velocity=0.12 * rng.uniform(-1, 1, (3, 8, 10, 12)))
    with pytest.raises(DivergenceError) as info:
        f.run(3000)
    print(info.value)
    assert MESSAGE.match(str(info.value))
    assert f.lattice.steps == int(MESSAGE.match(str(info.value)).group(1))


@pytest.mark.parametrize("collision", ["bgk", "mrt"])
def test_small_perturbation_of_rest_decays(collision, make_lattice):
    """A stable scene (tau = 0.6, periodic, velocity noise 1e-4) never trips the
    detector and its noise decays."""
    n = 16
    L = make_lattice((n, n, n), tau=0.6, collision=collision)
    rng = np.random.default_rng(4)
    L.initialise(np.ones((n, n, n)), 1e-4 * rng.uniform(-1, 1, (3, n, n, n)))
    L.step(400)
    u = L.velocity()
    print(collision, "max |u| after 400 steps", np.abs(u).max())
    assert np.abs(u).max() < 1e-4

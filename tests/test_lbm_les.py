"""WALE subgrid model (Nicoud & Ducros 1999) inside the lattice:
nu_t = (Cw D)^2 (Sd:Sd)^(3/2) / ((S:S)^(5/2) + (Sd:Sd)^(5/4)), D = 1."""
import math
import re

import numpy as np
import pytest

from rockscour import Fluid, _core

from conftest import _make_settings
from rockscour.validation.lbm_cases import taylor_green_fields


def wale(g, c_wale):
    """WALE eddy viscosity from velocity gradients g[a, b] = d u_a / d x_b (3, 3, ...)."""
    s = 0.5 * (g + np.swapaxes(g, 0, 1))
    g2 = np.einsum("ik...,kj...->ij...", g, g)
    sd = 0.5 * (g2 + np.swapaxes(g2, 0, 1))
    trace = np.einsum("ii...->...", g2) / 3.0
    for i in range(3):
        sd[i, i] -= trace
    sdsd = np.einsum("ij...,ij...->...", sd, sd)
    ss = np.einsum("ij...,ij...->...", s, s)
    denom = ss ** 2.5 + sdsd ** 1.25
    out = np.zeros_like(denom)
    ok = denom > 0
    out[ok] = c_wale ** 2 * sdsd[ok] ** 1.5 / denom[ok]
    return out, ss


def central_gradient(u, periodic=(True, True, True)):
    """g[a, b] = d u_a / d x_b of u (3, nz, ny, nx) by central differences,
    one-sided at non-periodic ends (what the kernel does)."""
    g = np.zeros((3, 3) + u.shape[1:])
    for b, axis in ((0, 3), (1, 2), (2, 1)):
        if periodic[b]:
            g[:, b] = 0.5 * (np.roll(u, -1, axis=axis) - np.roll(u, 1, axis=axis))
        else:
            g[:, b] = np.gradient(u, axis=axis, edge_order=1)
    return g


def les_lattice(shape, u0, c_wale=0.5, faces=None, tau=0.6, collision="mrt"):
    L = _core.FluidLattice(_make_settings(shape, tau=tau, collision=collision, les=True,
                                          c_wale=c_wale, faces=faces))
    nx, ny, nz = shape
    L.initialise(np.ones((nz, ny, nx)), u0)
    return L


def test_wale_vanishes_in_pure_shear():
    """Couette flow u_x(z): g has the single entry du_x/dz, g.g = 0, so nu_t = 0."""
    s = _core.FluidSettings()
    s.shape = [4, 4, 16]
    s.tau = 0.6
    s.les = True
    s.set_face(4, _core.FaceRule(_core.FaceType.no_slip))
    s.set_face(5, _core.FaceRule(_core.FaceType.moving_wall, (0.05, 0.0, 0.0)))
    L = _core.FluidLattice(s)
    L.step(300)
    u = L.velocity()
    shear = np.abs(np.diff(u[0], axis=0)).max()
    nu_t = L.eddy_viscosity()
    # |S| = sqrt(2 S:S) = |du/dz| in pure shear
    scale = 0.5 ** 2 * shear
    print("Couette: max du/dz", shear, "max |u_y|, |u_z|", np.abs(u[1]).max(), np.abs(u[2]).max(),
          "max nu_t", nu_t.max(), "relative to Cw^2 |S|", nu_t.max() / scale)
    assert shear > 1e-3  # the flow is sheared
    assert np.all(nu_t >= 0)
    # A Smagorinsky model would give nu_t ~ Cw^2 |S| here. WALE's residual
    # scales as (delta/|S|)^3, delta being the tiny cross-flow gradient
    # (|u_z| ~ 1e-7) the walls leave; nine orders below is "vanishes".
    assert nu_t.max() < 1e-9 * scale


def taylor_green_one_step(n=16, amplitude=0.05):
    u0 = taylor_green_fields(n, amplitude)
    L = les_lattice((n, n, n), u0)
    u_lattice = L.velocity()
    print("time 0: max |u_lattice - u0|", np.abs(u_lattice - u0).max())
    np.testing.assert_allclose(u_lattice, u0, rtol=0, atol=1e-15)
    L.step(1)
    return u0, L.eddy_viscosity()


def test_wale_of_taylor_green_after_one_step():
    """After one step nu_t is the WALE formula of the initial field, with the
    central differences of the stored velocity."""
    u0, nu_t = taylor_green_one_step()
    expected, _ = wale(central_gradient(u0), 0.5)
    err = np.abs(nu_t - expected).max() / expected.max()
    print("TGV: max nu_t", nu_t.max(), "numpy WALE", expected.max(),
          "max relative deviation", err)
    assert expected.max() > 1e-4  # nu_t is not trivially zero
    assert err < 1e-10


def test_wale_of_taylor_green_against_exact_gradient():
    """The same nu_t against WALE of the exact gradient of the Taylor-Green
    field: every entry of the central-difference gradient is sin(k)/k times
    the exact one and WALE is homogeneous of degree 1 in g, so the ratio is
    sin(k)/k, an O(k^2) error."""
    n, amplitude = 16, 0.05
    _, nu_t = taylor_green_one_step(n, amplitude)
    k = 2 * math.pi / n
    x = (np.arange(n) + 0.5) * k
    Z, Y, X = np.meshgrid(x, x, x, indexing="ij")
    sx, cx, sy, cy, sz, cz = np.sin(X), np.cos(X), np.sin(Y), np.cos(Y), np.sin(Z), np.cos(Z)
    g = np.zeros((3, 3, n, n, n))
    g[0, 0], g[0, 1], g[0, 2] = cx * cy * cz, -sx * sy * cz, -sx * cy * sz
    g[1, 0], g[1, 1], g[1, 2] = sx * sy * cz, -cx * cy * cz, cx * sy * sz
    exact, _ = wale(amplitude * k * g, 0.5)
    big = exact > 1e-3 * exact.max()
    rel = np.abs(nu_t[big] / exact[big] - 1)
    print("TGV: max relative error against exact-gradient WALE", rel.max(), "bound k^2/6",
          k * k / 6, "1 - sin(k)/k", 1 - math.sin(k) / k)
    assert rel.max() < k * k / 6
    np.testing.assert_allclose(nu_t[big] / exact[big], math.sin(k) / k, rtol=1e-9)


@pytest.mark.parametrize("walls", [False, True])
def test_wale_of_random_field_after_one_step(walls):
    """Same check on a random field in a box of distinct extents, periodic or
    with no-slip z walls and free-slip y walls (one-sided differences there)."""
    shape = (10, 8, 6)
    nx, ny, nz = shape
    rng = np.random.default_rng(21)
    u0 = 0.02 * rng.uniform(-1, 1, (3, nz, ny, nx))
    faces = {"y-": "free_slip", "y+": "free_slip", "z-": "no_slip", "z+": "no_slip"} if walls else None
    L = les_lattice(shape, u0, c_wale=0.4, faces=faces)
    L.step(1)
    nu_t = L.eddy_viscosity()
    expected, _ = wale(central_gradient(u0, (True, not walls, not walls)), 0.4)
    err = np.abs(nu_t - expected).max() / expected.max()
    print("random field, walls" if walls else "random field, periodic", ": max nu_t", nu_t.max(),
          "max relative deviation", err)
    assert err < 1e-10


def test_wale_scales_with_c_squared():
    n = 8
    u0 = taylor_green_fields(n, 0.04)
    a = les_lattice((n, n, n), u0, c_wale=0.5)
    b = les_lattice((n, n, n), u0, c_wale=0.25)
    a.step(1)
    b.step(1)
    ratio = b.eddy_viscosity().max() / a.eddy_viscosity().max()
    print("nu_t(Cw=0.25)/nu_t(Cw=0.5)", ratio)
    assert ratio == pytest.approx(0.25, rel=1e-12)


def test_les_switch(make_lattice):
    off = make_lattice((4, 4, 4), les=False)
    assert off.variant.les is False
    with pytest.raises(RuntimeError) as info:
        off.eddy_viscosity()
    print("les off:", info.value)
    assert "les" in str(info.value)
    on = make_lattice((4, 4, 4), les=True)
    assert on.variant.les is True
    nu_t = on.eddy_viscosity()
    assert nu_t.shape == (4, 4, 4) and np.all(nu_t == 0)  # fluid at rest
    f = Fluid((4, 4, 4), dx=1e-3, dt=1e-3, les=False)
    with pytest.raises(RuntimeError):
        f.eddy_viscosity()
    g = Fluid((4, 4, 4), dx=1e-3, dt=1e-3, les=True)
    assert g.lattice.variant.les is True and g.eddy_viscosity().shape == (4, 4, 4)


@pytest.mark.parametrize("collision", ["mrt", "bgk"])
def test_les_restart_is_bitwise_with_its_velocity(collision):
    """Run 30 steps, or run 20, save populations (zero-centred) and the LES
    velocity, restore into a new lattice and run 10: the same bits. Walls,
    gravity and a random start exercise every LES path (line and cell)."""
    shape = (24, 10, 9)
    faces = {"z-": "no_slip", "z+": ("moving_wall", (0.03, 0.0, 0.0))}

    def lattice():
        L = _core.FluidLattice(_make_settings(shape, tau=0.5002, collision=collision, les=True,
                                              gravity=(1e-6, 0.0, -2e-6), faces=faces))
        rng = np.random.default_rng(11)
        nx, ny, nz = shape
        L.initialise(np.ones((nz, ny, nx)), 0.03 * rng.uniform(-1, 1, (3, nz, ny, nx)))
        return L

    whole = lattice()
    whole.step(20)
    saved = whole.populations(zero_centred=True), whole.les_velocity()
    whole.step(10)
    restored = lattice()
    restored.set_populations(saved[0], 20, zero_centred=True, les_velocity=saved[1])
    restored.step(10)
    assert restored.steps == 30
    assert np.array_equal(restored.populations(zero_centred=True), whole.populations(zero_centred=True))
    assert np.array_equal(restored.eddy_viscosity(), whole.eddy_viscosity())
    # without the LES velocity the restart recomputes it: equal to round-off only
    approximate = lattice()
    approximate.set_populations(saved[0], 20, zero_centred=True)
    approximate.step(10)
    gap = np.abs(approximate.populations() - whole.populations()).max()
    print(collision, "restart without les_velocity: largest population difference", gap)
    assert gap < 1e-12


def test_les_velocity_is_checked():
    L = _core.FluidLattice(_make_settings((4, 3, 2), les=True))
    f = L.populations(zero_centred=True)
    for bad, words in ((np.zeros((3, 2, 3, 5)), "les_velocity must have shape (3, 2, 3, 4)"),
                       (np.full((3, 2, 3, 4), np.nan), "les_velocity must be finite")):
        with pytest.raises(ValueError, match=re.escape(words)):
            L.set_populations(f, 0, True, les_velocity=bad)
    plain = _core.FluidLattice(_make_settings((4, 3, 2)))
    with pytest.raises(ValueError, match="no LES"):
        plain.set_populations(f, 0, True, les_velocity=np.zeros((3, 2, 3, 4)))
    with pytest.raises(RuntimeError, match="only with les=True"):
        plain.les_velocity()
    with pytest.raises(ValueError, match="steps = -1"):
        L.set_populations(f, -1)

"""Input validation of the fluid: every refused setting raises ValueError
(std::invalid_argument) whose message names the parameter and its limit."""
import math

import numpy as np
import pytest

from rockscour import Fluid, _core
from helpers_errors import refused

BAD_POSITIVE = [math.nan, math.inf, -math.inf, -1.0, 0.0]
GOOD = dict(dx=1e-3, nu=1e-6, rho=1000.0, dt=1e-4)


# -- lattice_units ---------------------------------------------------------

@pytest.mark.parametrize("name,unit", [("dx", "m"), ("nu", "m^2/s"), ("rho", "kg/m^3"),
                                       ("dt", "s")])
@pytest.mark.parametrize("value", BAD_POSITIVE)
def test_lattice_units_refuses_non_positive_or_non_finite(name, unit, value):
    args = dict(GOOD, **{name: value})
    refused(lambda: _core.lattice_units(**args), f"{name} = ", unit, "finite and > 0")


@pytest.mark.parametrize("value", BAD_POSITIVE)
def test_lattice_units_refuses_bad_velocity_pair(value):
    base = dict(dx=1e-3, nu=1e-6, rho=1000.0)
    refused(lambda: _core.lattice_units(**base, u_lattice=value, u_ref=1.0), "u_lattice",
            "finite and > 0")
    refused(lambda: _core.lattice_units(**base, u_lattice=0.05, u_ref=value), "u_ref",
            "finite and > 0")


def test_lattice_units_tau_too_small():
    # nu dt/dx^2 = 1e-14: tau = 0.5 + 3e-14 is (numerically) the inviscid limit.
    msg = refused(lambda: _core.lattice_units(dx=1e-2, nu=1e-6, rho=1000.0, dt=1e-12),
                  "tau", "> 0.5")
    assert "dt" in msg  # says what to change


def test_lattice_units_dt_xor_velocity_pair():
    base = dict(dx=1e-3, nu=1e-6, rho=1000.0)
    refused(lambda: _core.lattice_units(**base, dt=1e-4, u_lattice=0.05, u_ref=1.0),
            "dt", "u_lattice", "u_ref")
    refused(lambda: _core.lattice_units(**base, dt=1e-4, u_lattice=0.05), "dt", "u_lattice")
    refused(lambda: _core.lattice_units(**base), "dt", "u_lattice", "u_ref")
    refused(lambda: _core.lattice_units(**base, u_lattice=0.05), "u_lattice", "u_ref")
    refused(lambda: _core.lattice_units(**base, u_ref=1.0), "u_lattice", "u_ref")


def test_lattice_units_mach_limit():
    base = dict(dx=1e-3, nu=1e-6, rho=1000.0, u_ref=1.0)
    # u_lattice 0.06 -> Ma = 0.1039 > 0.1
    msg = refused(lambda: _core.lattice_units(**base, u_lattice=0.06), "Mach", "max_mach = 0.1")
    assert "0.1039" in msg
    ok = _core.lattice_units(**base, u_lattice=0.057)  # Ma = 0.0987
    print("accepted Mach", ok.mach)
    assert ok.mach == pytest.approx(0.057 * math.sqrt(3), rel=1e-14)
    raised = _core.lattice_units(**base, u_lattice=0.2, max_mach=0.4)  # Ma = 0.346
    assert raised.mach == pytest.approx(0.2 * math.sqrt(3), rel=1e-14)
    refused(lambda: _core.lattice_units(**base, u_lattice=0.25, max_mach=0.4), "max_mach = 0.4")


def test_mach_checked_when_dt_is_given_with_u_ref():
    # dx = 1 mm, dt = 1e-4 s: 1 m/s is 0.1 lattice units, Ma = 0.173
    base = dict(dx=1e-3, nu=1e-6, rho=1000.0, dt=1e-4)
    refused(lambda: _core.lattice_units(**base, u_ref=1.0), "Mach", "max_mach = 0.1")
    ok = _core.lattice_units(**base, u_ref=0.5)
    print("Mach with dt and u_ref", ok.mach)
    assert ok.mach == pytest.approx(0.05 * math.sqrt(3), rel=1e-14)
    assert _core.lattice_units(**base).mach == 0.0  # not checkable without u_ref


@pytest.mark.parametrize("max_mach", [0.41, 1.0, 0.0, -0.1, math.nan, math.inf])
def test_max_mach_range(max_mach):
    refused(lambda: _core.lattice_units(**GOOD, max_mach=max_mach), "max_mach", "0.4")
    s = _core.FluidSettings()
    s.shape = [2, 2, 2]
    s.max_mach = max_mach
    refused(lambda: _core.FluidLattice(s), "max_mach", "0.4")
    refused(lambda: Fluid((2, 2, 2), **GOOD, max_mach=max_mach), "max_mach", "0.4")


def test_lattice_units_values():
    dx, nu, rho, dt = 2e-3, 1.3e-6, 998.0, 7e-4
    u = _core.lattice_units(dx=dx, nu=nu, rho=rho, dt=dt)
    nu_lattice = nu * dt / (dx * dx)
    print("tau", u.tau, "nu_lattice", u.nu_lattice)
    assert u.nu_lattice == nu_lattice
    assert u.tau == 3.0 * nu_lattice + 0.5
    assert u.tau == pytest.approx(3 * nu * dt / dx ** 2 + 0.5, rel=1e-15)
    assert (u.dx, u.dt, u.rho, u.mach) == (dx, dt, rho, 0.0)
    assert u.velocity == pytest.approx(dx / dt, rel=1e-15)
    assert u.acceleration == pytest.approx(dx / dt ** 2, rel=1e-15)
    assert u.pressure == pytest.approx(rho * (dx / dt) ** 2, rel=1e-15)
    assert u.viscosity == pytest.approx(dx * dx / dt, rel=1e-15)
    assert u.force == pytest.approx(rho * (dx / dt) ** 2 * dx * dx, rel=1e-15)
    # viscosity round trip: nu_lattice in lattice units is nu
    assert u.nu_lattice * u.viscosity == pytest.approx(nu, rel=1e-15)

    v = _core.lattice_units(dx=dx, nu=nu, rho=rho, u_lattice=0.05, u_ref=0.5)
    print("dt from velocity", v.dt, "Mach", v.mach, "tau", v.tau)
    assert v.dt == 0.05 * dx / 0.5
    assert v.tau == 3.0 * (nu * v.dt / (dx * dx)) + 0.5
    assert v.mach == pytest.approx(0.05 * math.sqrt(3), rel=1e-14)
    assert 0.5 * 1 / v.velocity == pytest.approx(0.05, rel=1e-14)

    f = Fluid((3, 3, 3), dx=dx, nu=nu, rho=rho, dt=dt)
    assert f.tau == u.tau and f.lattice.settings.tau == u.tau


# -- FluidSettings / FluidLattice -----------------------------------------

@pytest.mark.parametrize("tau", [0.5, 0.49, 0.0, -1.0, math.nan, math.inf])
def test_settings_tau(tau, make_settings):
    s = make_settings((4, 4, 4), tau=tau)
    refused(lambda: _core.FluidLattice(s), "tau", "> 0.5")


def test_settings_tau_just_above_half_accepted(make_lattice):
    L = make_lattice((2, 2, 2), tau=0.5 + 1e-9)
    print("accepted tau", L.settings.tau)
    assert L.settings.tau > 0.5


def test_settings_shape(make_settings):
    for shape in ([0, 4, 4], [4, -1, 4], [4, 4, 0]):
        s = make_settings(shape)
        refused(lambda: _core.FluidLattice(s), "shape", "at least 1")


@pytest.mark.parametrize("kind,face", [("moving_wall", "z+"), ("velocity_inlet", "x-")])
def test_wall_velocity_mach(kind, face, make_settings):
    # |u| sqrt(3) = 0.1039 > max_mach 0.1, along a diagonal
    u = 0.06 / math.sqrt(2)
    faces = {face: (kind, (u, u, 0.0))}
    faces["z-" if face == "z+" else "x+"] = "no_slip" if face == "z+" else "pressure_outlet"
    s = make_settings((4, 4, 4), faces=faces)
    msg = refused(lambda: _core.FluidLattice(s), f"face {face}", "Mach", "max_mach = 0.1")
    assert "0.1039" in msg
    # just below the limit, and the same velocity with max_mach raised, are accepted
    make_ok = dict(faces)
    make_ok[face] = (kind, (0.057 / math.sqrt(2), 0.057 / math.sqrt(2), 0.0))
    _core.FluidLattice(make_settings((4, 4, 4), faces=make_ok))
    _core.FluidLattice(make_settings((4, 4, 4), faces=faces, max_mach=0.2))


def test_wall_velocity_mach_via_fluid():
    # dx/dt = 1 m/s per lattice velocity: 0.07 m/s -> Ma 0.121
    refused(lambda: Fluid((4, 4, 4), dx=1e-2, nu=1e-3, dt=1e-2,
                          boundaries={"z-": "no_slip", "z+": ("moving_wall", (0.07, 0, 0))}),
            "face z+", "max_mach = 0.1")


def test_wall_velocity_finite(make_settings):
    s = make_settings((4, 4, 4), faces={"z-": "no_slip", "z+": ("moving_wall", (math.nan, 0, 0))})
    refused(lambda: _core.FluidLattice(s), "velocity", "z+", "finite")


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_periodic_faces_come_in_pairs(axis, make_settings):
    lo, hi = "xyz"[axis] + "-", "xyz"[axis] + "+"
    s = make_settings((4, 4, 4), faces={hi: "no_slip"})  # lo stays periodic
    refused(lambda: _core.FluidLattice(s), f"face {lo} is periodic", f"{hi} is not", "pairs")
    s = make_settings((4, 4, 4), faces={lo: "free_slip"})
    refused(lambda: _core.FluidLattice(s), f"face {hi} is periodic", f"{lo} is not", "pairs")
    refused(lambda: Fluid((4, 4, 4), **GOOD, boundaries={lo: "no_slip"}), "periodic", "pairs")


def test_set_face_refusal_leaves_lattice_unchanged(make_lattice):
    rng = np.random.default_rng(5)
    u0 = 0.01 * rng.standard_normal((3, 4, 4, 4))
    L, ref = make_lattice((4, 4, 4)), make_lattice((4, 4, 4))
    L.initialise(np.ones((4, 4, 4)), u0)
    ref.initialise(np.ones((4, 4, 4)), u0)
    refused(lambda: L.set_face(1, _core.FaceRule(_core.FaceType.no_slip)), "x-", "x+", "pairs")
    assert L.settings.face(1).type == _core.FaceType.periodic
    assert L.variant.walls is False
    L.step(3)
    ref.step(3)
    assert np.array_equal(L.populations(), ref.populations())  # still the periodic box
    refused(lambda: L.set_face(6, _core.FaceRule()), "face index", "0..5")


@pytest.mark.parametrize("g", [(math.nan, 0, 0), (0, math.inf, 0), (0, 0, -math.inf)])
def test_gravity_finite(g, make_settings, make_lattice):
    s = make_settings((4, 4, 4), gravity=g)
    refused(lambda: _core.FluidLattice(s), "gravity", "finite")
    L = make_lattice((4, 4, 4))
    refused(lambda: L.set_gravity(list(g)), "gravity", "finite")
    assert L.variant.forcing is False
    refused(lambda: Fluid((4, 4, 4), **GOOD, gravity=g), "gravity", "finite")


def test_c_wale(make_settings):
    for c in (-0.1, math.nan):
        s = make_settings((4, 4, 4), les=True, c_wale=c)
        refused(lambda: _core.FluidLattice(s), "c_wale", ">= 0")


# -- Fluid (SI wrapper) -----------------------------------------------------

def test_fluid_unknown_face_and_rule():
    refused(lambda: Fluid((4, 4, 4), **GOOD, boundaries={"w+": "no_slip"}),
            "unknown face 'w+'", "x-")
    refused(lambda: Fluid((4, 4, 4), **GOOD, boundaries={"z-": "sticky", "z+": "no_slip"}),
            "face z-", "unknown rule 'sticky'", "no_slip")
    refused(lambda: Fluid((4, 4, 4), **GOOD, boundaries={"z-": "no_slip", "z+": "moving_wall"}),
            "z+", "moving_wall", "velocity")
    refused(lambda: Fluid((4, 4, 4), **GOOD, boundaries={"z-": ("no_slip", 1.0), "z+": "no_slip"}),
            "z-", "no_slip takes no value")
    refused(lambda: Fluid((4, 4, 4), **GOOD, collision="lbgk"), "collision", "'mrt'", "'bgk'")
    refused(lambda: Fluid((4, 0, 4), **GOOD), "shape")


# -- initial state ------------------------------------------------------------

def test_initial_array_sizes(make_lattice):
    nx, ny, nz = 5, 4, 3
    n = nx * ny * nz
    L = make_lattice((nx, ny, nz))
    rho, u = np.ones((nz, ny, nx)), np.zeros((3, nz, ny, nx))
    # grid arrays are checked against the grid's shape, named in (z, y, x) order
    refused(lambda: L.initialise(np.ones((nz, ny, nx + 1)), u), "rho", f"({nz}, {ny}, {nx})")
    refused(lambda: L.initialise(rho, np.zeros((2, nz, ny, nx))), "velocity",
            f"(3, {nz}, {ny}, {nx})")
    refused(lambda: L.set_populations(np.ones((26, n))), "populations", f"{27 * n}")
    refused(lambda: L.set_solid(np.zeros((nz, ny, nx + 1))), "solid", f"({nz}, {ny}, {nx})")
    L.initialise(rho, u)  # the right sizes are accepted


def test_initial_non_finite_and_fast_values(make_lattice):
    nx, ny, nz = 5, 4, 3
    L = make_lattice((nx, ny, nz))
    rng = np.random.default_rng(3)
    rho0 = 1 + 0.01 * rng.standard_normal((nz, ny, nx))
    u0 = 0.01 * rng.standard_normal((3, nz, ny, nx))
    L.initialise(rho0, u0)
    before = L.populations()
    i, j, k = 3, 2, 1
    cell = i + nx * (j + ny * k)
    for bad in (math.nan, math.inf):
        u = u0.copy()
        u[1, k, j, i] = bad
        refused(lambda: L.initialise(rho0, u), "initial velocity", "finite", f"(cell {cell})")
    for bad in (math.nan, 0.0, -1.0):
        r = rho0.copy()
        r[k, j, i] = bad
        refused(lambda: L.initialise(r, u0), "initial density", "finite and > 0", f"(cell {cell})")
    u = u0.copy()
    u[:, k, j, i] = (0.05, 0.03, 0.0)  # Ma = 0.101
    refused(lambda: L.initialise(rho0, u), f"cell {cell}", "Mach", "max_mach = 0.1")
    refused(lambda: L.initialise_uniform(1.0, (0.0, 0.0, 0.06)), "Mach", "max_mach")
    # nothing of the refused states reached the lattice
    assert np.array_equal(L.populations(), before)
    refused(lambda: Fluid((nx, ny, nz), **GOOD).initialise(
        velocity=np.full((3, nz, ny, nx), math.nan)), "initial velocity", "finite")


def test_set_populations_refuses_non_finite(make_lattice):
    L = make_lattice((4, 3, 2))
    rng = np.random.default_rng(0)
    L.initialise(np.ones((2, 3, 4)), 0.01 * rng.standard_normal((3, 2, 3, 4)))
    L.step(3)
    saved = L.populations()
    for bad in (math.nan, math.inf, -math.inf):
        f = saved.copy()
        f[7, 5] = bad
        refused(lambda: L.set_populations(f, 3), "populations", "finite")
    assert np.array_equal(L.populations(), saved)
    assert L.steps == 3


def test_settings_of_a_lattice_are_a_copy():
    s = _core.FluidSettings()
    s.shape = [4, 4, 4]
    L = _core.FluidLattice(s)
    view = L.settings
    view.tau = 0.9
    view.shape = [64, 64, 64]
    assert L.settings.tau == pytest.approx(0.6) and L.settings.shape == [4, 4, 4]
    L.step(1)  # the lattice is untouched
    refused(lambda: s.face(7), "face index")


def test_grid_arrays_must_have_grid_shape():
    s = _core.FluidSettings()
    s.shape = [5, 4, 3]
    L = _core.FluidLattice(s)
    refused(lambda: L.initialise(np.ones((5, 4, 3)), np.zeros((3, 3, 4, 5))), "rho", "(3, 4, 5)")
    refused(lambda: L.set_solid(np.zeros((5, 4, 3))), "solid mask", "(3, 4, 5)")

@pytest.mark.parametrize("name, value, words", [
    ("stop_mach", math.nan, ("stop_mach", "(max_mach = 0.1, 1]")),
    ("stop_mach", 0.1, ("stop_mach = 0.1", "(max_mach = 0.1, 1]")),  # must exceed max_mach
    ("stop_mach", 1.01, ("stop_mach = 1.01", "1]")),
    ("divergence_density_max", 1.0, ("divergence_density_max = 1", "> 1")),
    ("divergence_density_max", math.inf, ("divergence_density_max", "finite")),
])
def test_stop_limits_are_checked(name, value, words):
    s = _core.FluidSettings()
    s.shape = [3, 3, 3]
    setattr(s, name, value)
    refused(lambda: _core.FluidLattice(s), *words)


def test_stop_mach_of_fluid_is_checked():
    refused(lambda: Fluid((2, 2, 2), **GOOD, stop_mach="fast"), "stop_mach", "(max_mach, 1]")
    refused(lambda: Fluid((2, 2, 2), **GOOD, max_mach=0.3, stop_mach=0.3), "stop_mach = 0.3", "max_mach = 0.3")


def test_solid_mask_after_initialise_equals_mask_before():
    """Setting obstacles after the flow is initialised gives the same run as
    setting them first (closed cells store zero velocity for WALE)."""
    n = 12
    rng = np.random.default_rng(5)
    u0 = 0.02 * rng.uniform(-1, 1, (3, n, n, n))
    mask = np.zeros((n, n, n), bool)
    mask[4:8, 3:9, 5:7] = True

    def lattice():
        s = _core.FluidSettings()
        s.shape = [n, n, n]
        s.les = True
        return _core.FluidLattice(s)

    before, after = lattice(), lattice()
    before.set_solid(mask)
    before.initialise(np.ones((n, n, n)), np.where(mask, 0.0, u0))
    after.initialise(np.ones((n, n, n)), np.where(mask, 0.0, u0))
    after.set_solid(mask)
    before.step(3)
    after.step(3)
    fluid = ~mask
    assert np.array_equal(before.velocity()[:, fluid], after.velocity()[:, fluid])
    assert np.array_equal(before.eddy_viscosity()[fluid], after.eddy_viscosity()[fluid])
    # Opening the obstacle again starts those cells at rest.
    after.set_solid(np.zeros((n, n, n)))
    assert np.abs(after.velocity()[:, mask]).max() < 1e-15
    after.step(2)
    assert np.isfinite(after.velocity()).all()


def test_step_counts_are_whole_numbers():
    """run(-5) did nothing, run(2.7) ran 2 steps and run('10') ran 10: each is
    refused by name; whole numbers (numpy's too) run exactly that many."""
    f = Fluid((4, 4, 4), **GOOD)
    for bad in (-5, 2.7, "10", True, None):
        refused(lambda: f.run(bad), "steps", "whole number")
    refused(lambda: f.run(3, vtk_dir=".", vtk_every=0.5), "vtk_every", "whole number")
    f.run(np.int64(3))
    f.run(0)
    assert f.lattice.steps == 3


def test_grid_origin_mask_and_rules_are_checked_by_name():
    """shape='123' became (1, 2, 3), origin (nan, 0, 0) was taken, a 0.5 solid
    mask became no solid, and broken boundary rules raised IndexError/TypeError
    without naming the face: each is refused naming what is wrong."""
    refused(lambda: Fluid("123", **GOOD), "shape", "'123'")
    refused(lambda: Fluid((4, 4.5, 4), **GOOD), "shape", "whole")
    refused(lambda: Fluid((4, 4, 4), **GOOD, origin=(math.nan, 0, 0)), "origin", "finite")
    refused(lambda: Fluid((4, 4, 4), **GOOD, origin=(0, 0)), "origin")
    for rule in (("moving_wall",), ("moving_wall", (1, 2)), ("moving_wall", "abc"), ("pressure_outlet", "x"),
                 ("velocity_inlet", 5), ["no_slip"], 7):
        refused(lambda: Fluid((4, 4, 4), **GOOD, boundaries={"z-": rule, "z+": "no_slip"}), "face z-")
    f = Fluid((4, 4, 4), **GOOD)
    refused(lambda: f.set_solid(np.full((4, 4, 4), 0.5)), "solid mask", "boolean")
    f.set_solid(np.eye(4, dtype=int)[None].repeat(4, axis=0))  # 0/1 integers are a mask
    f.set_solid(np.zeros((4, 4, 4), dtype=bool))


def test_grid_too_large_for_memory_is_refused_before_allocating():
    """A grid that cannot fit is refused with its shape and the bytes it needs,
    before anything is allocated (with overcommit it would be killed later)."""
    message = refused(lambda: Fluid((4000, 4000, 1000), **GOOD), "grid shape (4000, 4000, 1000)", "needs about",
                      "bytes per cell", "available")
    assert "TiB" in message  # 1.6e10 cells x ~466 bytes

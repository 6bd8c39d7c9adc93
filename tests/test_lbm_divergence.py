"""Divergence detection: a run that blows up raises DivergenceError naming the
step and the cell where it happened; stable runs never raise."""
import math
import re
import warnings

import numpy as np
import pytest

from rockscour import DivergenceError, Fluid, MachWarning, _core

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


@pytest.mark.filterwarnings("ignore::rockscour.MachWarning")  # it passes max_mach on its way to blowing up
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
    # the reported state is beyond the limits (density in (0, 1000), Mach < stop_mach 0.5)
    assert not (0 < density < 1000 and speed * math.sqrt(3) < 0.5), message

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
    assert speed_now.max() * math.sqrt(3) < 0.5 and rho_now.min() > 0 and rho_now.max() < 1000

    # What step `step` sees, computed here from the saved populations: the
    # first cell (x fastest) beyond the limits is the one reported.
    rho_next, u_next = pre_collision_moments(f, SHAPE)
    speed_next = np.sqrt((u_next ** 2).sum(axis=0))
    bad = ~((rho_next > 0) & (rho_next < 1000) & (3 * speed_next ** 2 < 0.25))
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


def test_stop_mach_setting_is_used():
    """The driven box passes Mach 0.2 at a known step: with stop_mach = 0.2 the
    run stops there, naming the limit; a larger stop_mach lets it run on."""
    f = driven_box(stop_mach=0.2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MachWarning)
        with pytest.raises(DivergenceError) as info:
            f.run(10 ** 5)
        print(info.value)
        m = MESSAGE.match(str(info.value))
        assert m and m.groups()[1:4] == ("0", "0", "0")
        assert abs(int(m.group(1)) - first_step_past(0.2)) <= 1
        assert float(m.group(6)) * math.sqrt(3) == pytest.approx(0.2, abs=2e-4)
        assert "Mach < stop_mach = 0.2)" in str(info.value)
        g = driven_box(stop_mach=0.25)
        g.run(f.lattice.steps + 10)


def driven_box(**kw):
    """A periodic box of fluid accelerated along x by a body force: after step
    s every cell moves at u = g s (lattice units), so it passes max_mach and
    stop_mach at steps known in advance."""
    return Fluid((8, 6, 4), dx=1.0, nu=1 / 6, dt=1.0, gravity=(1e-4, 0, 0), **kw)


def first_step_past(mach, g=1e-4):
    return math.floor(mach / math.sqrt(3) / g) + 1


@pytest.mark.parametrize("collision", ["mrt", "bgk"])
def test_running_mach_warns_once_then_stops(collision):
    f = driven_box(collision=collision)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with pytest.raises(DivergenceError) as info:
            f.run(10 ** 6)
    print(info.value)
    machs = [w for w in caught if issubclass(w.category, MachWarning)]
    assert len(machs) == 1, [str(w.message) for w in caught]  # once, not at every step
    warning = str(machs[0].message)
    print(warning)
    m = re.match(r"fluid faster than max_mach = 0.1 at step (\d+) in cell \((\d+), (\d+), (\d+)\): "
                 r"lattice Mach (\S+) ", warning)
    assert m, warning
    warned_at = int(m.group(1))
    # the uniform flow passes Mach 0.1 at the step the analytic u = g s says, in every cell: cell (0, 0, 0)
    assert abs(warned_at - first_step_past(0.1)) <= 1 and m.groups()[1:4] == ("0", "0", "0")
    assert 0.1 < float(m.group(5)) < 0.1 + 2e-4 * math.sqrt(3)
    # an identical run: below max_mach one step before, above at that step (where it warns)
    again = driven_box(collision=collision)
    again.run(warned_at - 1)
    peak = lambda fl: np.sqrt((fl.lattice.velocity() ** 2).sum(axis=0)).max() * math.sqrt(3)
    assert peak(again) <= 0.1
    with pytest.warns(MachWarning, match=f"at step {warned_at} "):
        again.lattice.step(1)
    assert peak(again) > 0.1
    # the stop: DivergenceError at the step Mach passes stop_mach = 0.5, naming step and cell
    stopped = info.value.step
    assert abs(stopped - first_step_past(0.5)) <= 1 and info.value.cell == (0, 0, 0)
    assert f.lattice.steps == stopped and "stop_mach = 0.5" in str(info.value)


def test_mach_warning_returns_after_a_new_initial_state():
    f = driven_box()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        f.run(first_step_past(0.1) + 20)
        f.run(50)  # still fast: no second warning
        assert len(caught) == 1
        f.initialise()  # at rest again: a new run to watch
        f.run(first_step_past(0.1) + 20)
    assert [issubclass(w.category, MachWarning) for w in caught] == [True, True]


def test_mach_warning_as_error_stops_the_run():
    f = driven_box()
    with warnings.catch_warnings():
        warnings.simplefilter("error", MachWarning)
        with pytest.raises(MachWarning):
            f.run(10 ** 5)
    assert abs(f.lattice.steps - first_step_past(0.1)) <= 1  # stopped at the step that warned


def test_coupled_run_warns_too():
    """The coupling's advance steps the fluid itself: the guard holds there as well."""
    f = Fluid((8, 6, 4), dx=1.0, nu=1 / 6, dt=1.0, gravity=(1e-3, 0, 0))  # a small fixed sphere cannot hold it
    c = f.couple()
    c.add_sphere(0.5)
    c.set_states([(4.0, 3.0, 2.0)], [(1.0, 0.0, 0.0, 0.0)], [(0.0, 0.0, 0.0)], [(0.0, 0.0, 0.0)])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with pytest.raises(DivergenceError, match="stop_mach = 0.5"):
            c.advance(10 ** 4)
    print([str(w.message) for w in caught])
    assert len(caught) == 1 and issubclass(caught[0].category, MachWarning)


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
    assert "density < divergence_density_max = 1.5" in str(info.value)
    assert float(m.group(5)) == pytest.approx(8 / 27 * 3 + 19 / 27, rel=1e-5)


@pytest.mark.filterwarnings("ignore::rockscour.MachWarning")  # it passes max_mach on its way to blowing up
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


# -- reading the flags every N steps (divergence_check_every) -----------------
# On a GPU each read of the flags waits for the device; read every N steps,
# a blow-up must still be reported with the step and cell where it began.

def every_lattice(check_every):
    L = unstable_lattice()
    s = L.settings
    s.divergence_check_every = check_every
    again = _core.FluidLattice(s)
    again.set_populations(L.populations(zero_centred=True), 0, zero_centred=True)
    return again


@pytest.mark.filterwarnings("ignore::rockscour.MachWarning")
@pytest.mark.parametrize("check_every", [7, 100])
def test_blow_up_read_every_n_steps_names_the_step_it_began(check_every):
    with pytest.raises(DivergenceError) as every_step:
        unstable_lattice().step(3000)
    began, cell = every_step.value.step, every_step.value.cell
    L = every_lattice(check_every)
    with pytest.raises(DivergenceError) as info:
        L.step(3000)
    message = str(info.value)
    print(message)
    found = -(-began // check_every) * check_every  # the first multiple of N at or after it
    assert (info.value.step, info.value.cell) == (began, cell)
    assert L.steps == found
    assert message.startswith(f"fluid diverged at step {began} in cell ({cell[0]}, {cell[1]}, {cell[2]})")
    if found != began:
        assert f"(found at step {found}: divergence_check_every = {check_every};" in message


@pytest.mark.filterwarnings("ignore::rockscour.MachWarning")
def test_flags_are_read_only_at_multiples_of_n_or_when_asked():
    with pytest.raises(DivergenceError) as every_step:
        unstable_lattice().step(3000)
    began = every_step.value.step
    check_every = 10 * began  # no multiple of it before the blow-up has run past
    L = every_lattice(check_every)
    L.step(began + 2)  # diverged, not read yet
    assert L.steps == began + 2
    with pytest.raises(DivergenceError) as info:
        L.check_divergence()  # read now
    assert (info.value.step, info.value.cell) == (began, every_step.value.cell)


def test_one_read_finding_both_a_fast_cell_and_a_blow_up_issues_both():
    with warnings.catch_warnings(record=True) as every_step_warnings:
        warnings.simplefilter("always")
        with pytest.raises(DivergenceError) as every_step:
            unstable_lattice().step(3000)
    began = every_step.value.step
    passed = [w for w in every_step_warnings if issubclass(w.category, MachWarning)]
    assert len(passed) == 1  # this blow-up passes max_mach first, in an earlier step
    L = every_lattice(10 * began)
    L.step(began + 2)  # both flags raised, neither read yet
    with pytest.warns(MachWarning) as caught, pytest.raises(DivergenceError):
        L.check_divergence()
    assert str(caught[0].message).split(" (found at")[0] == str(passed[0].message).split(":")[0]


def test_mach_warning_read_every_n_steps_names_the_step_it_passed():
    f = driven_box(divergence_check_every=50)
    passed = first_step_past(0.1)
    with pytest.warns(MachWarning) as caught:
        f.run(passed + 60)
    warning = str(caught[0].message)
    print(warning)
    m = re.match(r"fluid faster than max_mach = 0.1 at step (\d+) in cell \(0, 0, 0\) \(found at step (\d+)",
                 warning)
    assert m, warning
    assert abs(int(m.group(1)) - passed) <= 1 and int(m.group(2)) % 50 == 0


def test_stable_run_reads_no_flag_raised():
    f = driven_box(divergence_check_every=3)
    f.run(100)  # u = 0.01: far below every limit
    f.lattice.check_divergence()


@pytest.mark.parametrize("value, words", [(0, ">= 1"), (2.5, "whole number"), (-3, ">= 1")])
def test_check_interval_must_be_a_whole_number_from_one(value, words):
    with pytest.raises(ValueError, match=rf"divergence_check_every = .*{words}"):
        driven_box(divergence_check_every=value)


def test_check_interval_default_reads_every_step_on_this_build():
    assert _core.kokkos_info()["execution_space"] in ("OpenMP", "Serial")
    assert driven_box().settings.divergence_check_every == 1  # a CPU build: reading the flags costs nothing


@pytest.mark.filterwarnings("ignore::rockscour.MachWarning")
def test_checkpoint_of_a_blow_up_not_read_yet_is_refused(tmp_path):
    f = Fluid((12, 10, 8), dx=1.0, nu=1.0 / 6000.0, dt=1.0, collision="bgk", max_mach=0.4,
              divergence_check_every=10 ** 6)
    rng = np.random.default_rng(2)
    f.initialise(velocity=0.12 * rng.uniform(-1, 1, (3, 8, 10, 12)))
    f.run(1000)  # past the blow-up (within 1000 steps at every check interval above), not read
    with pytest.raises(DivergenceError) as info:
        f.save(tmp_path / "diverged.h5")
    print(info.value)
    assert info.value.step < 1000 and not (tmp_path / "diverged.h5").exists()

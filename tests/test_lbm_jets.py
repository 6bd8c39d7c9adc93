"""Inflow patches and profiles, outflows, probes and running statistics
(issue 19). Validation: Hiemenz plane stagnation-point flow (an exact
Navier-Stokes solution), a channel's mass balance between an inflow and an
outflow, and the reflection of a pressure pulse at the outflow."""
import csv
import math

import numpy as np
import pytest

from rockscour import Circle, Fluid, Inlet, Rectangle

# -- Hiemenz flow ---------------------------------------------------------------
# u = a x f'(eta), v = -sqrt(a nu) f(eta), eta = y sqrt(a/nu);
# f''' + f f'' + 1 - f'^2 = 0, f(0) = f'(0) = 0, f'(inf) = 1 (Hiemenz 1911).
F2_AT_WALL = 1.2326  # f''(0), the value the issue cites (White, Viscous Fluid Flow, 3rd ed., 3-8)


@pytest.fixture(scope="module")
def hiemenz():
    from scipy.integrate import solve_bvp

    def rhs(_, y):
        return np.vstack([y[1], y[2], -y[0] * y[2] - 1 + y[1] ** 2])

    eta = np.linspace(0, 12, 400)
    guess = np.vstack([eta - 1 + np.exp(-eta), 1 - np.exp(-eta), np.exp(-eta)])
    sol = solve_bvp(rhs, lambda a, b: np.array([a[0], a[1], b[1] - 1]), eta, guess, tol=1e-10, max_nodes=100000)
    assert sol.success
    return sol


def hiemenz_run(sol, cells_per_length, nu=0.04):
    """Lattice units (dx = dt = 1): the boundary-layer length sqrt(nu/a) is
    ``cells_per_length`` cells; the domain is x in [-3, 3], y in [0, 4] of it, the wall at y = 0;
    the exact solution imposed on the three open faces (velocity inlets with a profile)."""
    n = cells_per_length
    a = nu / n ** 2
    half, height = 3 * n, 4 * n

    def exact(x, y):
        f, fp = sol.sol(np.clip(y, 0, None) * math.sqrt(a / nu))[:2]
        return a * x * fp, -math.sqrt(a * nu) * f

    def inlet(x_face=None, y_face=None):
        def profile(s, _):  # face coordinates: (y, z) on an x face, (x, z) on a y face
            x, y = (np.full_like(s, x_face), s) if x_face is not None else (s, np.full_like(s, y_face))
            u, v = exact(x, y)
            return np.stack([u, v, 0 * u], axis=-1)
        return Inlet((1.0, 1.0, 1.0), profile=profile)

    fluid = Fluid((2 * half, height, 1), 1.0, nu=nu, dt=1.0, origin=(-half, 0, 0),
                  boundaries={"y-": "no_slip", "y+": inlet(y_face=height), "x-": inlet(x_face=-half),
                              "x+": inlet(x_face=half)})
    xc, yc, _ = fluid.cell_centres()
    X, Y = np.meshgrid(xc, yc)
    velocity = np.zeros((3, 1, height, 2 * half))
    velocity[0, 0], velocity[1, 0] = exact(X, Y)
    fluid.initialise(velocity=velocity)
    fluid.run(int(3 * height ** 2 / nu))  # three viscous times of the domain
    u = fluid.velocity()[0, 0]  # (y, x)
    # Wall shear: du/dy at y = 0 from the quadratic through u(0) = 0 and the
    # first two cell centres (y = 1/2, 3/2), fitted as k x over |x| <= half/2.
    shear = (2.25 * u[0] - 0.25 * u[1]) / 0.75
    central = np.abs(xc) <= half / 2
    k = np.sum(shear[central] * xc[central]) / np.sum(xc[central] ** 2)
    crossing = np.where(np.diff(np.sign(shear)) != 0)[0]
    stagnation = [xc[j] - shear[j] * (xc[j + 1] - xc[j]) / (shear[j + 1] - shear[j]) for j in crossing]
    columns = (np.abs(xc) >= half / 4) & (np.abs(xc) <= half / 2)
    ratio = np.mean(u[:, columns] / (a * xc[columns]), axis=1)  # u / (a x): f'(eta)
    # f' is nearly flat at delta99 (f'' ~ 0.03): a cubic spline through the cell
    # values locates 0.99, where a straight line between cells would be off by ~1 %.
    from scipy.interpolate import CubicSpline
    from scipy.optimize import brentq
    j = int(np.argmax(ratio >= 0.99))
    delta99 = brentq(lambda y: CubicSpline(yc, ratio)(y) - 0.99, yc[j - 1], yc[j])
    displacement = np.sum(1 - ratio)  # integral of (1 - f') dy, midpoint rule over the cells
    # The wall shear as the lattice carries it: the viscous stress rho nu du/dy
    # from the stored (post-collision) populations' non-equilibrium momentum
    # flux, -(1 - omega/2)/(1 - omega) (sum c_x c_y f* - rho u_x u_y) (the MRT's
    # shear moments relax with omega = 1/tau), taken to the wall by the
    # quadratic through the first three cell centres.
    f = np.asarray(fluid.lattice.populations(False)).reshape(27, height, 2 * half)
    q = np.arange(27)
    cx, cy = q % 3 - 1, (q // 3) % 3 - 1  # pkg/lbm/D3Q27.hpp's order
    rho = f.sum(axis=0)
    flux = np.tensordot(cx * cy, f, 1) - np.tensordot(cx, f, 1) * np.tensordot(cy, f, 1) / rho
    omega = 1 / fluid.tau
    stress = -(1 - omega / 2) / (1 - omega) * flux / rho  # nu du/dy
    wall_stress = (15 * stress[0] - 10 * stress[1] + 3 * stress[2]) / 8
    k_stress = np.sum(wall_stress[central] * xc[central]) / np.sum(xc[central] ** 2)
    return {"shear_error": k / (a * math.sqrt(a / nu) * F2_AT_WALL) - 1,
            "stress_shear_error": k_stress / (nu * a * math.sqrt(a / nu) * F2_AT_WALL) - 1, "stagnation": stagnation,
            "delta99": delta99 / n, "displacement": displacement / n,
            "overshoot": ratio.max() - 1}


def test_hiemenz_stagnation_point_flow_against_the_exact_solution(hiemenz):
    eta = np.linspace(0, 6, 60001)
    fp = hiemenz.sol(eta)[1]
    eta99 = eta[np.argmax(fp >= 0.99)]
    displacement_exact = np.trapz(1 - hiemenz.sol(np.linspace(0, 4, 40001))[1], np.linspace(0, 4, 40001))
    assert abs(hiemenz.sol(0.0)[2] - F2_AT_WALL) < 1e-4  # the ODE solution itself
    results = {n: hiemenz_run(hiemenz, n) for n in (4, 8)}
    for n, r in results.items():
        print(f"Hiemenz, sqrt(nu/a) = {n} cells: wall shear error {r['shear_error']:+.4f} (velocity fit), "
              f"{r['stress_shear_error']:+.4f} (lattice stress), stagnation point "
              f"{r['stagnation']} cells, delta99 {r['delta99']:.3f} sqrt(nu/a) (exact {eta99:.3f}, error "
              f"{r['delta99'] / eta99 - 1:+.3f}), displacement thickness {r['displacement']:.4f} (exact "
              f"{displacement_exact:.4f}), overshoot of u/(a x) {r['overshoot']:+.4f}")
    # The velocity fit assumes the wall exactly at y = 0 and sees the bounce-back
    # wall's second-order shift as a first-order error of the shear; the lattice
    # stress does not.
    for key, least_order in (("shear_error", 0.9), ("stress_shear_error", 1.5)):
        e4, e8 = abs(results[4][key]), abs(results[8][key])
        order = math.log2(e4 / e8)
        print(f"observed order of the wall shear ({key}): {order:.2f}")
        assert e8 < 0.02  # the target
        assert order > least_order
    for r in results.values():
        assert len(r["stagnation"]) == 1 and abs(r["stagnation"][0]) < 1.0
    # delta99 sits where f' is nearly flat (f'' ~ 0.03): a 0.1 % error in the
    # outer velocity moves it by 3 %. Before the inlet took its profile at each
    # link's wall point it was 16 % and 10 % off (u/(a x) overshot by 1.2 %).
    for n in (4, 8):
        assert abs(results[n]["delta99"] / eta99 - 1) < 0.03  # the target
        assert abs(results[n]["overshoot"]) < 0.003
    d4, d8 = (abs(results[n]["displacement"] / displacement_exact - 1) for n in (4, 8))
    print(f"displacement thickness errors {d4:+.4f}, {d8:+.4f}: observed order {math.log2(d4 / d8):.2f}")
    assert d8 < 0.01 and d8 < d4


def potential_stagnation_error(n, nu=0.04):
    """u = a x, v = -a y (an exact Navier-Stokes solution) imposed on all four
    faces of a 6n x 4n box; largest error of the interior rows' mean u/(a x)
    over |x| in [half/4, half/2], after three viscous times."""
    a = nu / n ** 2
    half, height = 3 * n, 4 * n

    def inlet(x_face=None, y_face=None):
        def profile(s, _):
            x, y = (np.full_like(s, x_face), s) if x_face is not None else (s, np.full_like(s, y_face))
            return np.stack([a * x, -a * y, 0 * s], axis=-1)
        return Inlet((1.0, 1.0, 1.0), profile=profile)

    fluid = Fluid((2 * half, height, 1), 1.0, nu=nu, dt=1.0, origin=(-half, 0, 0),
                  boundaries={"y-": inlet(y_face=0), "y+": inlet(y_face=height), "x-": inlet(x_face=-half),
                              "x+": inlet(x_face=half)})
    xc, yc, _ = fluid.cell_centres()
    X, Y = np.meshgrid(xc, yc)
    velocity = np.zeros((3, 1, height, 2 * half))
    velocity[0, 0], velocity[1, 0] = a * X, -a * Y
    fluid.initialise(velocity=velocity)
    fluid.run(int(3 * height ** 2 / nu))
    u = fluid.velocity()[0, 0]
    columns = (np.abs(xc) >= half / 4) & (np.abs(xc) <= half / 2)
    return np.abs(np.mean(u[:, columns] / (a * xc[columns]), axis=1) - 1).max()


def test_inlets_on_every_face_hold_the_potential_stagnation_flow_to_second_order():
    """Each link takes the inlet profile where it meets the half-way wall:
    taking the face cell's own value instead made the mass flux through a face
    first order wherever the profile varies along it (2.1 % and 1.1 % here)."""
    e4, e8 = potential_stagnation_error(4), potential_stagnation_error(8)
    order = math.log2(e4 / e8)
    print(f"potential stagnation flow: u/(a x) off by {e4:.2e} (4 cells per length), {e8:.2e} (8): order {order:.2f}")
    assert e8 < 1e-3 and order > 1.7


# -- channel: inflow, outflow, mass balance ---------------------------------------------
def channel(outlet, length=64, height=17, u_in=0.02, tau=0.8, **inlet):
    nu = (tau - 0.5) / 3
    return Fluid((length, 1, height), 1.0, nu=nu, dt=1.0, rho=1.0,
                 boundaries={"x-": Inlet((u_in, 0, 0), profile="parabolic", **inlet), "x+": outlet,
                             "z-": "no_slip", "z+": "no_slip"})


def test_channel_mass_flux_in_equals_out_over_ten_thousand_steps():
    # With a pressure outlet: the zero-gradient outflow fixes no pressure level,
    # and behind a velocity inlet the mean density drifts (measured: +9 % per
    # 2000 steps in this channel, docs/validation.md), so no steady balance exists.
    outlet = ("pressure_outlet", 0.0)
    fluid = channel(outlet, ramp_time=500)
    fluid.run(6000)  # develops
    n = fluid.shape[0]
    inflow = outflow = 0.0
    for _ in range(10000):
        inflow += fluid.mass_flux("x", 1.0)        # plane between the first two layers
        outflow += fluid.mass_flux("x", n - 1.0)   # between the last two
        fluid.run(1)
    imbalance = abs(inflow - outflow) / inflow
    print(f"channel with {outlet}: mass in {inflow:.6f}, out {outflow:.6f} over 10^4 steps, "
          f"relative imbalance {imbalance:.2e}")
    assert imbalance < 1e-6
    # the flux is the parabolic inflow's: 2/3 u_max x height (the plane next to the inlet)
    assert abs(inflow / 10000 / (2 / 3 * 0.02 * 17) - 1) < 0.02


def pulse_reflection(outlet, length=300, amplitude=1e-3, width=8.0):
    """A right-going plane acoustic pulse (rho' = A g, u' = cs rho') from the middle of a
    periodic-in-y, z tube onto the x+ face; returns the largest density deviation seen at
    a quarter of the length (behind the pulse) over the incident amplitude."""
    fluid = Fluid((length, 1, 1), 1.0, nu=0.02, dt=1.0, rho=1.0,
                  boundaries={"x-": "no_slip", "x+": outlet})
    x, _, _ = fluid.cell_centres()
    g = amplitude * np.exp(-((x - length / 2) / width) ** 2)
    cs = 1 / math.sqrt(3)
    velocity = np.zeros((3, 1, 1, length))
    velocity[0, 0, 0] = cs * g
    fluid.initialise(velocity=velocity, density=1.0 + g)
    probe = fluid.probe([(length / 4, 0.5, 0.5)], every=1)  # behind the pulse: only a reflection reaches it
    # until the reflection has passed the probe, before the x- wall's echo returns
    fluid.run(int((length / 2 + 3 * length / 4 + 4 * width) / cs))
    reflected = np.max(np.abs(probe.density[:, 0] - 1.0))
    return reflected / amplitude


def test_outflow_reflects_a_pressure_pulse_less_than_a_pressure_outlet():
    # Normalised by a no-slip wall's echo (a full reflection, same path and
    # viscous damping): the reflection coefficient of each face.
    wall = pulse_reflection("no_slip")
    r_outflow = pulse_reflection("outflow") / wall
    r_pressure = pulse_reflection(("pressure_outlet", 0.0)) / wall
    print(f"pulse reflection coefficient: outflow {r_outflow:.3f}, pressure outlet {r_pressure:.3f} "
          f"(of a no-slip wall's echo)")
    assert r_outflow < 0.3           # the stated fraction (docs/validation.md)
    assert r_pressure > 0.8          # a fixed pressure is a pressure node: reflects nearly all
    assert r_outflow < r_pressure


# -- impinging plane jet ------------------------------------------------------------------
def free_streamline_wall_pressure(x_over_b):
    """Wall pressure of a plane jet of width B meeting a wall at right angles,
    inviscid, from far away (Kirchhoff's free-streamline solution, e.g.
    Milne-Thomson, Theoretical Hydrodynamics): on the wall, at speed q (of U0),
    x = (2B/pi)(artanh q + arctan q) and (p - p_ambient)/(rho U0^2 / 2) = 1 - q^2.
    (The hodograph's quarter disk mapped onto the strip of the two half jets;
    the wall force it gives is the jet's momentum flux rho U0^2 B.)"""
    from scipy.optimize import brentq
    def cp(x):
        if x == 0:
            return 1.0
        q = brentq(lambda q: 2 / math.pi * (math.atanh(q) + math.atan(q)) - x, 0, 1 - 1e-15)
        return 1 - q * q
    return np.array([cp(abs(x)) for x in x_over_b])


def impinging_plane_jet(slot=16, reynolds=300, u0=0.05, height=3, half_width=6, coflow=0.1):
    """Lattice units. A slot of width B = ``slot`` cells in the top face, a
    uniform velocity inlet U0 (Re = U0 B / nu), at H = ``height`` B over a
    no-slip wall; the rest of the top face an inlet at ``coflow`` U0 (the
    entrainment the free jet draws: with a pressure outlet or a free-slip plate
    there instead the closed or open top recirculated and the jet was never
    steady, docs/validation.md); pressure outlets (p = 0) at |x| = ``half_width``
    B; periodic y, one cell. The ramp (one flow time over the box)
    keeps the box's acoustic modes down. Returns the time-mean pressure over
    rho U0^2 / 2, shape (z, x), its rms on the wall, and the cell centres x / B."""
    nu = u0 * slot / reynolds
    nx, nz = 2 * half_width * slot, height * slot
    flow_time = int(half_width * slot / u0)  # steps for the wall jet to cross the box
    x = np.arange(nx) + 0.5 - nx / 2
    factor = np.where(np.abs(x) < slot / 2, 1.0, coflow)[None, :]
    fluid = Fluid((nx, 1, nz), 1.0, nu=nu, dt=1.0, rho=1.0, origin=(-nx / 2, 0, 0),
                  boundaries={"z-": "no_slip", "x-": ("pressure_outlet", 0.0), "x+": ("pressure_outlet", 0.0),
                              "z+": Inlet((0, 0, -u0), profile=factor, ramp_time=flow_time)})
    fluid.run(4 * flow_time)
    stats = fluid.statistics(every=1, vtk=False)
    fluid.run(8 * flow_time)
    dynamic = 0.5 * u0 ** 2
    return stats.mean_pressure()[:, 0, :] / dynamic, stats.rms_pressure()[0, 0, :] / dynamic, x / slot


def plane_jet_wall_pressure(slot):
    """The impinging plane jet's numbers against the references (printed)."""
    mean, rms, x = impinging_plane_jet(slot)
    axis = np.abs(x) < 0.5 / slot + 1e-9  # the two cells either side of x = 0
    stagnation = mean[0, axis].mean()      # first cell row, z = 1/2
    exit_static = mean[-1, axis].mean()    # last row, half a cell inside the inlet
    # The pressure the jet issues into: the nozzle plane beside it. The box is
    # not at the outlets' pressure there (measured +0.08 to +0.11 of rho U0^2/2,
    # falling to +0.04 at |x| = 5B as the co-flow speeds up towards the outlets).
    beside = (np.abs(x) >= 1.5) & (np.abs(x) <= 2.5)
    ambient = mean[-1, beside].mean()
    cp = (mean[0] - ambient) / (stagnation - ambient)
    reference = free_streamline_wall_pressure(x)
    error = np.abs(cp - reference)[np.abs(x) <= 2].max()
    print(f"plane jet B = {slot} cells, H/B = 3, Re = 300: (p_s - p_ambient)/(rho U0^2/2) = "
          f"{stagnation - ambient:.4f} (ambient {ambient:+.4f} against the outlets); along the axis "
          f"(p_s - p_exit)/(rho U0^2/2) = {stagnation - exit_static:.4f}; rms p_s {rms[axis].mean():.4f}")
    for xb in (0.25, 0.5, 0.75, 1.0, 1.5, 2.0):
        j = np.argmin(np.abs(x - xb))
        print(f"  x/B {x[j]:.3f}: (p - p_ambient)/(p_s - p_ambient) {cp[j]:.4f}, free streamline {reference[j]:.4f}")
    print(f"  largest difference for |x| <= 2B: {error:.4f}")
    return {"stagnation": stagnation - ambient, "bernoulli": stagnation - exit_static, "rms": rms[axis].mean(),
            "error": error, "symmetry": np.abs(mean[0] - mean[0, ::-1]).max()}


def test_impinging_plane_jet_stagnation_pressure_and_wall_pressure():
    results = {slot: plane_jet_wall_pressure(slot) for slot in (16, 24)}
    for r in results.values():
        assert r["rms"] < 0.1                       # a steady mean
        assert abs(r["stagnation"] - 1) < 0.03      # the 3 %
        assert abs(r["bernoulli"] - 1) < 0.01       # Bernoulli along the axis
        assert r["error"] < 0.1                     # the 10 %
        assert r["symmetry"] < 1e-3                 # the two halves
    order = math.log(results[16]["error"] / results[24]["error"]) / math.log(1.5)
    print(f"wall pressure against the free streamline: observed order {order:.2f} (B = 16 -> 24)")
    assert order > 1


# -- inlet patches and profiles ----------------------------------------------------------
def test_circular_patch_parabolic_profile_on_the_face_cells():
    fluid = Fluid((20, 16, 12), 1.0, nu=0.05, dt=1.0,
                  boundaries={"z+": Inlet((0, 0, -0.04), patch=Circle((10.0, 8.0), 5.0), profile="parabolic",
                                          outside="free_slip"), "z-": "no_slip", "x+": "outflow", "x-": "outflow"})
    u, inside = fluid.inlets["z+"].face_velocity(fluid, "z+")
    x, y, _ = fluid.cell_centres()
    Y, X = np.meshgrid(y, x, indexing="ij")
    r2 = (X - 10) ** 2 + (Y - 8) ** 2
    assert np.array_equal(inside, r2 <= 25)
    assert np.allclose(u[..., 2], np.where(r2 <= 25, -0.04 * (1 - r2 / 25), 0))
    # the power law and a user array of factors
    power = Inlet((0, 0, -0.04), patch=Circle((10.0, 8.0), 5.0), profile="power", exponent=7)
    up, _ = power.face_velocity(fluid, "z+")
    assert np.allclose(up[..., 2], np.where(r2 <= 25, -0.04 * np.clip(1 - np.sqrt(r2) / 5, 0, None) ** (1 / 7), 0))
    factors = np.random.default_rng(1).uniform(0, 1, (16, 20))
    uu, _ = Inlet((0, 0, -0.04), profile=factors).face_velocity(fluid, "z+")
    assert np.allclose(uu[..., 2], -0.04 * factors)
    # the jet runs and enters only through the patch
    fluid.run(200)
    w = fluid.velocity()[2, -1]  # top layer (y, x)
    assert w[8, 10] < -0.02 and abs(w[0, 0]) < 1e-3


def test_ramp_amplitude_table_and_fluctuation():
    fluid = channel("outflow", ramp_time=100, amplitude=([0, 300, 400], [1, 1, 0.5]))
    assert fluid.lattice.inflow_factor(0) == 0
    fluid.run(50)
    assert abs(fluid.lattice.inflow_factor(0) - 0.5) < 1e-12  # (1 - cos(pi/2))/2
    fluid.run(300)
    assert abs(fluid.lattice.inflow_factor(0) - 0.75) < 1e-12  # table at 350: 1 -> 0.5 halfway
    # fluctuation: rms = intensity x |U| at the centreline, the same for the same seed
    def sample(seed):
        fl = channel("outflow", turbulence=0.1, correlation_time=5.0, seed=seed)
        probe = fl.probe([(0.5, 0.5, 8.5)], every=1)  # on the inlet's first cell layer
        fl.run(2000)
        return probe.velocity[:, 0, 2]
    w1, w1b, w2 = sample(3), sample(3), sample(4)
    assert np.array_equal(w1, w1b) and not np.array_equal(w1, w2)
    print(f"inlet fluctuation: rms of w at the first cell {w1[200:].std():.2e} m/s for a requested 0.1 x 0.02")
    assert 0.2 * 0.002 < w1[200:].std() < 1.5 * 0.002


def test_bad_inlet_outflow_and_probe_input_is_refused():
    def make(**boundaries):
        return Fluid((16, 8, 8), 1.0, nu=0.05, dt=1.0, boundaries={"z-": "no_slip", "z+": "no_slip", **boundaries})
    with pytest.raises(ValueError, match=r"face z\+ inlet: patch .* outside the face"):
        make(**{"z+": Inlet((0, 0, -0.01), patch=Circle((15.0, 4.0), 3.0))})
    with pytest.raises(ValueError, match=r"profile has shape \(3, 3\), the face has \(8, 16\) cells"):
        make(**{"z+": Inlet((0, 0, -0.01), profile=np.ones((3, 3)))})
    bad = np.ones((8, 16))
    bad[2, 3] = np.nan
    with pytest.raises(ValueError, match=r"profile is not finite at face cell \(2, 3\)"):
        make(**{"z+": Inlet((0, 0, -0.01), profile=bad)})
    with pytest.raises(ValueError, match=r"lattice Mach .* > max_mach = 0.1"):
        make(**{"z+": Inlet((0, 0, -0.08), patch=Rectangle((2, 2), (6, 6)))})
    with pytest.raises(ValueError, match=r"Inlet turbulence = 2 must be finite and in \[0, 1\]"):
        Inlet((0, 0, -0.01), turbulence=2.0)
    with pytest.raises(ValueError, match="periodic but x- is not: periodic faces come in pairs"):
        Fluid((16, 8, 8), 1.0, nu=0.05, dt=1.0, boundaries={"x-": "outflow"})
    with pytest.raises(ValueError, match="covers no face cell centre"):
        make(**{"z+": Inlet((0, 0, -0.01), patch=Circle((4.0, 4.0), 0.2))})
    fluid = make()
    with pytest.raises(ValueError, match=r"point 1 = \[3.0, 3.0, 9.0\] m is outside the grid"):
        fluid.probe([(1, 1, 1), (3, 3, 9)])
    with pytest.raises(ValueError, match="every = 0 must be a whole number >= 1"):
        fluid.probe([(1, 1, 1)], every=0)


# -- probes and statistics ------------------------------------------------------------
def test_probe_interpolates_trilinearly_and_statistics_match_the_samples(tmp_path):
    fluid = Fluid((12, 10, 8), 1.0, nu=0.05, dt=1.0)  # periodic: a linear field is exact inside
    x, y, z = fluid.cell_centres()
    Z, Y, X = np.meshgrid(z, y, x, indexing="ij")
    velocity = np.stack([1e-3 * X / 12, 2e-3 * Y / 10, -1e-3 * Z / 8])
    fluid.initialise(velocity=velocity)
    points = np.array([[3.3, 4.7, 2.2], [6.5, 5.5, 4.5], [1.01, 2.99, 5.5]])
    now = fluid.probe(points).now()
    assert np.allclose(now["velocity"], np.stack([1e-3 * points[:, 0] / 12, 2e-3 * points[:, 1] / 10,
                                                   -1e-3 * points[:, 2] / 8], axis=1), rtol=0, atol=1e-12)
    # statistics over steps equal numpy's over snapshots of the same steps
    fluid = Fluid((12, 10, 8), 1.0, nu=0.05, dt=1.0)
    rng = np.random.default_rng(5)
    fluid.initialise(velocity=1e-3 * rng.standard_normal((3, 8, 10, 12)))
    stats = fluid.statistics(every=3)
    probe = fluid.probe(points, every=3)
    snapshots_u, snapshots_p = [], []
    for _ in range(8):
        fluid.run(3)
        snapshots_u.append(fluid.velocity())
        snapshots_p.append(fluid.pressure())
    assert stats.samples == 8 and probe.steps.tolist() == [3, 6, 9, 12, 15, 18, 21, 24]
    assert np.allclose(stats.mean_velocity(), np.mean(snapshots_u, axis=0), rtol=1e-9, atol=1e-15)
    assert np.allclose(stats.rms_velocity(), np.std(snapshots_u, axis=0), rtol=1e-6, atol=1e-15)
    assert np.allclose(stats.mean_pressure(), np.mean(snapshots_p, axis=0), rtol=1e-9, atol=1e-12)
    assert np.allclose(stats.rms_pressure(), np.std(snapshots_p, axis=0), rtol=1e-6, atol=1e-12)
    # CSV and ParaView output carry the samples
    rows = list(csv.DictReader(open(probe.to_csv(tmp_path / "probe.csv"))))
    assert len(rows) == 8 * 3 and float(rows[-1]["ux_m_s"]) == pytest.approx(probe.velocity[-1, 2, 0], rel=1e-8)
    import vtk
    probe.write_vtk(tmp_path / "probe.vtp")
    reader = vtk.vtkXMLPolyDataReader()
    reader.SetFileName(str(tmp_path / "probe.vtp"))
    reader.Update()
    assert reader.GetOutput().GetNumberOfPoints() == 3
    pvd = fluid.write_vtk(tmp_path, "stats")
    image = vtk.vtkXMLImageDataReader()
    image.SetFileName(str(next(tmp_path.glob("stats_*.vti"))))
    image.Update()
    from vtk.util.numpy_support import vtk_to_numpy
    mean_u = vtk_to_numpy(image.GetOutput().GetPointData().GetArray("mean_velocity"))
    assert np.allclose(mean_u[:, 0], stats.mean_velocity()[0].ravel(), rtol=1e-5, atol=1e-9)
    assert pvd.endswith("stats.pvd")


def test_statistics_taken_in_the_fluid_kernel_equal_those_of_their_own_kernel():
    """The fused statistics (the fluid kernel adds each cell's moments as it
    steps) against the separate kernel that re-reads the stored populations,
    on a scene with every path of the kernel: walls, a profiled patch inlet, an
    outflow, solid cells, forcing, WALE, packs that overlap at a line's end
    (nx = 21), and the Mach warning's step, which redoes its lines cell by
    cell (each cell must still be counted once)."""
    from rockscour import MachWarning
    for every, steps in ((1, 150), (7, 154)):
        fluid = Fluid((21, 12, 10), 1.0, nu=0.02, dt=1.0, rho=1.0, les=True, gravity=(3e-4, 0, 0), max_mach=0.06,
                      boundaries={"z-": Inlet((0, 0, 0.02), Rectangle((4.0, 2.0), (16.0, 10.0)), profile="parabolic"),
                                  "z+": "outflow", "y-": "no_slip", "y+": "no_slip"})
        solid = np.zeros((10, 12, 21), bool)
        solid[4:6, 3:7, 8:12] = True
        fluid.set_solid(solid)
        fused, separate = fluid.statistics(every=every), fluid.statistics(every=every, fused=False)
        assert fused.core.fused and not separate.core.fused
        with pytest.warns(MachWarning):
            fluid.run(steps)
        assert fused.samples == separate.samples == steps // every
        assert fused.core.first_step == separate.core.first_step and fused.core.last_step == separate.core.last_step
        scale = np.abs(separate.core.mean()).max(axis=1, keepdims=True)
        mean_error = np.abs(fused.core.mean() - separate.core.mean()).max(axis=1, keepdims=True) / scale
        rms_error = np.abs(fused.core.rms() - separate.core.rms()).max() / np.abs(separate.core.rms()).max()
        print(f"fused against separate statistics, every {every}: relative mean differences (p, u) "
              f"{mean_error.ravel()}, rms {rms_error:.2e}")
        assert mean_error.max() < 1e-12 and rms_error < 1e-9

def test_face_pressure_of_a_block_in_hydrostatic_water(tmp_path):
    """Water at rest with gravity (superposed hydrostatics: p = rho g.(x - origin)
    exactly): a cube turned about z reads, on each face, the hydrostatic pressure
    at its sample points (the face centroid and the midpoints to its corners,
    one cell out), with zero fluctuation."""
    from rockscour import FacePressure, blocks
    fluid = Fluid((24, 24, 24), 0.01, nu=1e-6, dt=1e-3, rho=1000.0, gravity=(0, 0, -9.81),
                  boundaries={"z-": "no_slip", "z+": "free_slip"})
    system = blocks.BlockSystem(gravity=(0.0, 0.0, 0.0))
    turn = (math.cos(0.25), 0.0, 0.0, math.sin(0.25))  # 0.5 rad about z
    blocks.add_block(system, blocks.box(0.06, 0.06, 0.06), system.add_material(), offset=(0.12, 0.12, 0.11),
                     rotation=turn)
    fp = FacePressure(fluid)
    fluid.run(5)
    fp.sample_block_system(system, keys=["cube"])
    fluid.run(5)
    fp.sample_block_system(system, keys=["cube"])
    mean, rms = fp.mean("cube"), fp.rms("cube")
    # whatever the order of the faces: the top and bottom read the height of
    # their centre one cell (0.01 m) out, the four sides the cube's centre height
    rho_g = 1000.0 * 9.81
    expected = sorted([-rho_g * (0.11 + 0.04), -rho_g * (0.11 - 0.04)] + [-rho_g * 0.11] * 4)
    assert np.allclose(sorted(mean), expected, rtol=1e-9, atol=1e-6)
    assert np.all(rms < 1e-6)
    rows = list(csv.DictReader(open(fp.to_csv(tmp_path / "faces.csv"))))
    assert len(rows) == 6 and all(int(r["samples"]) == 2 for r in rows)
    import vtk
    from vtk.util.numpy_support import vtk_to_numpy
    reader = vtk.vtkXMLPolyDataReader()
    reader.SetFileName(str(fp.write_vtk(tmp_path / "faces.vtp")))
    reader.Update()
    out = reader.GetOutput()
    assert out.GetNumberOfCells() == 6
    assert np.allclose(vtk_to_numpy(out.GetCellData().GetArray("mean_pressure")), mean)
    corners = vtk_to_numpy(out.GetPoints().GetData())
    for i in range(6):  # each face a 6 cm square, its corners in order around it
        ids = out.GetCell(i).GetPointIds()
        poly = corners[[ids.GetId(k) for k in range(ids.GetNumberOfIds())]]
        area = 0.5 * np.linalg.norm(np.cross(poly, np.roll(poly, -1, axis=0)).sum(axis=0))
        assert area == pytest.approx(0.0036, rel=1e-9)


@pytest.mark.parametrize("hydrostatics", ["lattice", "superposed"])
def test_pressure_outlet_follows_the_hydrostatic_profile(hydrostatics):
    """Water at rest under gravity with a pressure outlet on a side face: the
    outlet's pressure follows rho g z, so the water stays at rest (a uniform
    outlet density would drive a circulation through the outlet when the lattice
    carries gravity)."""
    g = 1e-4  # lattice units (dx = dt = 1, rho = 1)
    fluid = Fluid((8, 1, 24), 1.0, nu=0.1, dt=1.0, rho=1.0, gravity=(0, 0, -g), hydrostatics=hydrostatics,
                  boundaries={"x-": "no_slip", "x+": ("pressure_outlet", 0.0), "z-": "no_slip", "z+": "no_slip"})
    if hydrostatics == "lattice":  # start from the lattice's own hydrostatic state
        _, _, z = fluid.cell_centres()
        fluid.initialise(density=np.broadcast_to((1 - 3 * g * z)[:, None, None], (24, 1, 8)))
    fluid.run(3000)
    speed = np.abs(fluid.velocity()).max()
    p = fluid.pressure()[:, 0, 4]
    _, _, z = fluid.cell_centres()
    slope = np.polyfit(z, p, 1)[0]
    print(f"hydrostatic outlet ({hydrostatics}): largest speed {speed:.2e} (g = {g}), dp/dz = {slope:.4e} "
          f"(rho g = {-g})")
    if hydrostatics == "superposed":  # the lattice carries no gravity: exactly at rest
        assert speed < 1e-12
        assert slope == pytest.approx(-g, rel=1e-6)
    else:
        # The anti-bounce-back outlet does not carry the Guo force term: a steady
        # spurious vertical velocity of 4.87 g stays in the outlet layer (measured;
        # docs/validation.md). The interior keeps the hydrostatic slope.
        assert speed < 10 * g
        assert slope == pytest.approx(-g, rel=0.02)


@pytest.mark.parametrize("face", ["x+", "y-", "z+"])
def test_off_centre_patch_lands_on_its_cells_on_every_axis(face):
    """An off-centre rectangle on a face of each axis: the fluid next to the face
    moves where the patch is and only there (face-cell numbering of Python and the core)."""
    shape = (10, 12, 14)
    axis = "xyz".index(face[0])
    tangents = [a for a in range(3) if a != axis]
    lo, hi = (1.0, 6.0), (4.0, 11.0)  # cells 1..3 along the first tangent, 6..10 along the second
    sign = 1 if face[1] == "-" else -1
    velocity = [0.0, 0.0, 0.0]
    velocity[axis] = 0.02 * sign  # into the fluid
    fluid = Fluid(shape, 1.0, nu=0.05, dt=1.0, rho=1.0,
                  boundaries={face: Inlet(tuple(velocity), patch=Rectangle(lo, hi)),
                              face[0] + ("+" if face[1] == "-" else "-"): "outflow"})
    fluid.run(3)
    u = fluid.velocity()[axis]  # (z, y, x)
    layer = 0 if face[1] == "-" else shape[axis] - 1
    index = [slice(None)] * 3
    index[2 - axis] = layer
    moved = np.abs(u[tuple(index)]) > 0.01  # half the inflow; neighbours pick up ~1e-3 (the two tangents, in z, y, x order with the axis removed)
    t0, t1 = tangents
    expect = np.zeros((shape[t1], shape[t0]), bool)
    expect[6:11, 1:4] = True
    assert np.array_equal(moved, expect)


@pytest.mark.parametrize("side", ["free_slip", "no_slip"])
def test_plane_mass_flux_is_the_mass_the_step_moves(side):
    """The mass between two planes changes in one step by exactly the flux through
    the first minus the second, with free-slip (links reflected across) or no-slip
    faces along the planes' edges."""
    fluid = Fluid((12, 6, 8), 1.0, nu=0.05, dt=1.0, rho=1.0,
                  boundaries={"x-": "no_slip", "x+": "no_slip", "z-": side, "z+": side})
    rng = np.random.default_rng(7)
    fluid.initialise(velocity=0.01 * rng.standard_normal((3, 8, 6, 12)))
    fluid.run(2)
    def between():  # layers 3..8 along x
        return fluid.density()[:, :, 3:9].sum()
    before = between()
    inflow, outflow = fluid.mass_flux("x", 3.0), fluid.mass_flux("x", 9.0)
    fluid.run(1)
    change = between() - before
    print(f"{side}: mass change {change:.3e}, flux difference {inflow - outflow:.3e}")
    assert change == pytest.approx(inflow - outflow, rel=1e-9, abs=1e-12)


def test_sampler_of_another_grid_is_refused():
    from rockscour import _core
    small = Fluid((4, 4, 4), 1.0, nu=0.05, dt=1.0)
    large = Fluid((8, 8, 8), 1.0, nu=0.05, dt=1.0)
    stats = _core.FluidStatistics(large.lattice, 1)
    with pytest.raises(ValueError, match=r"sampler made for a grid of 8 x 8 x 8 cells, attached to one of 4 x 4 x 4"):
        small.lattice.attach(stats)

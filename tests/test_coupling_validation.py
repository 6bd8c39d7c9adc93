"""Validation of the fluid-solid coupling (partially saturated cells, Noble &
Torczynski 1998 with Holdych's weighting, MRT) against published drag and torque:

  a. simple cubic array of spheres in Stokes flow, K against Zick & Homsy /
     Sangani & Acrivos 1982                                    within 5 %
  b. sphere spinning in still fluid, torque against 8 pi mu R^3 omega with the
     periodic-image factor 1/(1 - c), two box sizes            within 5 %
  c. fixed sphere in a uniform stream, Cd against Schiller & Naumann:
     Re 10 within 5 %; Re 100 within 10 % (D = 12 is 7.5 % high; the error
     falls about as 1/D, and 5 % needs D ~ 20-30: beyond this file's budget)
  d. an irregular hexahedron held in a duct flow at a = 6, 8, 10 cells:
     observed order in (0.5, 3), finest two within 4 %

The set-ups (rockscour.validation.coupling_cases) are the coarsest that pass
with a margin; the numbers quoted in the docstrings were measured with this
build. bench/coupling_drag.py has the drag error against run time at D = 8..24.
Each test prints what it measured.
"""
import math

from rockscour.validation import coupling_cases as C


def show(r, keys):
    print("  " + "  ".join(f"{k}={r[k]:.5g}" if isinstance(r[k], float) else f"{k}={r[k]}" for k in keys))


# --------------------------------------------------------------------------- a

def test_sphere_array_stokes_drag_within_5_percent():
    """D = 9.6 cells in a 24^3 periodic box (c = 0.0335), tau = 0.7, Re = 0.1:
    K = 2.090 against 2.152, -2.9 % (the partially saturated sphere acts slightly
    small; bench/coupling_drag.py: -4.1, -1.6, -0.7, -0.14 % at D = 8, 12, 16, 24)."""
    r = C.sphere_array_drag(cells=24, radius_ratio=0.2, tau=0.7)
    print()
    show(r, ["cells", "diameter_cells", "solid_fraction", "tau", "k", "k_ref", "error", "k_raw",
             "k_driving", "force_balance", "momentum_balance", "reynolds", "steps", "seconds", "drift", "tail"])
    assert r["converged"]
    assert r["reynolds"] < 0.5  # creeping flow
    assert abs(r["error"]) < 0.05
    # Momentum balance at the steady state: the coupling's force is the body force the
    # fluid received, g on the fluid share 1 - B of each cell (measured 0.999; against
    # g (L^3 - covered volume) it is 1.005, as B < eps in partly covered cells). A leak
    # in the exchange, or a mean flow still spinning up, would show here.
    assert abs(r["momentum_balance"] - 1) < 0.005


# --------------------------------------------------------------------------- b

def test_rotating_sphere_torque_within_5_percent():
    """R = 8 cells, tau = 0.8, Re = 0.16, periodic boxes of 24 and 32 cells
    (c = 0.155, 0.065): the raw torque is 16 % and 5 % above 8 pi mu R^3 omega,
    the image-corrected one (T0 / (1 - c)) 1.6 % and 1.8 % below, the same
    within 0.3 % in both boxes."""
    print()
    rs = []
    for cells in (24, 32):
        r = C.rotating_sphere_torque(radius=8.0, cells=cells, tau=0.8)
        show(r, ["cells", "diameter_cells", "solid_fraction", "tau", "reynolds", "torque", "torque_ref",
                 "error", "error_unbounded", "steps", "seconds", "drift"])
        assert r["converged"]
        assert r["reynolds"] < 0.5
        assert abs(r["error"]) < 0.05
        rs.append(r)
    small, large = rs
    # The image correction is what makes the two boxes agree (checked, not assumed).
    assert small["torque"] / large["torque"] - 1 > 0.05
    assert abs((1 + small["error"]) / (1 + large["error"]) - 1) < 0.005


# --------------------------------------------------------------------------- c

SPHERE_DRAG = {
    # Quarter ducts (free-slip symmetry planes through the centre), sizes in D.
    # Re 10: D = 8, duct 12 D wide, inlet 7 D before, outlet 5 D behind: Cd +3.2 %
    #   (+0.6 % against Clift-Grace-Weber). Confinement adds ~+1 % (a 16 D wide duct
    #   gives -0.35 %, a 10 D long inlet -0.2 %); D = 8 -> 12 raises Cd by 0.9 %.
    10: dict(diameter=8.0, half_width=6.0, upstream=7.0, downstream=5.0),
    # Re 100: D = 12, duct 6 D wide, inlet 5 D, outlet 5 D: Cd +7.5 %. In a 6 D duct
    #   with a 3 D inlet: D = 8, 12, 16 give +12.3, +8.8, +7.1 % (first order in 1/D,
    #   extrapolating to ~+2.4 %, mostly that duct's confinement).
    100: dict(diameter=12.0, half_width=3.0, upstream=5.0, downstream=5.0),
}
TOLERANCE = {10: 0.05, 100: 0.10}


def test_sphere_drag_schiller_naumann_re10():
    check_sphere_drag(10)


def test_sphere_drag_schiller_naumann_re100():
    check_sphere_drag(100)


def check_sphere_drag(re):
    r = C.sphere_drag(re, rel_tol=1e-3 if re < 100 else 2e-3, **SPHERE_DRAG[re])
    print()
    show(r, ["reynolds", "diameter_cells", "tau", "u_lattice", "domain", "full_duct_diameters", "blockage",
             "cd", "cd_ref", "error", "cd_cgw", "error_cgw", "steps", "seconds", "drift"])
    assert r["converged"]
    assert r["u_lattice"] * math.sqrt(3) <= 0.1  # Mach
    assert abs(r["error"]) < TOLERANCE[re]


# --------------------------------------------------------------------------- d

BLOCK_RESOLUTIONS = (6, 8, 10)


def test_fixed_block_force_converges():
    """Irregular hexahedron of volume a^3, a = 6, 8, 10 cells, in a square duct
    3.5 a wide (free-slip walls), Re = U a / nu = 5, tau = 0.7 at every resolution
    (diffusive scaling): Cd = 10.98, 11.50, 11.81, observed order 1.04,
    Richardson-extrapolated 13.0, so a = 10 is still ~9 % low (first order, as
    if the block were ~1 cell smaller in its linear size).

    The bound on the finest two, 4 %: for a first-order method Cd(a) = Cd (1 - C/a)
    they differ by C (1/8 - 1/10) = 0.025 C, so 4 % allows an error constant up to
    C = 1.6 cells (measured 1.0, 2.7 %); a solution that stopped converging (order
    near 0) fails the order test instead."""
    print()
    rs, order, extrapolated = C.fixed_block_series(BLOCK_RESOLUTIONS, reynolds=5.0, tau=0.7, half_width=1.75,
                                                   rel_tol=1e-3)
    for r in rs:
        show(r, ["resolution", "tau", "u_lattice", "domain", "cd", "cy", "cz", "covered_volume",
                 "steps", "seconds", "drift"])
        assert r["converged"]
    values = [r["cd"] for r in rs]
    print(f"  observed order {order}, Richardson-extrapolated Cd {extrapolated}, "
          f"finest two differ by {values[-1] / values[-2] - 1:+.2%}")
    assert order is not None and 0.5 < order < 3
    assert abs(values[-1] / values[-2] - 1) < 0.04

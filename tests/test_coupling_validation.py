"""Validation of the fluid-solid coupling (partially saturated cells, Noble &
Torczynski 1998 with Holdych's weighting, MRT) against published drag and torque:

  a. simple cubic array of spheres in Stokes flow, K against Zick & Homsy /
     Sangani & Acrivos 1982                                    within 5 %
  b. sphere spinning in still fluid, torque against 8 pi mu R^3 omega with the
     periodic-image factor 1/(1 - c), two box sizes            within 5 %
  c. fixed sphere in a uniform stream, Cd against Schiller & Naumann:
     Re 1 and 10 within 5 % (D = 8); Re 100 falling with D = 8, 10, 12 and
     within 10 % at 12, within 5 % at D = 24 (a long run: ROCKSCOUR_LONG_TESTS=1)
     (long runs: Re 50 and 100 at D = 12 in a 10 D duct; a face-on cube at
     Re 10, 50, 100 against Hoelzer & Sommerfeld 2008)
  d. an irregular hexahedron held in a duct flow at a = 6, 8, 10 cells:
     observed order in (0.5, 3), finest two within 4 %

The set-ups (rockscour.validation.coupling_cases) are the coarsest that pass
with a margin; the numbers quoted in the docstrings were measured with this
build. bench/coupling_drag.py has the drag error against run time at D = 8..24.
Each test prints what it measured.
"""
import math

import pytest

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

def check_sphere_drag(r):
    print()
    show(r, ["reynolds", "diameter_cells", "tau", "u_lattice", "domain", "full_duct_diameters", "blockage",
             "cd", "cd_ref", "error", "cd_cgw", "error_cgw", "steps", "seconds", "drift"])
    assert r["converged"]
    assert r["u_lattice"] * math.sqrt(3) <= 0.1  # Mach


# Long: 260-320 s on the Intel Xeon AVX-512 VM (where the suite ran 26-40 min);
# the sphere arrays (test_coupling_hydrostatics.py, the Stokes array below) and
# ten Cate E2 keep drag in the suite.
@pytest.mark.long
def test_sphere_drag_schiller_naumann_re1():
    """D = 8, tau = 1 (U = 0.021), duct 12 D wide, 7 D inlet, 5 D outlet: Cd = 27.20,
    -1.4 % (+0.2 % against Clift-Grace-Weber, whose curve lies 1.6 % below
    Schiller-Naumann at Re 1). Two errors of about 4-5 % make it, in opposite
    directions (measured): the duct's confinement, Cd falls 1.6 % when the duct is
    16 D wide (+3.7 % at 12 D if it falls as 1/width^2, Oseen-screened), and the
    resolution, Cd rises 1.8 % from D = 8 to 10 (about -5 % at D = 8 if second
    order, as the sphere array's Stokes drag converges; at tau = 1 the partially
    saturated sphere acts small, docs/validation.md)."""
    r = C.sphere_drag(1.0, diameter=8.0, rel_tol=1e-3, **C.SPHERE_DRAG_DUCTS[1])
    check_sphere_drag(r)
    assert abs(r["error"]) < 0.05


@pytest.mark.long  # 122 s on the Intel Xeon AVX-512 VM
def test_sphere_drag_schiller_naumann_re10():
    """D = 8, tau 0.62, duct 12 D wide: Cd +3.2 % (+0.6 % against Clift-Grace-Weber).
    Confinement adds ~+1 % (a 16 D wide duct gives -0.35 %, a 10 D long inlet
    -0.2 %); D = 8 -> 12 raises Cd by 0.9 %."""
    r = C.sphere_drag(10.0, diameter=8.0, rel_tol=1e-3, **C.SPHERE_DRAG_DUCTS[10])
    check_sphere_drag(r)
    assert abs(r["error"]) < 0.05


RE100_SERIES = (8.0, 10.0, 12.0)


@pytest.mark.long  # 220 s on the Intel Xeon AVX-512 VM
def test_sphere_drag_schiller_naumann_re100_falls_with_resolution():
    """Re 100 (tau 0.512-0.518, U = 0.05), duct 6 D wide, 5 D inlet and outlet, D = 8,
    10, 12, each from the previous one's flow: Cd +10.9, +8.8, +7.4 %, falling with
    D (the boundary layer, ~D/10 thick, is one cell at D = 10). Within 10 % here;
    within 5 % needs D ~ 24: test_sphere_drag_schiller_naumann_re100_at_d24 (long).
    The observed order from these three is too uncertain to extrapolate on: 0.74
    here, 0.47 with a steady-state tolerance of 5e-4 instead of 1e-3."""
    rs, order, extrapolated = C.sphere_drag_series(100.0, RE100_SERIES, rel_tol=1e-3, **C.SPHERE_DRAG_DUCTS[100])
    for r in rs:
        check_sphere_drag(r)
    print(f"  observed order {order}, Richardson-extrapolated Cd {extrapolated}")
    errors = [r["error"] for r in rs]
    assert all(e > 0 for e in errors)
    assert all(b < a - 0.005 for a, b in zip(errors, errors[1:]))  # each refinement lowers Cd by > 0.5 %
    assert errors[-1] < 0.10


@pytest.mark.long
def test_sphere_drag_schiller_naumann_re100_at_d24():
    """Re 100 at D = 24 (tau 0.536) in the same duct, from the D = 12 flow: within 5 %."""
    rs, _, _ = C.sphere_drag_series(100.0, (12.0, 24.0), rel_tol=5e-4, **C.SPHERE_DRAG_DUCTS[100])
    for r in rs:
        check_sphere_drag(r)
    assert abs(rs[-1]["error"]) < 0.05


# Wider ducts for the moderate Reynolds numbers (10 D wide, 5 D inlet and outlet): at
# Re 100, D = 8 the 6 D duct of SPHERE_DRAG_DUCTS[100] adds 1.9 % to Cd (+10.9 % -> +9.0 %
# at 10 D; a 8 D inlet and 10 D outlet change it by -0.3 %).
WIDE_DUCT = dict(half_width=5.0, upstream=5.0, downstream=5.0)


MODERATE_RE_MISSED = ("issue 16 target missed: Cd +5.94 % (Re 50) and +5.76 % (Re 100) at D = 12 in the "
                      "10 D duct, docs/validation.md")


@pytest.mark.long
@pytest.mark.parametrize("re", [50.0, 100.0])
def test_sphere_drag_schiller_naumann_moderate_re_d12(re):
    """Re 50 and 100 at D = 12 in the 10 D duct, issue 16's target: within 5 %.
    Measured (AMD EPYC): +5.94 % (Re 50, tau 0.536, 489 s on 1 thread) and
    +5.76 % (Re 100, tau 0.518, 637 s); at D = 8 +7.44 % and +8.98 %."""
    r = C.sphere_drag(re, diameter=12.0, rel_tol=1e-3, **WIDE_DUCT)
    check_sphere_drag(r)  # a run that does not converge fails, it is no known miss
    assert abs(r["error"]) < 0.08  # what was measured, with a margin: worse is a regression
    if abs(r["error"]) >= 0.05:
        pytest.xfail(f"{MODERATE_RE_MISSED}; this run {r['error']:+.2%}")


@pytest.mark.long
@pytest.mark.parametrize("re, duct", [(10.0, C.SPHERE_DRAG_DUCTS[10]), (50.0, WIDE_DUCT), (100.0, WIDE_DUCT)])
def test_cube_drag_hoelzer_sommerfeld(re, duct):
    """A fixed cube face-on to the stream, d_v = 10 cells (edge 8.06, so its faces
    cut cells), against Hoelzer & Sommerfeld 2008 with the face-on sphericities
    within 5 % (and Haider & Levenspiel 1989 within 6 %; the correlations differ by
    4.6 % at Re 10 and 2.6 % at Re 100). Measured: Re 10 +1.8 % (HL -2.7 %),
    Re 100 -2.2 % (HL -4.7 %)."""
    r = C.cube_drag(re, diameter=10.0, rel_tol=1e-3, **duct)
    print()
    show(r, ["reynolds", "diameter_cells", "edge_cells", "tau", "u_lattice", "domain", "cd", "cd_ref", "error",
             "cd_hl", "error_hl", "steps", "seconds", "drift"])
    assert r["converged"]
    assert abs(r["error"]) < 0.05
    assert abs(r["error_hl"]) < 0.06


def test_drag_correlations_reduce_to_the_sphere():
    """The cube's reference: at sphericity 1 Hoelzer & Sommerfeld is their sphere,
    24/Re + 3/sqrt(Re) + 0.421; the face-on cube's sphericities from its geometry."""
    for re in (1.0, 10.0, 50.0, 100.0):
        assert C.holzer_sommerfeld_cd(re, 1.0, 1.0, 1.0) == pytest.approx(24 / re + 3 / math.sqrt(re) + 0.421)
    # face-on cube: equal-volume sphere's cross-section 1.2090 a^2 (crosswise), over 2 a^2 (lengthwise)
    assert C.CUBE_FACE_ON["sphericity"] == pytest.approx(0.806, abs=5e-4)
    assert C.CUBE_FACE_ON["crosswise"] == pytest.approx(1.2090, abs=5e-4)
    assert C.CUBE_FACE_ON["lengthwise"] == pytest.approx(0.6045, abs=5e-4)


# --------------------------------------------------------------------------- d

BLOCK_RESOLUTIONS = (6, 8, 10)


@pytest.mark.long  # 100 s on the Intel Xeon AVX-512 VM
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

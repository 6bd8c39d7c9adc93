"""Analytic flows: relative L2 velocity error below 1% at moderate resolution
and an observed order of convergence of about 2, for MRT and BGK.

Cases (rockscour.validation.lbm_cases, diffusive scaling at fixed tau):
impulsively started Couette flow, gravity-driven plane Poiseuille flow
started from rest, a film down a plane inclined at 30 degrees with a
free-slip surface, and the 3-D Taylor-Green vortex decay.
"""
import pytest

from rockscour.validation import lbm_cases as C

CHANNEL_RESOLUTIONS = (8, 16, 32, 64)
MODERATE = 16
TAYLOR_GREEN_RESOLUTIONS = (16, 24, 32, 48)
TAYLOR_GREEN_MODERATE = 48  # 7.6 cells per vortex half-wavelength


def check_convergence(case, collision, resolutions, moderate, max_error=0.01):
    results = [C.CASES[case](n, collision) for n in resolutions]
    order = C.observed_order(results)
    for r in results:
        print(f"{case:14s} {collision}  n={r['n']:3d}  steps={r['steps']:6d}  "
              f"L2 error={r['error']:.3e}")
    print(f"{case} {collision}: observed order {order:.3f}")
    at_moderate = next(r for r in results if r["n"] == moderate)
    assert at_moderate["error"] < max_error
    assert 1.8 < order < 2.25
    # Each refinement must reduce the error (no plateau hiding behind the fit).
    for coarse, fine in zip(results, results[1:]):
        assert fine["error"] < 0.6 * coarse["error"]


@pytest.mark.parametrize("collision", ["mrt", "bgk"])
@pytest.mark.parametrize("case", ["couette", "poiseuille", "inclined_film"])
def test_channel_flow_converges(case, collision):
    check_convergence(case, collision, CHANNEL_RESOLUTIONS, MODERATE)


@pytest.mark.parametrize("collision", ["mrt", "bgk"])
def test_taylor_green_vortex_converges(collision):
    check_convergence("taylor_green", collision, TAYLOR_GREEN_RESOLUTIONS,
                      TAYLOR_GREEN_MODERATE)

"""The single-precision build option (ROCKSCOUR_SINGLE_PRECISION) builds,
and its fluid still converges. scripts/build_single_precision.sh builds it in
<build>/float, its module in <build>/float/python/rockscour (the Python files
are linked from plugin/); scripts/run_tests.sh has run it before the suite, so
here it is an incremental no-op unless the sources changed. Then the analytic
cases run there."""
import os
import subprocess
import sys

import pytest

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MAIN_BUILD = os.environ.get("ROCKSCOUR_BUILD_DIR", os.path.join(REPO, "build"))
PACKAGE = os.path.join(MAIN_BUILD, "float", "python", "rockscour")

CHECK = r"""
import sys
sys.path.insert(0, sys.argv[1])
import rockscour
from rockscour.validation import lbm_cases as C
assert rockscour.__file__.startswith(sys.argv[1]), rockscour.__file__
print("real bytes", rockscour.kokkos_info()["real_bytes"])
for case, ns in (("poiseuille", (8, 16, 32)), ("taylor_green", (16, 24, 32))):
    for coll in ("mrt", "bgk"):
        rs = [C.CASES[case](n, coll) for n in ns]
        print(case, coll, " ".join(f"{r['error']:.3e}" for r in rs), f"order {C.observed_order(rs):.3f}")
"""


def build_float():
    subprocess.run(["bash", os.path.join(REPO, "scripts", "build_single_precision.sh")],
                   check=True, capture_output=True, text=True)


def test_single_precision_build_converges():
    try:
        build_float()
    except subprocess.CalledProcessError as e:
        pytest.fail(f"single-precision build failed:\n{e.stdout[-3000:]}\n{e.stderr[-3000:]}")
    run = subprocess.run([sys.executable, "-c", CHECK, os.path.dirname(PACKAGE)],
                         capture_output=True, text=True, timeout=600)
    print(run.stdout)
    assert run.returncode == 0, run.stderr
    assert "real bytes 4" in run.stdout
    for line in run.stdout.splitlines():
        if "order" not in line:
            continue
        *_, e8, e16, e32, _, order = line.split()
        # Rounding in float adds ~1e-6 relative; second order must survive.
        assert float(e16) < 0.02 and float(order) > 1.8, line


COUPLED = r"""
import sys
sys.path.insert(0, sys.argv[1])
import rockscour
from rockscour.validation import coupling_cases
assert rockscour.__file__.startswith(sys.argv[1]), rockscour.__file__
result = coupling_cases.momentum_exchange()
print(f"exchanged {result['exchanged']:.3e} drift {result['drift']:.3e}")
"""


def test_single_precision_coupling_conserves_momentum():
    """The partially saturated blend and the bodies' loads in float: a sphere
    and a turned block, moving and spinning in a periodic box, exchange
    momentum with the fluid (integrated with the returned forces); fluid plus
    bodies keep their momentum to float rounding: measured 5.1e-6 relative
    over the 60 steps (the double build keeps it to 1e-11); a load counted
    twice or lost would be of the order of the 1.1 exchanged."""
    build_float()
    run = subprocess.run([sys.executable, "-c", COUPLED, os.path.dirname(PACKAGE)],
                         capture_output=True, text=True, timeout=600)
    print(run.stdout)
    assert run.returncode == 0, run.stderr
    exchanged, drift = (float(v) for v in run.stdout.split()[1::2])
    assert exchanged > 0.05  # the fluid really took momentum from the bodies
    assert drift < 5e-5

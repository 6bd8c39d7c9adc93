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

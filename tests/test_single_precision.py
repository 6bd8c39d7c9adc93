"""The single-precision build option (ROCKSCOUR_SINGLE_PRECISION) builds,
and its fluid still converges. Configures a second build in
<build>/float whose module goes to <build>/float/python/rockscour (the Python
files are linked from plugin/), then runs the analytic cases there."""
import os
import subprocess
import sys

import pytest

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MAIN_BUILD = os.environ.get("ROCKSCOUR_BUILD_DIR", os.path.join(REPO, "build"))
FLOAT_BUILD = os.path.join(MAIN_BUILD, "float")
PACKAGE = os.path.join(FLOAT_BUILD, "python", "rockscour")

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
    tarball = os.path.join(MAIN_BUILD, "_deps", "download", "pykokkos-base-0.0.7.tar.gz")
    args = ["cmake", "-S", REPO, "-B", FLOAT_BUILD, "-DROCKSCOUR_SINGLE_PRECISION=ON",
            f"-DROCKSCOUR_MODULE_DIR={PACKAGE}", "-DROCKSCOUR_BUILD_TESTS=OFF"]
    if os.path.exists(tarball):
        args.append(f"-DROCKSCOUR_KOKKOS_SDIST={tarball}")
    subprocess.run(args, check=True, capture_output=True, text=True)
    subprocess.run(["cmake", "--build", FLOAT_BUILD, "-j2", "--target", "_core"],
                   check=True, capture_output=True, text=True)
    for name in ("__init__.py", "fluid.py", "validation"):
        link = os.path.join(PACKAGE, name)
        if not os.path.lexists(link):
            os.symlink(os.path.join(REPO, "plugin", "rockscour", name), link)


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

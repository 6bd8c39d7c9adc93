"""The fluid runs inside Debian's YADE (yade -n -x), with the threads YADE
is given (-j2), through the package that setup.sh registers for
/usr/bin/python3. Skipped where YADE is not installed."""
import math
import os
import shutil
import subprocess

import pytest

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

SCRIPT = """
import sys
sys.path.insert(0, {plugin!r})
import rockscour
from rockscour import Fluid
f = Fluid(shape=(8, 8, 8), dx=1e-3, nu=1e-6, dt=1e-4, gravity=(0.0, 0.0, -9.81),
          boundaries={{"z-": "no_slip", "z+": "free_slip"}})
f.run(20)
print("FLUID", rockscour.kokkos_info()["concurrency"], f.lattice.steps, f.velocity().max())
"""


@pytest.mark.skipif(shutil.which("yade") is None, reason="YADE not installed")
def test_fluid_runs_inside_yade(tmp_path):
    script = tmp_path / "fluid_in_yade.py"
    script.write_text(SCRIPT.format(plugin=os.path.join(REPO, "plugin")))
    run = subprocess.run(["yade", "-n", "-j2", "-x", str(script)], capture_output=True,
                         text=True, timeout=300, cwd=tmp_path)
    line = next((l for l in run.stdout.splitlines() if l.startswith("FLUID")), None)
    print(run.stdout[-500:])
    assert line is not None, run.stdout[-2000:] + run.stderr[-2000:]
    _, threads, steps, umax = line.split()
    assert int(threads) == 2 and int(steps) == 20 and math.isfinite(float(umax))

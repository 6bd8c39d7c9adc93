"""The user-facing example runs, writes its ParaView series and meets its
own validation criterion (relative L2 error of the film profile < 1%)."""
import os
import re
import subprocess
import sys

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_inclined_film_example():
    script = os.path.join(REPO, "examples", "fluid_inclined_film.py")
    run = subprocess.run([sys.executable, script], capture_output=True, text=True, timeout=300)
    print(run.stdout)
    assert run.returncode == 0, run.stderr
    error = float(re.search(r"relative L2 error of the velocity profile: (\S+)", run.stdout).group(1))
    assert error < 0.01
    pvd = re.search(r"ParaView series: (\S+)", run.stdout).group(1)
    with open(pvd) as f:
        listed = re.findall(r'file="([^"]+)"', f.read())
    assert len(listed) >= 2
    assert all(os.path.exists(os.path.join(os.path.dirname(pvd), name)) for name in listed)

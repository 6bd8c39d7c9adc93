"""Run a script in the real Debian YADE (``yade -n -x``) and read what it
reports: each ``report(key=value, ...)`` call in the script prints one JSON
line that :func:`run_yade` collects into a dict. No mock of YADE anywhere."""
import json
import os
import shutil
import subprocess
import textwrap

import pytest

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PLUGIN = os.path.join(REPO, "plugin")
MARK = "ROCKSCOUR-REPORT "

needs_yade = pytest.mark.skipif(shutil.which("yade") is None, reason="YADE not installed")

PRELUDE = f"""
import json as _json, sys as _sys
_sys.path.insert(0, {PLUGIN!r})
from rockscour import *
def report(**values):
    print({MARK!r} + _json.dumps(values), flush=True)
def failure(action):
    try:
        action()
    except Exception as e:
        return str(e)
    return None
"""


def run_yade(script, tmp_path, threads=1, timeout=600, expect_failure=False):
    """Run ``script`` (source text; ``report``, ``failure(action)`` (the message
    of what action() raised, or None) and ``from rockscour import *`` are
    predefined) in ``yade -n -j<threads> -x``; returns the merged reports.
    A script that raises fails the test with YADE's output, unless
    ``expect_failure`` (then the reports so far and the output are returned
    under '_output')."""
    path = tmp_path / "script.py"
    path.write_text(PRELUDE + textwrap.dedent(script) + f"\nprint({MARK!r} + _json.dumps({{'_done': True}}))\n")
    env = dict(os.environ, OMP_WAIT_POLICY="passive")
    run = subprocess.run(["yade", "-n", f"-j{threads}", "-x", str(path)], capture_output=True, text=True,
                         timeout=timeout, cwd=tmp_path, env=env)
    reports = {}
    for line in run.stdout.splitlines():
        if line.startswith(MARK):
            reports.update(json.loads(line[len(MARK):]))
    output = run.stdout[-6000:] + "\n" + run.stderr[-6000:]
    if expect_failure:
        reports["_output"] = output
        return reports
    assert reports.get("_done"), f"YADE script failed (rc {run.returncode}):\n{output}"
    return reports

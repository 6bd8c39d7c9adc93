"""Thread independence: every cell's update reads only the previous state, so
a run on 1 and on 2 OpenMP threads must agree bit for bit."""
import json
import os
import subprocess
import sys

import pytest

HELPER = os.path.join(os.path.dirname(os.path.abspath(__file__)), "helpers_threads.py")


def run_helper(scene, threads):
    env = dict(os.environ)
    env.pop("ROCKSCOUR_THREADS", None)  # would override OMP_NUM_THREADS
    env["OMP_NUM_THREADS"] = str(threads)
    env["OMP_PROC_BIND"] = "false"
    done = subprocess.run([sys.executable, HELPER, scene], env=env, capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout.strip().splitlines()[-1])
    print(threads, "thread(s):", result)
    return result


@pytest.mark.parametrize("scene,variant", [("walls", [True, True, True]),
                                           ("periodic", [False, False, False])])
def test_one_and_two_threads_agree_bitwise(scene, variant):
    one = run_helper(scene, 1)
    two = run_helper(scene, 2)
    assert one["concurrency"] == 1
    assert two["concurrency"] == 2
    for r in (one, two):
        assert r["variant"] == variant
        assert r["steps"] == 50 and r["finite"]
        assert r["sha256"] != r["initial_sha256"]  # the state did evolve
        assert r["max_speed"] > 1e-3
    assert one["initial_sha256"] == two["initial_sha256"]
    assert one["sha256"] == two["sha256"]
    assert one["velocity_sha256"] == two["velocity_sha256"]
    assert one["eddy_sha256"] == two["eddy_sha256"]

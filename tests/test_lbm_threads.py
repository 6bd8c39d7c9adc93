"""Thread independence: every cell's update reads only the previous state, so
a run on 1 and on 2 OpenMP threads must agree bit for bit."""
import numpy as np
import pytest

from helpers_threads import run as run_helper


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


def test_moving_bed_on_two_threads_is_the_one_thread_run_and_repeats_bitwise():
    """Blocks in the lower half: the two threads' parts of the x-lines are cut
    by cost. Every line is stepped once (populations bitwise those of 1 thread, loads
    not counted twice); the loads, summed per thread, agree with 1 thread to
    round-off and repeat bitwise from run to run (the parts do not depend on timing)."""
    one = run_helper("bed", 1)
    two = run_helper("bed", 2)
    again = run_helper("bed", 2)
    assert (one["concurrency"], two["concurrency"]) == (1, 2)
    assert one["finite"] and one["covered_cells"] > 500
    assert one["sha256"] == two["sha256"] == again["sha256"]
    assert two["loads_sha256"] == again["loads_sha256"]
    a, b = np.array(one["loads"]), np.array(two["loads"])
    scale = np.abs(a).max()
    assert scale > 0
    assert np.abs(a - b).max() <= 1e-12 * scale

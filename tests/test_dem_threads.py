"""Thread independence of the block DEM: contacts are computed in parallel
and summed per block over its pairs in pair order (in parallel), so 1 and 2
OpenMP threads give the same bits."""
from helpers_threads import run


def test_blocks_one_and_two_threads_agree_bitwise():
    one = run("blocks", 1)
    two = run("blocks", 2)
    assert one["concurrency"] == 1 and two["concurrency"] == 2
    for r in (one, two):
        assert r["finite"] and r["steps"] == 8000
        assert r["contacts"] > 15  # the blocks landed and touch
        assert r["sha256"] != r["initial_sha256"]
    assert one["sha256"] == two["sha256"]

"""Long runs from Python: Ctrl-C (SIGINT) stops Fluid.run(10**12) and
BlockSystem.step(10**9) after a whole step, with the state consistent (they
ignored it); a second Python thread stepping the same BlockSystem is refused
with an error (it aborted with "double free or corruption")."""
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from rockscour import blocks

PLUGIN = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "plugin")

# Each child starts a run far too long to finish, is interrupted, goes on 50
# steps, and compares that with a fresh run of as many steps straight through.
CHILD = {
    "fluid": """
from rockscour import Fluid
def make():
    return Fluid((16, 16, 16), dx=1e-3, dt=1e-4, gravity=(1e-3, 0, 0))
f = make()
print("started", flush=True)
try:
    f.run(10**12)
except KeyboardInterrupt:
    n = f.lattice.steps
    f.run(50)
    straight = make()
    straight.run(n + 50)
    print("interrupted", n, bool(np.isfinite(f.velocity()).all()), bool(np.array_equal(f.velocity(), straight.velocity())),
          flush=True)
""",
    "blocks": """
from rockscour import blocks
def make():
    s = blocks.BlockSystem(gravity=(0, 0, -9.81), damping=0.1)
    m = s.add_material()
    blocks.plane_wall(s, m, point=(0, 0, 0), normal=(0, 0, 1), extent=1.0)
    blocks.add_block(s, blocks.box(.1, .1, .1, centre=(0, 0, 0.06)), m)  # falls, bounces, settles
    s.time_step = 0.5 * s.critical_time_step
    return s
s = make()
print("started", flush=True)
try:
    s.step(10**9)
except KeyboardInterrupt:
    n = s.iteration
    s.step(50)
    straight = make()
    straight.step(n + 50)
    print("interrupted", n, bool(np.isfinite(s.positions).all()), bool(np.array_equal(s.positions, straight.positions)),
          flush=True)
""",
}


@pytest.mark.parametrize("what", sorted(CHILD))
def test_ctrl_c_stops_a_long_run_after_a_whole_step(what):
    """SIGINT 1 s into a run of 10**12 fluid steps or 10**9 block steps: it
    stops within seconds, raising KeyboardInterrupt, at a whole step: going on
    50 steps gives bitwise what a run of as many steps straight through gives."""
    # A suite started in the background (`cmd &` in a script) ignores SIGINT,
    # and a child inherits that: the child takes Python's own handler back.
    code = (f"import signal, sys; sys.path.insert(0, {PLUGIN!r})\n"
            "signal.signal(signal.SIGINT, signal.default_int_handler)\nimport numpy as np\n" + CHILD[what])
    child = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             env=dict(os.environ, OMP_NUM_THREADS="1"))
    try:
        assert child.stdout.readline().strip() == "started"
        time.sleep(1.0)
        sent = time.perf_counter()
        child.send_signal(signal.SIGINT)
        out, err = child.communicate(timeout=20)
        stopped_after = time.perf_counter() - sent
    finally:
        child.kill()
    print(what, out, err[-2000:], f"stopped {stopped_after:.2f} s after SIGINT")
    words = out.split()
    assert words[0] == "interrupted", out + err
    steps, finite, same = int(words[1]), words[2] == "True", words[3] == "True"
    assert steps > 0 and finite and same
    assert stopped_after < 15  # includes the two comparison runs


def test_second_thread_stepping_the_same_blocks_is_refused():
    """While one thread steps a BlockSystem (the GIL released), another
    thread's step, add_block, remove_blocks, set_velocity, impose_states,
    compute_contact_forces or time_step on it is refused by name; the first
    run finishes as if alone."""
    def system():
        s = blocks.BlockSystem(gravity=(0, 0, -9.81))
        m = s.add_material()
        blocks.plane_wall(s, m, point=(0, 0, 0), normal=(0, 0, 1), extent=1.0)
        blocks.add_block(s, blocks.box(.1, .1, .1, centre=(0, 0, 0.05)), m)  # on the floor: the probe times contact steps
        s.time_step = 0.5 * s.critical_time_step
        return s, m

    def threaded(system, steps):
        worker = threading.Thread(target=system.step, args=(steps,))
        worker.start()
        return worker

    probe, _ = system()
    start = time.perf_counter()
    threaded(probe, 2000).join()
    steps = int(2000 * 1.0 / (time.perf_counter() - start))  # about 1 s here, on any machine
    s, m = system()
    worker = threaded(s, steps)
    time.sleep(0.2)
    refusals = []
    for call in (lambda: s.step(1), lambda: blocks.add_block(s, blocks.box(.1, .1, .1, centre=(1, 0, 0.06)), m),
                 lambda: s.remove_blocks([1]), lambda: s.set_velocity(1, (1, 0, 0)),
                 lambda: s.impose_states(s.positions, s.orientations, s.velocities, s.angular_velocities),
                 lambda: s.compute_contact_forces(0.0), lambda: setattr(s, "time_step", 1e-9)):
        assert worker.is_alive(), "the run ended before the second thread tried"
        with pytest.raises(RuntimeError, match="another Python thread") as info:
            call()
        refusals.append(str(info.value))
    worker.join()
    print(steps, "steps;", refusals)
    alone, _ = system()
    threaded(alone, steps).join()  # from a thread too, as the first
    assert s.iteration == steps and np.array_equal(s.positions, alone.positions)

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

CHILD = {
    "fluid": """
from rockscour import Fluid
f = Fluid((16, 16, 16), dx=1e-3, dt=1e-4, gravity=(1e-3, 0, 0))
print("started", flush=True)
try:
    f.run(10**12)
except KeyboardInterrupt:
    u = f.velocity()
    print("interrupted", f.lattice.steps, bool(np.isfinite(u).all()), abs(f.mass() / 1000 / 0.016**3 - 1), flush=True)
""",
    "blocks": """
from rockscour import blocks
s = blocks.BlockSystem(gravity=(0, 0, -9.81))
m = s.add_material()
blocks.plane_wall(s, m, point=(0, 0, 0), normal=(0, 0, 1), extent=1.0)
blocks.add_block(s, blocks.box(.1, .1, .1, centre=(0, 0, 0.05)), m)
s.time_step = 0.5 * s.critical_time_step
print("started", flush=True)
try:
    s.step(10**9)
except KeyboardInterrupt:
    print("interrupted", s.iteration, bool(np.isfinite(s.positions).all()),
          abs(s.time / (s.iteration * s.time_step) - 1), flush=True)
""",
}


@pytest.mark.parametrize("what", sorted(CHILD))
def test_ctrl_c_stops_a_long_run_after_a_whole_step(what):
    """SIGINT 1 s into a run of 10**12 fluid steps or 10**9 block steps: it
    stops within a second, raising KeyboardInterrupt, with a finite state at a
    whole step (fluid mass conserved; block time = steps x dt to 1e-9: the
    time is a sum of steps, n eps off; a half step would be 1 / (2 n) off)."""
    code = f"import sys; sys.path.insert(0, {PLUGIN!r})\nimport numpy as np\n" + CHILD[what]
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
    steps, finite, drift = int(words[1]), words[2] == "True", float(words[3])
    assert steps > 0 and finite
    assert drift < 1e-9
    assert stopped_after < 5


def test_second_thread_stepping_the_same_blocks_is_refused():
    """While one thread steps a BlockSystem (the GIL released), another
    thread's step, add_block or remove_blocks on it is refused by name; the
    first run finishes as if alone."""
    def system():
        s = blocks.BlockSystem(gravity=(0, 0, -9.81))
        m = s.add_material()
        blocks.plane_wall(s, m, point=(0, 0, 0), normal=(0, 0, 1), extent=1.0)
        blocks.add_block(s, blocks.box(.1, .1, .1, centre=(0, 0, 0.06)), m)
        s.time_step = 0.5 * s.critical_time_step
        return s, m

    s, m = system()
    steps = 200_000
    worker = threading.Thread(target=s.step, args=(steps,))
    worker.start()
    time.sleep(0.2)
    refusals = []
    for call in (lambda: s.step(1), lambda: blocks.add_block(s, blocks.box(.1, .1, .1, centre=(1, 0, 0.06)), m),
                 lambda: s.remove_blocks([1])):
        with pytest.raises(RuntimeError, match="another Python thread") as info:
            call()
        refusals.append(str(info.value))
    running = worker.is_alive()
    worker.join()
    print(refusals, "worker was still running:", running)
    assert running, "the run ended before the second thread tried: make it longer"
    alone, _ = system()
    lone = threading.Thread(target=alone.step, args=(steps,))  # stepped from a thread too, as the first
    lone.start()
    lone.join()
    assert s.iteration == steps and np.array_equal(s.positions, alone.positions)

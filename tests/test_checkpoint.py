"""Checkpoints (issue 21): a run saved, loaded in a new process and run on is
bitwise the run that never stopped, on 1 and 2 threads; a process killed while
writing leaves the last good checkpoint; bad files are refused, naming why."""
import glob
import json
import os
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import helpers_checkpoint as scenes
from rockscour import checkpoint
from rockscour.checkpoint import CheckpointError

HELPER = os.path.join(os.path.dirname(os.path.abspath(__file__)), "helpers_checkpoint.py")


def helper(*args, threads=1):
    env = dict(os.environ)
    env.pop("ROCKSCOUR_THREADS", None)  # would override OMP_NUM_THREADS
    env.update(OMP_NUM_THREADS=str(threads), OMP_PROC_BIND="false")
    done = subprocess.run([sys.executable, HELPER, *map(str, args)], env=env, capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout.strip().splitlines()[-1])
    assert result["concurrency"] == threads
    return result


@pytest.mark.parametrize("threads", [1, 2])
@pytest.mark.parametrize("scene, steps", [("fluid", 150), ("blocks", 3000)])
def test_saved_loaded_and_continued_in_a_new_process_is_bitwise_the_straight_run(tmp_path, scene, steps, threads):
    path = tmp_path / "run.h5"
    straight = helper(scene, "straight", steps, path, threads=threads)  # 2 x steps, never saved
    saved = helper(scene, "save", steps, path, threads=threads)         # saved after `steps`, then on
    resumed = helper(scene, "resume", steps, path, threads=threads)     # a new process from the file
    print(f"{scene}, {threads} thread(s): {straight}")
    if scene == "blocks":  # the pile is saved while blocks slide: their shear springs are at the limit
        assert saved.pop("sliding_at_save") > 0
        assert straight["contacts"] > 0
    assert straight == saved == resumed


def test_blocks_checkpoint_carries_the_contact_history():
    """The bitwise test above is not blind: restoring everything but the shear
    springs (zeroed) gives another run."""
    system = scenes.pile()
    system.step(3000)
    state = system.state()
    twin = scenes.pile()
    twin.restore_state(state)
    springless = dict(state)
    springless["real/pair_state"] = state["real/pair_state"].copy()
    springless["real/pair_state"].reshape(-1, 19)[:, 3:6] = 0.0  # shear force of every pair
    other = scenes.pile()
    other.restore_state(springless)
    for s in (system, twin, other):
        s.step(200)
    assert np.array_equal(system.positions, twin.positions)
    assert not np.array_equal(system.positions, other.positions)


def test_killed_while_writing_leaves_the_last_good_checkpoint(tmp_path):
    path = tmp_path / "run.h5"
    env = dict(os.environ, OMP_NUM_THREADS="1")
    env.pop("ROCKSCOUR_THREADS", None)
    victim = subprocess.Popen([sys.executable, HELPER, "writer", path], env=env, stdout=subprocess.PIPE, text=True)
    try:
        saved = json.loads(victim.stdout.readline())["saved"]  # one complete checkpoint first
        deadline = time.time() + 120
        partial = []
        while not partial and time.time() < deadline:  # a later write is under way, 1 MiB of it on disk
            partial = [f for f in glob.glob(str(tmp_path / ".run.h5.*.partial")) if _size(f) > 1 << 20]
        victim.send_signal(signal.SIGKILL)
        victim.wait(30)
    finally:
        if victim.poll() is None:
            victim.kill()
    last = [json.loads(line)["saved"] for line in victim.stdout.read().splitlines() if line.strip()]
    saved = last[-1] if last else saved
    left = glob.glob(str(tmp_path / ".run.h5.*.partial"))
    assert left, "the kill did not land during a write"
    print(f"killed during a write ({os.path.getsize(left[0])} bytes of the temporary file written); "
          f"last complete checkpoint: step {saved}")
    fluid = checkpoint.load(path).fluid  # the last good one, complete and checked
    assert fluid.lattice.steps in (saved, saved + 5)  # +5: renamed, killed before it said so
    reference = scenes.fluid_scene((48, 40, 40))
    reference.run(fluid.lattice.steps + 5)
    fluid.run(5)
    assert np.array_equal(reference.lattice.populations(True), fluid.lattice.populations(True))


def _size(path):
    try:
        return os.path.getsize(path)
    except OSError:  # renamed meanwhile
        return 0


@pytest.fixture(scope="module")
def saved_fluid(tmp_path_factory):
    path = tmp_path_factory.mktemp("checkpoint") / "fluid.h5"
    fluid = scenes.fluid_scene()
    fluid.run(20)
    fluid.save(path)
    return path


def test_truncated_corrupted_and_foreign_files_are_refused(saved_fluid, tmp_path):
    import h5py
    truncated = tmp_path / "truncated.h5"
    with open(saved_fluid, "rb") as f:
        data = f.read()
    truncated.write_bytes(data[: len(data) // 2])
    with pytest.raises(CheckpointError, match="truncated"):
        checkpoint.load(truncated)

    corrupted = tmp_path / "corrupted.h5"
    shutil.copy(saved_fluid, corrupted)
    with h5py.File(corrupted, "r") as f:
        offset = f["fluid/populations"].id.get_offset()
    with open(corrupted, "r+b") as f:
        f.seek(offset + 1000)
        byte = f.read(1)
        f.seek(offset + 1000)
        f.write(bytes([byte[0] ^ 0x10]))
    with pytest.raises(CheckpointError, match="corrupted: 'fluid/populations'"):
        checkpoint.load(corrupted)

    future = tmp_path / "future.h5"
    shutil.copy(saved_fluid, future)
    with h5py.File(future, "r+") as f:
        f.attrs["version"] = checkpoint.VERSION + 1
    with pytest.raises(CheckpointError, match=f"format version {checkpoint.VERSION + 1}.*version {checkpoint.VERSION}"):
        checkpoint.load(future)

    foreign = tmp_path / "foreign.h5"
    with h5py.File(foreign, "w") as f:
        f["x"] = np.zeros(3)
    with pytest.raises(CheckpointError, match="not a rockscour checkpoint"):
        checkpoint.load(foreign)
    with pytest.raises(CheckpointError, match="does not exist"):
        checkpoint.load(tmp_path / "nothing.h5")
    with pytest.raises(CheckpointError, match="holds no block system, but blocks= was given"):
        checkpoint.load(saved_fluid, blocks=scenes.pile())


def test_a_block_system_that_differs_from_the_saved_one_is_refused(tmp_path):
    path = tmp_path / "pile.h5"
    system = scenes.pile()
    system.step(10)
    system.save(path)
    with pytest.raises(CheckpointError, match="holds a block system: pass blocks="):
        checkpoint.load(path)
    fewer = scenes.pile()
    fewer.remove_blocks([7])
    with pytest.raises(CheckpointError, match="it holds 45 blocks, this system 44"):
        fewer.restore(path)
    from rockscour import blocks
    other = blocks.BlockSystem(damping=0.3)
    mat = other.add_material(normal_stiffness=1e9)
    blocks.box_walls(other, mat, (0, 0, 0), (0.5, 0.5, 1.0), 0.05)
    for k in range(40):
        blocks.add_block(other, blocks.box(0.05, 0.05, 0.05), mat,
                         offset=(0.1 + 0.01 * k, 0.2, 0.5))
    with pytest.raises(CheckpointError, match="shape 5 differs from the checkpoint"):
        other.restore(path)
    # refused restores change nothing: one refused early (block count), one late (shape 5's planes)
    for refused_system in (fewer, other):
        before = refused_system.state()
        with pytest.raises(CheckpointError):
            refused_system.restore(path)
        after = refused_system.state()
        assert before.keys() == after.keys() and all(np.array_equal(before[k], after[k]) for k in before)

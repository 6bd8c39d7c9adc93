"""rockscour.save / rockscour.load in YADE (issue 21): a coupled scene (blocks
sliding on blocks and walls, a sphere, water with LES and statistics, loads held
over DEM substeps) saved, loaded in a new YADE process and run on is bitwise the
run that never stopped, on 1 and 2 threads; wrong files are refused."""
import os

import pytest

from helpers_yade import needs_yade, run_yade

pytestmark = needs_yade

SCENE = open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "yade_checkpoint_scene.py")).read()


def scene(mode, steps, path, tmp_path, threads, erase=False):
    return run_yade(f"MODE = {mode!r}; STEPS = {steps}; PATH = {str(path)!r}; ERASE = {erase}\n" + SCENE, tmp_path,
                    threads=threads)


@pytest.mark.parametrize("threads, erase", [(1, False), (2, False), (1, True)])
def test_coupled_scene_saved_and_loaded_in_a_new_yade_is_bitwise_the_straight_run(tmp_path, threads, erase):
    path, steps = tmp_path / "scene.h5", 1000
    straight = scene("straight", steps, path, tmp_path, threads, erase)["final"]
    saved = scene("save", steps, path, tmp_path, threads, erase)
    resumed = scene("resume", steps, path, tmp_path, threads, erase)["final"]
    print(f"{threads} thread(s), a block erased: {erase}; at the save {saved['at_save']}; after {2 * steps} "
          f"steps {straight}")
    at_save = saved["at_save"]
    assert at_save["contacts"] > 0 and at_save["coupled"] == (6 if erase else 7)
    if not erase:
        assert at_save["sliding"] > 0
    assert straight == saved["final"] == resumed


def test_plain_yade_files_and_damaged_checkpoints_are_refused(tmp_path):
    r = run_yade(f"""
import rockscour
MODE = 'none'
""" + SCENE.split("if MODE ==")[0] + f"""
build()
O.run(20, True)
O.save('plain.yade')
report(plain=failure(lambda: rockscour.load('plain.yade')))
rockscour.checkpoint.save('fluid.h5', fluid=O.engines[2].fluid)
report(standalone=failure(lambda: rockscour.load('fluid.h5')))
rockscour.save('scene.h5')
report(elsewhere=failure(lambda: rockscour.checkpoint.load('scene.h5')))
import h5py
with h5py.File('scene.h5', 'r') as f:
    offset = f['yade/scene'].id.get_offset()
with open('scene.h5', 'r+b') as f:
    f.seek(offset + 100)
    byte = f.read(1)
    f.seek(offset + 100)
    f.write(bytes([byte[0] ^ 1]))
report(damaged=failure(lambda: rockscour.load('scene.h5')), bodies=len(O.bodies))
O.run(1, True)  # the scene in memory was not touched by the refused load
O.load('plain.yade')
report(stepped=failure(lambda: O.run(1, True)))
""", tmp_path)
    assert "is a file of YADE's O.save" in r["plain"] and "rockscour.save(path)" in r["plain"]
    assert "holds no YADE scene" in r["standalone"] and "rockscour.checkpoint.load" in r["standalone"]
    assert "holds a YADE scene" in r["elsewhere"] and "rockscour.load" in r["elsewhere"]
    assert "corrupted: 'yade/scene'" in r["damaged"] and r["bodies"] == 12
    assert "rockscour.save(path)" in r["stepped"] and "rockscour.load(path)" in r["stepped"]


ROCK_MASS = """
import hashlib
import numpy as np
from rockscour import rockmass as rm


def build():
    sets = [rm.JointSet(normal=(0.3, 0, 1), spacing=0.25, cohesion=1e4), rm.JointSet(normal=(1, 0.2, 0), spacing=0.3)]
    mass = rm.RockMass(rm.Region.box((0, 0, 0), (0.9, 0.6, 0.6)), sets)
    mat = BlockMat(normalStiffness=1e9, shearStiffness=1e9, label='rock')
    O.materials.append(mat)
    O.bodies.append(rockMass(mass, material=mat, fixed=((0, 0, 0.1), (0, 0, 1))))
    O.engines = [ForceResetter(), BlockEngine(label='blocks'), NewtonIntegrator(gravity=(0, 0, -9.81), damping=0.2)]
    O.dt = 0.5 * O.engines[1].criticalDt()


if MODE == 'resume':
    rockscour.load(PATH)
else:
    build()
    O.run(200, True)
    rockscour.save(PATH)
    report(bonded=int(np.count_nonzero(O.engines[1].contacts()['bonded'])))
O.run(200, True)
state = np.array([tuple(b.state.pos) + tuple(b.state.ori) + tuple(b.state.vel) for b in O.bodies])
report(final=hashlib.sha256(state.tobytes()).hexdigest(), contacts=O.engines[1].contactCount)
"""


def test_rock_mass_scene_resumes_bitwise_from_its_checkpoint(tmp_path):
    """Face tags (joint sets, bonds across fictitious faces) come back with the blocks. Compared
    with the saving run itself: YADE sets up a rock mass's Polyhedra bodies (centroid, principal
    axes) differently at round-off from run to run, so two runs of the script differ."""
    path = tmp_path / "rock.h5"
    saved = run_yade(f"import rockscour\nMODE = 'save'; PATH = {str(path)!r}\n" + ROCK_MASS, tmp_path)
    resumed = run_yade(f"import rockscour\nMODE = 'resume'; PATH = {str(path)!r}\n" + ROCK_MASS, tmp_path)
    print(f"rock mass: {saved['bonded']} bonded contacts at the save; after: {saved['contacts']} contacts")
    assert saved["bonded"] > 0
    assert saved["final"] == resumed["final"] and saved["contacts"] == resumed["contacts"]

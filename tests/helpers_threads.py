"""Run by the thread tests in a subprocess with a given OMP_NUM_THREADS:
builds a scene, runs it and prints one JSON line with the thread count Kokkos
uses and sha256 digests of the resulting state. `run(scene, threads)` is the
parent side.

usage: python helpers_threads.py walls|periodic|blocks|bed [steps]
"""
import hashlib
import json
import os
import subprocess
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                                "plugin"))

import numpy as np  # noqa: E402

from rockscour import _core, kokkos_info  # noqa: E402


def scene(name):
    nx, ny, nz = 20, 18, 16
    s = _core.FluidSettings()
    s.shape = [nx, ny, nz]
    s.tau = 0.6
    rng = np.random.default_rng(2024)
    u = 0.03 * rng.uniform(-1, 1, (3, nz, ny, nx))
    if name == "walls":
        # x periodic, free-slip y faces, no-slip bottom, moving lid; solid block,
        # gravity, MRT with WALE.
        s.collision = _core.CollisionModel.mrt
        s.les = True
        s.gravity = [2e-5, 0.0, -1e-5]
        s.set_face(2, _core.FaceRule(_core.FaceType.free_slip))
        s.set_face(3, _core.FaceRule(_core.FaceType.free_slip))
        s.set_face(4, _core.FaceRule(_core.FaceType.no_slip))
        s.set_face(5, _core.FaceRule(_core.FaceType.moving_wall, (0.04, 0.01, 0.0)))
        L = _core.FluidLattice(s)
        solid = np.zeros((nz, ny, nx), np.uint8)
        solid[3:8, 5:11, 7:12] = 1
        L.set_solid(solid)
    elif name == "periodic":
        s.collision = _core.CollisionModel.bgk
        L = _core.FluidLattice(s)
    else:
        raise SystemExit(f"unknown scene {name!r}")
    L.initialise(1 + 0.01 * rng.uniform(-1, 1, (nz, ny, nx)), u)
    return L


def run(scene_name, threads):
    """Run this file for `scene_name` on `threads` OpenMP threads; its JSON."""
    env = dict(os.environ)
    env.pop("ROCKSCOUR_THREADS", None)  # would override OMP_NUM_THREADS
    env["OMP_NUM_THREADS"] = str(threads)
    env["OMP_PROC_BIND"] = "false"
    done = subprocess.run([sys.executable, os.path.abspath(__file__), scene_name], env=env,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout.strip().splitlines()[-1])
    print(threads, "thread(s):", result)
    return result


def thrown_pile(**material):
    """40 random blocks thrown into a box (contacts, friction, rotation); ``material``:
    more keywords of add_material."""
    from rockscour import blocks
    rng = np.random.default_rng(11)
    system = blocks.BlockSystem(damping=0.3)
    mat = system.add_material(normal_stiffness=1e9, shear_stiffness=5e8, normal_damping=0.3, **material)
    blocks.box_walls(system, mat, (0, 0, 0), (0.5, 0.5, 1.0), 0.05)
    for k in range(40):
        p = rng.normal(size=(10, 3))
        corners = 0.04 * p / np.linalg.norm(p, axis=1)[:, None]
        centre = (0.08 + 0.11 * (k % 4), 0.08 + 0.11 * (k // 4 % 4), 0.06 + 0.1 * (k // 16))
        blocks.add_block(system, blocks.ConvexBlock.from_vertices(corners), mat, offset=centre,
                         velocity=rng.normal(size=3) * 0.3)
    system.time_step = 0.5 * system.critical_time_step
    return system


def blocks_run(steps):
    system = thrown_pile()
    initial = digest(system.positions)
    system.step(steps)
    state = np.hstack([system.positions, system.orientations, system.velocities, system.angular_velocities])
    return {"scene": "blocks", "steps": system.iteration, "concurrency": kokkos_info()["concurrency"],
            "initial_sha256": initial, "sha256": digest(state), "contacts": system.contact_count,
            "max_speed": float(np.linalg.norm(system.velocities, axis=1).max()),
            "finite": bool(np.isfinite(state).all())}


def bed_run(steps):
    """Moving blocks lying in the lower half of a periodic fluid (a bed): the
    threads' parts of the lines are cut by cost there, not into equal halves."""
    from rockscour.fluid import Fluid
    from rockscour.validation.coupling_cases import random_hexahedron
    rng = np.random.default_rng(7)
    shape = (24, 20, 32)
    fluid = Fluid(shape, dx=1.0, nu=0.1 / 3, rho=1.0, dt=1.0)
    coupling = fluid.couple()
    n = 12
    for _ in range(n):
        coupling.add_polyhedron(*random_hexahedron(rng, 5.0))
    x = rng.uniform(0, 1, (n, 3)) * np.array(shape) * (1, 1, 0.5)
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1)[:, None]
    v = rng.uniform(-0.01, 0.01, (n, 3))
    w = rng.uniform(-0.003, 0.003, (n, 3))
    loads = []
    for _ in range(steps):
        x = (x + v) % np.array(shape)
        coupling.set_states(x, q, v, w)
        coupling.advance(1)
        loads.append(np.hstack([coupling.forces, coupling.torques]))
    loads = np.array(loads)
    return {"scene": "bed", "steps": fluid.lattice.steps, "concurrency": kokkos_info()["concurrency"],
            "covered_cells": coupling.covered_cells, "sha256": digest(fluid.lattice.populations()),
            "loads_sha256": digest(loads), "loads": loads.tolist(),
            "finite": bool(np.isfinite(loads).all())}


def digest(a):
    return hashlib.sha256(np.ascontiguousarray(a).tobytes()).hexdigest()


def main():
    name = sys.argv[1]
    steps = int(sys.argv[2]) if len(sys.argv) > 2 else 50
    if name == "blocks":
        print(json.dumps(blocks_run(steps * 160)))
        return
    if name == "bed":
        print(json.dumps(bed_run(steps)))
        return
    L = scene(name)
    initial = digest(L.populations())
    L.step(steps)
    out = {
        "scene": name,
        "steps": L.steps,
        "concurrency": kokkos_info()["concurrency"],
        "execution_space": kokkos_info()["execution_space"],
        "variant": [L.variant.forcing, L.variant.les, L.variant.walls],
        "initial_sha256": initial,
        "sha256": digest(L.populations()),
        "velocity_sha256": digest(L.velocity()),
        "eddy_sha256": digest(L.eddy_viscosity()) if L.variant.les else None,
        "max_speed": float(np.sqrt((L.velocity() ** 2).sum(axis=0)).max()),
        "finite": bool(np.isfinite(L.populations()).all()),
    }
    print(json.dumps(out))


if __name__ == "__main__":
    main()

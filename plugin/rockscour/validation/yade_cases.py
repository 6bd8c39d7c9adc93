"""The same block scene driven by YADE (BlockEngine + NewtonIntegrator) and
by the core's standalone loop (BlockSystem.step), for cross-checks and
benchmarks. Importable inside YADE only.

A scene is a list of ``(ConvexBlock in world coordinates, fixed)`` plus one
material, gravity and Cundall damping; both drivers start from the same
state. Trajectories are sampled every ``every`` steps: centroids and the
rotation since the start (as quaternions), which do not depend on how each
side orients its body frame.
"""
import math

import numpy as np

from .. import blocks
from ..blocks import quaternion_product

G = 9.81


def _conjugate(q):
    return np.asarray(q) * np.array([1.0, -1.0, -1.0, -1.0])


def material_args(stiffness, friction_deg, density=2600.0, shear_ratio=1.0):
    """BlockSystem.add_material keywords; BlockMat takes the camelCase twins."""
    return {"density": density, "normal_stiffness": stiffness, "shear_stiffness": shear_ratio * stiffness,
            "friction_angle": math.radians(friction_deg)}


def _camel(args):
    return {"".join(w if i == 0 else w.title() for i, w in enumerate(k.split("_"))): v for k, v in args.items()}


def sliding_block_scene(theta_deg=30.0, size=1.0, stiffness=1e10):
    """Cube on a horizontal ground under gravity tilted by theta (the
    inclined-plane problem), starting at its static overlap."""
    theta = math.radians(theta_deg)
    gravity = (G * math.sin(theta), 0.0, -G * math.cos(theta))
    overlap = 2600.0 * size ** 3 * G * math.cos(theta) / (stiffness * size * size)
    ground = blocks.plane_slab((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), 40 * size, 2 * size)
    cube = blocks.box(size, size, size, centre=(0.0, 0.0, size / 2 - overlap))
    return [(ground, True), (cube, False)], gravity


def pile_scene(n=50, seed=1, size=0.1):
    """n boxes (edges 0.7..1.3 size, random orientations) on a lattice of
    columns above the floor of an open box, falling into it."""
    rng = np.random.RandomState(seed)
    side = int(math.ceil(math.sqrt(n / 2)))
    pitch = 1.9 * size
    lo, hi = np.array([0.0, 0.0, 0.0]), np.array([side * pitch, side * pitch, 10 * size])
    scene = [(slab, True) for slab in blocks.box_wall_slabs(lo, hi, size)]
    for k in range(n):
        i, j, layer = k % side, (k // side) % side, k // (side * side)
        extents = size * rng.uniform(0.7, 1.3, 3)
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        corners = np.array([[sx, sy, sz] for sx in (-0.5, 0.5) for sy in (-0.5, 0.5) for sz in (-0.5, 0.5)])
        centre = np.array([(i + 0.5) * pitch, (j + 0.5) * pitch, (1.2 + 1.9 * layer) * size])
        scene.append((blocks.ConvexBlock.from_vertices(blocks.rotate(q, corners * extents) + centre), False))
    return scene, (0.0, 0.0, -G)


def critical_dt(scene, material):
    system = blocks.BlockSystem()
    mat = system.add_material(**material)
    for shape, fixed in scene:
        blocks.add_block(system, shape, mat, fixed=fixed)
    return system.critical_time_step


def _samples(read, advance, steps, every):
    positions, turns = [], []
    p0, q0 = read()
    for done in range(0, steps + 1, every):
        if done:
            advance(every)
        p, q = read()
        positions.append(p)
        turns.append(quaternion_product(q, _conjugate(q0)))
    return np.array(positions), np.array(turns)


def run_standalone(scene, material, gravity, damping, dt, steps, every):
    """Trajectories of the moving blocks under BlockSystem.step."""
    system = blocks.BlockSystem(gravity=gravity, damping=damping)
    mat = system.add_material(**material)
    ids = [blocks.add_block(system, shape, mat, fixed=fixed) for shape, fixed in scene]
    moving = [i for i, (_, fixed) in zip(ids, scene) if not fixed]
    system.time_step = dt
    return _samples(lambda: (system.positions[moving], system.orientations[moving]), system.step, steps, every)


def build_yade(scene, material, gravity, damping, label="blocks"):
    """O.reset(), then the scene as YADE bodies with a BlockEngine; returns
    (engine, ids of the moving bodies)."""
    from yade.wrapper import ForceResetter, NewtonIntegrator, Omega

    from ..block_engine import BlockEngine
    from ..yade_blocks import BlockMat, block

    O = Omega()
    O.reset()
    mat = BlockMat(label="rock", **_camel(material))
    O.materials.append(mat)
    ids = [O.bodies.append(block(vertices=shape.vertices, material=mat, fixed=fixed)) for shape, fixed in scene]
    engine = BlockEngine(label=label)
    O.engines = [ForceResetter(), engine, NewtonIntegrator(gravity=gravity, damping=damping)]
    return engine, [i for i, (_, fixed) in zip(ids, scene) if not fixed]


def leapfrog_start(scene, material, gravity, dt):
    """Velocities and angular velocities at t = -dt/2 of blocks at rest at
    t = 0: YADE's state.vel is the leapfrog half-step velocity, the core's
    the velocity at the step (velocity Verlet), so the same motion from rest
    starts YADE at v = -a(0) dt/2, omega = -alpha(0) dt/2."""
    system = blocks.BlockSystem(gravity=gravity)
    mat = system.add_material(**material)
    ids = [blocks.add_block(system, shape, mat, fixed=fixed) for shape, fixed in scene]
    system.time_step = dt
    system.compute_contact_forces(0.0)  # the state as added, at rest
    moving = [i for i, (_, fixed) in zip(ids, scene) if not fixed]
    v = np.array([-0.5 * dt * system.forces[i] / system.mass(i) for i in moving])
    w = np.array([-0.5 * dt * np.linalg.solve(system.inertia(i), system.torques[i]) for i in moving])
    return v, w


def run_yade(scene, material, gravity, damping, dt, steps, every, start_as_standalone=True):
    """Trajectories of the moving blocks under YADE's NewtonIntegrator; with
    ``start_as_standalone`` the start is :func:`leapfrog_start`, the same
    motion as run_standalone's start from rest."""
    from yade.wrapper import Omega
    from yade.minieigenHP import Vector3

    O = Omega()
    _, moving = build_yade(scene, material, gravity, damping)
    O.dt = dt
    if start_as_standalone:
        for i, v, w in zip(moving, *leapfrog_start(scene, material, gravity, dt)):
            O.bodies[i].state.vel, O.bodies[i].state.angVel = Vector3(*v), Vector3(*w)

    def read():
        states = [O.bodies[i].state for i in moving]
        return (np.array([s.pos.__getinitargs__() for s in states]),
                np.array([s.ori.__getinitargs__() for s in states]))

    return _samples(read, lambda k: O.run(k, True), steps, every)


def rotation_angles(turns_a, turns_b):
    """Angle [rad] between corresponding rotations of two trajectories."""
    relative = quaternion_product(_conjugate(turns_a), turns_b)
    return 2 * np.arccos(np.clip(np.abs(relative[..., 0]), 0.0, 1.0))

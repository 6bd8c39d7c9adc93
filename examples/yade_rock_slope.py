# Rock slope failure in an ordinary YADE script (the seed's example 6.1):
#
#     yade -n -j2 -x examples/yade_rock_slope.py [OUT] [--small]
#
# A rock slope 20 m high with a 65 degree face (dipping east, +x) above a
# 5 m toe platform is cut into blocks by three joint sets:
#   J1  dip 40, dip direction 090, spacing 2.0 m x SCALE, friction 28 deg -
#       daylighting: it dips out of the face, flatter than it;
#   J2  dip 50, dip direction 270, spacing 2.5 m x SCALE, friction 35 deg;
#   J3  dip 90, dip direction 000, spacing 3.0 m x SCALE, friction 35 deg;
# the seams between the convex pieces of the region (the slope above the
# toe's level, the rock under it, the platform) are fictitious faces, bonded
# with the intact rock's strength. Blocks below the
# basal plane z = 5 m (the toe's level) and at the back (x < 2 m) are fixed;
# fixed walls at y = 0 and y = WIDTH stand for the rock on either side
# (a slice of a long slope). Blocks resting on
# J1 faces that daylight slide (tan 28 / tan 40 = 0.63 < 1), and those above
# them follow or topple.
#
# Writes to OUT (default yade_rock_slope_output): blocks.pvd (a ParaView
# series: displacement and velocity per block), slope.png (released volume
# and run-out against time), moved.txt (the blocks that moved, their
# displacement) and summary.json. --small (the test's) runs a 4 m wide slice
# of about 200 blocks; the full run (1 144 blocks, 2.5 s) took 4 minutes on
# 2 cores (yade -j2, AMD EPYC).
import json
import math
import os
import sys
import time

import numpy as np

from rockscour import *
from rockscour import _core
from rockscour import rockmass as rm
from rockscour.vtk_blocks import PolyhedraSeries

args = [a for a in sys.argv[1:] if not a.startswith("--")]
SMALL = "--small" in sys.argv
OUT = args[0] if args else "yade_rock_slope_output"
os.makedirs(OUT, exist_ok=True)

HEIGHT, FACE_DIP, TOE_X, TOE_Z = 20.0, 65.0, 20.0, 1.5  # [m], [deg], [m], [m]
WIDTH = 4.0 if SMALL else 10.0                          # along y (strike of the face) [m]
SCALE = 1.0 if SMALL else 0.45                          # joint spacings x SCALE
MIN_RADIUS = (0.1 if SMALL else 0.2) * SCALE            # SparkRocks' minRadius [m]
MAX_ASPECT_RATIO = 12                                   # SparkRocks' maxAspectRatio
BASE_Z, BACK_X = TOE_Z, 2.0                             # blocks below / behind are fixed [m]
END_TIME = 1.0 if SMALL else 2.5                        # [s]
MOVED = 0.1                                             # a block moved: displaced more than this [m]
FRAMES = 10 if SMALL else 40                            # ParaView frames

# ----------------------------------------------------------------- the rock mass
face = rm.normal_from_orientation(dip=FACE_DIP, dip_direction=90)  # out of the slope, upwards
toe = np.array([TOE_X, 0.0, TOE_Z])
sides = [[0, 1, 0], [0, -1, 0]]
# Three convex pieces: the slope above the toe's level, the rock under it,
# and the toe platform in front; their seams are fictitious faces. No block
# straddles the basal plane z = TOE_Z, so the fixed ones end there.
slope = rm.Region([(np.array([face, [0, 0, 1], [0, 0, -1], [-1, 0, 0]] + sides),
                    [face @ toe, TOE_Z + HEIGHT, -TOE_Z, 0.0, WIDTH, 0.0])])
under = rm.Region([(np.array([face, [0, 0, 1], [0, 0, -1], [-1, 0, 0]] + sides),
                    [face @ toe, TOE_Z, 0.0, 0.0, WIDTH, 0.0])])
platform = rm.Region([(np.array([-face, [0, 0, 1], [0, 0, -1], [1, 0, 0]] + sides),
                       [-(face @ toe), TOE_Z, 0.0, TOE_X + 12.0, WIDTH, 0.0])])
sets = [rm.JointSet(dip=40, dip_direction=90, spacing=2.0 * SCALE, friction_angle=math.radians(28), name="J1"),
        rm.JointSet(dip=50, dip_direction=270, spacing=2.5 * SCALE, friction_angle=math.radians(35), name="J2"),
        rm.JointSet(dip=90, dip_direction=0, spacing=3.0 * SCALE, friction_angle=math.radians(35), name="J3")]
t0 = time.perf_counter()
mass = rm.RockMass(rm.Region.union(slope, under, platform), sets, min_radius=MIN_RADIUS, max_aspect_ratio=MAX_ASPECT_RATIO,
                   intact=rm.IntactRock(friction_angle=math.radians(45), cohesion=2e6, tensile_strength=1e6))
print(f"rock mass: {len(mass)} blocks ({mass.volumes.sum():.1f} m^3) in {time.perf_counter() - t0:.3f} s, "
      f"{mass.blocks.rejected_cuts} cuts left out (min_radius, max_aspect_ratio)")
mass.write_vtk(os.path.join(OUT, "rock_mass.vtu"))

# Soft joints (0.1 GPa/m, as with clay infill) keep the time step of the
# smallest blocks large enough for a run of minutes; the kinematics does not
# depend on the stiffness.
rock = BlockMat(label="rock", density=2650, normalStiffness=1e8, shearStiffness=5e7,
                frictionAngle=math.radians(35), normalDamping=0.3)
O.materials.append(rock)
fixed = lambda c: c[2] < BASE_Z or c[0] < BACK_X  # noqa: E731
ids = O.bodies.append(rockMass(mass, material="rock", fixed=fixed))
for y, n in ((0.0, (0, 1, 0)), (WIDTH, (0, -1, 0))):
    O.bodies.append(planeWall((TOE_X, y, TOE_Z + HEIGHT / 2), n, extent=3 * HEIGHT, thickness=1.0, material="rock"))
free = [i for i in ids if O.bodies[i].dynamic]
print(f"{len(free)} free blocks, {len(ids) - len(free)} fixed")

O.engines = [
    ForceResetter(),
    BlockEngine(label="blocks"),
    NewtonIntegrator(gravity=(0, 0, -9.81), damping=0.1),
]
O.dt = 0.5 * blocks.criticalDt()
print(f"critical time step {blocks.criticalDt():.3g} s, O.dt = {O.dt:.3g} s")

# ----------------------------------------------------------------- kinematics
def removable_blocks(mass, fixed, walls=(), tolerance=1e-9):
    """Blocks removable by translation under gravity, as a group (block
    theory, Goodman & Shi 1985, without friction): a block can move if some
    downward direction d leaves every neighbour that stays in place, i.e.
    n . d <= 0 for the outward normal n of each face it shares with one.
    Starting from every free block, blocks with no such direction are taken
    as staying until nothing changes. ``walls``: outward normals of region
    faces against a fixed wall. Whether a direction exists is a linear
    programme: the lowest d_z over n . d <= 0, |d_i| <= 1 (scipy's HiGHS)."""
    from scipy.optimize import linprog
    blocks = [mass.block(i) for i in range(len(mass))]
    owners = {}
    for i in range(len(mass)):
        for f, plane in enumerate(mass.face_planes(i)):
            if plane >= 0:
                owners.setdefault(plane, []).append((i, f))
    size = np.cbrt(mass.volumes.sum())
    faces_to = {i: {} for i in range(len(mass))}  # i -> neighbour -> outward normals of i on the shared faces
    for faces in owners.values():
        for a, (i, f) in enumerate(faces):
            for j, g in faces[a + 1:]:
                ni, nj = np.asarray(blocks[i].normals[f]), np.asarray(blocks[j].normals[g])
                if i == j or ni @ nj > -1 + 1e-9:
                    continue  # the same side of the plane
                if abs(_core.block_overlap(blocks[i], blocks[j])["clearance"]) > tolerance * size:
                    continue  # on one plane, but apart
                faces_to[i].setdefault(j, []).append(ni)
                faces_to[j].setdefault(i, []).append(nj)

    def can_descend(normals):
        if not normals:
            return True
        lp = linprog([0, 0, 1], A_ub=np.array(normals), b_ub=np.zeros(len(normals)), bounds=[(-1, 1)] * 3,
                     method="highs")
        return lp.status == 0 and lp.fun < -1e-6

    walled = {i: [np.asarray(n) for n, kind in zip(blocks[i].normals, mass.face_kinds(i))
                  if kind == rm.FACE_REGION and any(np.asarray(n) @ w > 1 - 1e-9 for w in walls)]
              for i in range(len(mass))}
    moving = {i for i in range(len(mass)) if not fixed[i]}
    changed = True
    while changed:
        stuck = set()
        for i in moving:
            normals = [n for j, ns in faces_to[i].items() if j not in moving for n in ns] + walled[i]
            if not can_descend(normals):
                stuck.add(i)
        changed = bool(stuck)
        moving -= stuck
    return moving, {i: set(n) for i, n in faces_to.items()}


fixed_mask = mass.fixed_mask(fixed)
removable, neighbours = removable_blocks(mass, fixed_mask, walls=[(0, 1, 0), (0, -1, 0)])
print(f"{len(removable)} of {int((~fixed_mask).sum())} free blocks are removable by translation under gravity "
      f"(block theory)")

# ----------------------------------------------------------------- records
start = {i: np.array(O.bodies[i].state.pos) for i in ids}
volume = dict(zip(ids, mass.volumes))
faces, local = {}, {}
for i in ids:
    b = O.bodies[i]
    local[i] = np.array([v.__getinitargs__() for v in b.shape.v])
    faces[i] = _core.ConvexBlock.from_vertices(local[i]).faces
series = PolyhedraSeries(OUT, "blocks")
history = {"t": [], "released_volume": [], "run_out": [], "moved_blocks": []}


def world_corners(i):
    s = O.bodies[i].state
    q = np.array(s.ori.__getinitargs__())
    from rockscour.blocks import rotate
    return rotate(q, local[i]) + np.array(s.pos)


def record(frame):
    displacement = np.array([np.array(O.bodies[i].state.pos) - start[i] for i in ids])
    velocity = np.array([np.array(O.bodies[i].state.vel) for i in ids])
    moved = np.linalg.norm(displacement, axis=1) > MOVED
    x = np.array([O.bodies[i].state.pos[0] for i in ids])
    history["t"].append(O.time)
    history["released_volume"].append(float(sum(volume[i] for i, m in zip(ids, moved) if m)))
    # run-out: how far past the toe the farthest block released from the slope has come
    front = [xi for xi, m, i in zip(x, moved, ids) if m and start[i][0] < TOE_X]
    history["run_out"].append(float(max(0.0, max(front) - TOE_X)) if front else 0.0)
    history["moved_blocks"].append(int(moved.sum()))
    if frame:
        series.write(O.time, [world_corners(i) for i in ids], [faces[i] for i in ids],
                     {"block_id": np.array(ids, dtype=float), "displacement": displacement, "velocity": velocity,
                      "fixed": np.array([not O.bodies[i].dynamic for i in ids], dtype=float)})
    return displacement


record(True)
steps = int(END_TIME / O.dt)
chunk = max(1, steps // FRAMES)
t0 = time.perf_counter()
while O.iter < steps:
    O.run(min(chunk, steps - O.iter), True)
    record(True)
wall = time.perf_counter() - t0
displacement = record(False)
print(f"{O.iter} steps ({O.time:.2f} s simulated) in {wall:.1f} s: {O.iter / wall:.0f} steps/s")

# ----------------------------------------------------------------- results
distance = np.linalg.norm(displacement, axis=1)
moved = [(i, d) for i, d in zip(ids, distance) if d > MOVED]
with open(os.path.join(OUT, "moved.txt"), "w") as f:
    f.write("# body displacement_m\n")
    for i, d in sorted(moved, key=lambda m: -m[1]):
        f.write(f"{i} {d:.4f}\n")
print(f"{len(moved)} of {len(free)} free blocks moved more than {MOVED} m "
      f"({history['released_volume'][-1]:.1f} m^3 released, run-out {history['run_out'][-1]:.2f} m past the toe):")
print("  bodies " + " ".join(str(i) for i, _ in sorted(moved)))
removable_ids = sorted(ids[k] for k in removable)
moved_ids = {i for i, _ in moved}
# Blocks that are not removable by translation can still be dragged or pushed
# by released ones (or turn): the moved ones should all hang together with a
# removable block through moved neighbours.
row = {i: k for k, i in enumerate(ids)}
reached, front = set(removable_ids) & moved_ids, list(set(removable_ids) & moved_ids)
while front:
    k = row[front.pop()]
    for j in neighbours[k]:
        if ids[j] in moved_ids and ids[j] not in reached:
            reached.add(ids[j])
            front.append(ids[j])
print(f"removable blocks that moved: {len(moved_ids & set(removable_ids))} of {len(removable_ids)}; "
      f"other free blocks that moved: {len(moved_ids - set(removable_ids))} of {len(free) - len(removable_ids)}, "
      f"{len(moved_ids - reached)} of all moved not connected to a removable block through moved ones")
summary = {"blocks": len(ids), "free": len(free), "moved": [int(i) for i, _ in moved],
           "removable": [int(i) for i in removable_ids], "moved_unconnected": sorted(int(i) for i in moved_ids - reached),
           "released_volume_m3": history["released_volume"][-1], "run_out_m": history["run_out"][-1],
           "steps": O.iter, "dt_s": O.dt, "wall_s": wall, "history": history,
           "displacement": {int(i): float(d) for i, d in zip(ids, distance)}}
with open(os.path.join(OUT, "summary.json"), "w") as f:
    json.dump(summary, f)

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
a.plot(history["t"], history["released_volume"])
a.set_xlabel("time [s]")
a.set_ylabel(f"released volume [m$^3$] (blocks moved > {MOVED} m)")
b.plot(history["t"], history["run_out"])
b.set_xlabel("time [s]")
b.set_ylabel("run-out past the toe [m]")
fig.suptitle(f"rock slope: {len(ids)} blocks, 3 joint sets (J1 daylighting)")
fig.tight_layout()
fig.savefig(os.path.join(OUT, "slope.png"), dpi=100)
print(f"wrote {series.pvd}, {os.path.join(OUT, 'slope.png')}")

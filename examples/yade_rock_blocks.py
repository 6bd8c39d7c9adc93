# Rock blocks in an ordinary YADE script:  yade -n -x examples/yade_rock_blocks.py
#
# 40 random convex rock blocks (convex hulls of points on ellipsoids) fall
# into an open box and settle. BlockEngine gives them their contacts (CGRID,
# linear-programming contact, Hart joint law); YADE's NewtonIntegrator moves
# them with its gravity and damping; yade.plot records through a PyRunner;
# YADE's VTKExporter writes the blocks for ParaView.
#
# Check printed at the end: at rest, the walls carry the blocks' weight
# (sum of the vertical contact forces on the walls / total weight = 1).
# "At rest" is measured, not assumed: the run goes on until the kinetic energy
# is below REST_ENERGY (with a cap of MAX_TIME), then the wall load is averaged
# over AVERAGE_TIME. A snapshot of a pile still settling depends on round-off,
# which differs between CPUs; a pile at rest does not.
import math
import os
import sys

import numpy as np
from yade import export, plot

from rockscour import *

OUT = sys.argv[1] if len(sys.argv) > 1 else "yade_rock_blocks_output"
os.makedirs(OUT, exist_ok=True)

rock = BlockMat(label="granite", density=2700, normalStiffness=2e9, shearStiffness=1e9,
                frictionAngle=math.radians(35), normalDamping=0.2)
O.materials.append(rock)

walls = O.bodies.append(boxWalls((0, 0, 0), (0.6, 0.6, 1.0), thickness=0.1, material="granite"))
rng = np.random.RandomState(7)
for k in range(40):
    points = rng.normal(size=(12, 3))
    points /= np.linalg.norm(points, axis=1)[:, None]       # on a sphere: all are corners
    points *= rng.uniform(0.03, 0.06, 3)                    # an ellipsoid, 6..12 cm across
    centre = (0.1 + 0.2 * (k % 3), 0.1 + 0.2 * (k // 3 % 3), 0.1 + 0.15 * (k // 9))
    O.bodies.append(block(vertices=points + centre, material="granite"))

O.engines = [
    ForceResetter(),
    BlockEngine(label="blocks"),
    NewtonIntegrator(gravity=(0, 0, -9.81), damping=0.4, label="newton"),
    PyRunner(iterPeriod=200, command="plot.addData(t=O.time, Ek=utils.kineticEnergy(), contacts=blocks.contactCount)"),
    PyRunner(iterPeriod=2000, command="vtk.exportPolyhedra(what={'id': 'b.id'})", initRun=True),
]
vtk = export.VTKExporter(os.path.join(OUT, "blocks"))
O.dt = 0.5 * blocks.criticalDt()
print(f"critical time step {blocks.criticalDt():.3g} s, O.dt = {O.dt:.3g} s")

REST_ENERGY = 1e-4   # [J] at rest below this: 1e-5 of the kinetic energy at impact (about 10 J)
MAX_TIME = 5.0       # [s] cap: a pile that never settles is reported, not waited for
CHECK_TIME = 0.1     # [s] how often the kinetic energy is checked
AVERAGE_TIME = 0.05  # [s] the wall load is averaged over this, sampled every step

O.run(int(1.0 / O.dt), True)  # the fall and first impacts
while utils.kineticEnergy() > REST_ENERGY and O.time < MAX_TIME:
    O.run(int(CHECK_TIME / O.dt), True)
at_rest = utils.kineticEnergy() <= REST_ENERGY
print(f"{'at rest' if at_rest else 'NOT at rest'} after {O.time:.2f} s ({O.iter} steps): kinetic energy "
      f"{utils.kineticEnergy():.3g} J (threshold {REST_ENERGY:g} J, cap {MAX_TIME:g} s), "
      f"{blocks.contactCount} contacts")

weight = sum(O.bodies[i].state.mass for i in blocks.blockIds if O.bodies[i].dynamic) * 9.81
load = []                                                  # O.forces holds the force on each wall
O.engines = O.engines + [PyRunner(iterPeriod=1, command="load.append(-sum(O.forces.f(w)[2] for w in walls))")]
O.run(int(AVERAGE_TIME / O.dt), True)
carried = float(np.mean(load))
print(f"walls carry {carried:.2f} N of the blocks' weight {weight:.2f} N (mean over {AVERAGE_TIME:g} s, "
      f"{len(load)} steps; spread {np.ptp(load) / weight:.2g} of the weight): ratio {carried / weight:.4f}")
print(f"ParaView files of the blocks: {OUT}/blocks*.vtk")

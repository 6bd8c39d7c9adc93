# A coupled YADE scene for tests/test_checkpoint_yade.py (run by yade -n -x with
# MODE, STEPS, PATH, ERASE defined before this text; ERASE: a block is erased
# half-way, so the BlockSystem keeps a shape no body has): blocks and a sphere fall into
# water in a walled box and slide on each other; the FluidEngine couples them
# (buoyancy, held loads over DEM substeps), statistics run on the fluid.
import hashlib
import numpy as np
import rockscour


def build():
    mat = BlockMat(density=2600.0, normalStiffness=2e7, shearStiffness=1e7, frictionAngle=0.4, label='rock')
    O.materials.append(mat)
    O.bodies.append(boxWalls((0, 0, 0), (0.08, 0.08, 0.1), 0.01, material=mat))
    rng = np.random.default_rng(5)
    for k in range(6):
        p = rng.normal(size=(10, 3))
        corners = 0.012 * p / np.linalg.norm(p, axis=1)[:, None]
        centre = np.array([0.02 + 0.019 * (k % 3), 0.03 + 0.019 * (k // 3), 0.0125 + 0.013 * k])
        O.bodies.append(block(vertices=corners + centre, material=mat))
    O.bodies.append(utils.sphere((0.06, 0.06, 0.07), 0.008, material=O.materials.append(FrictMat(density=2000.0))))
    blocks = BlockEngine(label='blocks')
    water = FluidEngine(label='water', shape=(16, 16, 20), dx=5e-3, nu=5e-4, rho=1000.0, fluidDt=5e-4,
                        buoyancy=True, les=True, boundaries={f: 'no_slip' for f in rockscour.FACES})
    O.engines = [ForceResetter(), blocks, water, NewtonIntegrator(gravity=(0, 0, -9.81), damping=0.1)]
    O.dt = water.couplingDt()
    water.fluid.statistics(every=2, vtk=False)


def digest(a):
    return hashlib.sha256(np.ascontiguousarray(a, dtype=float).tobytes()).hexdigest()


def state():
    bodies = np.array([tuple(b.state.pos) + tuple(b.state.ori) + tuple(b.state.vel) + tuple(b.state.angVel)
                       for b in O.bodies])
    water, blocks = O.engines[2], O.engines[1]
    loads = [v for i in water.coupledIds for part in water.hydrodynamicLoad(i) for v in part]
    c = blocks.contacts()
    return {"iter": O.iter, "time": O.time, "bodies": digest(bodies), "loads": digest(loads),
            "fluid": digest(water.fluid.lattice.populations(True)),
            "statistics": digest(water.fluid.samplers[0].core.squares()), "contacts": int(blocks.contactCount),
            "sliding": int(np.count_nonzero(c.get("sliding", []))), "coupled": len(water.coupledIds)}


if MODE == "resume":
    rockscour.load(PATH)
else:
    build()
    O.run(STEPS // 2, True)
    if ERASE:
        O.bodies.erase(7)  # a block (walls 0-4, blocks 5-10, the sphere 11)
    O.run(STEPS - STEPS // 2, True)
    if MODE == "save":
        report(at_save=state())
        rockscour.save(PATH)
O.run(STEPS, True)
report(final=state())

"""Run by tests/test_checkpoint.py in subprocesses (each a new process, with
its own OMP_NUM_THREADS): builds a scene, runs it, saves or resumes a
checkpoint and prints one JSON line with sha256 digests of the state.

usage: python helpers_checkpoint.py fluid|blocks save|resume|straight STEPS PATH
       python helpers_checkpoint.py writer PATH      (saves every 5 steps until killed)
"""
import json
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "plugin"))

import numpy as np  # noqa: E402

from helpers_threads import digest, thrown_pile  # noqa: E402
from rockscour import Fluid, Inlet, Rectangle, checkpoint, kokkos_info  # noqa: E402


def fluid_scene(shape=(20, 8, 14)):
    """Walls, a solid obstacle, a ramped, fluctuating patch inlet with a function
    profile, a pressure outlet, a zero-gradient outflow, gravity, MRT with WALE,
    running statistics and a probe: every kind of state a fluid step carries."""
    nx, ny, nz = shape
    jet = Inlet((0, 0, -0.03), patch=Rectangle((5, 0), (13, ny)), ramp_time=40, turbulence=0.1,
                correlation_time=5, seed=3, profile=lambda a, b: 1 + 0.2 * np.sin(a / 3))
    fluid = Fluid(shape, 1.0, nu=0.02, dt=1.0, rho=1.0, les=True, gravity=(0, 0, -1e-5),
                  boundaries={"z-": "no_slip", "z+": jet, "x-": ("pressure_outlet", 0.0), "x+": "outflow"})
    solid = np.zeros((nz, ny, nx), bool)
    solid[2:5, 2:5, 7:11] = True
    fluid.set_solid(solid)
    fluid.statistics(every=3)
    fluid.probe([(3.0, 2.0, 5.0), (9.5, 3.0, 8.0)], every=2)
    return fluid


def fluid_digests(fluid):
    stats, probe = fluid.samplers
    return {"steps": int(fluid.lattice.steps), "populations": digest(fluid.lattice.populations(True)),
            "les_velocity": digest(fluid.lattice.les_velocity()),
            "statistics": digest(np.stack([stats.core.mean(), stats.core.squares()])),
            "probe": digest(probe.core.records)}


def pile():
    """40 random blocks thrown into a box (helpers_threads' pile), friction 20 degrees: they slide."""
    return thrown_pile(friction_angle=0.35)


def pile_digests(system):
    state = np.hstack([system.positions, system.orientations, system.velocities, system.angular_velocities])
    contacts = system.contacts()
    return {"steps": int(system.iteration), "state": digest(state), "forces": digest(np.hstack([system.forces,
                                                                                             system.torques])),
            "contacts": int(system.contact_count), "sliding": int(np.count_nonzero(contacts["sliding"]))}


def main():
    what = sys.argv[1]
    if what == "writer":  # the SIGKILL test's victim
        path = sys.argv[2]
        fluid = fluid_scene((48, 40, 40))
        while True:
            fluid.run(5)
            checkpoint.save(path, fluid=fluid)
            print(json.dumps({"saved": int(fluid.lattice.steps)}), flush=True)
    mode, steps, path = sys.argv[2], int(sys.argv[3]), sys.argv[4]
    out = {"concurrency": kokkos_info()["concurrency"]}
    if what == "fluid":
        if mode == "resume":
            fluid = Fluid.load(path)
        else:
            fluid = fluid_scene()
            fluid.run(steps)
            if mode == "save":
                fluid.save(path)
        fluid.run(steps)
        out.update(fluid_digests(fluid))
    else:
        system = pile()
        if mode == "resume":
            system.restore(path)
        else:
            system.step(steps)
            if mode == "save":
                out["sliding_at_save"] = int(np.count_nonzero(system.contacts()["sliding"]))
                system.save(path)
        system.step(steps)
        out.update(pile_digests(system))
    print(json.dumps(out))


if __name__ == "__main__":
    main()

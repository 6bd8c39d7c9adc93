"""The bodies a FluidEngine couples to its fluid, inside YADE (importable
inside YADE only).

Coupled are the blocks of every engine in O.engines that provides bodies
(BlockEngine: their states are the ones it imposed on its BlockSystem
earlier in the same step, so no second read from YADE) and YADE's spheres.
At each fluid exchange their states set the solid coverage and motion of
the fluid cells (:class:`rockscour._core.HydrodynamicCoupling`, reading them
through accessors), and the fluid's force and torque come back about the
centres of mass; the owner's YadeBodies turn them into loads about YADE's
body origins, held and added to ``O.forces`` at every YADE step until the
next exchange (ForceResetter clears them each step).
"""
import math

import numpy as np
import yade.wrapper as _yw

from . import _core
from .yade_engine import bodyGroups, sameObject

O = _yw.Omega()

_NO_OFFSET, _NO_TURN = np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0])


class CoupledBodies:
    """Who is coupled, their hydrodynamic loads, and the exchange with the fluid."""

    def __init__(self, fluid, subsamples, mask):
        self._fluid, self._subsamples, self._mask = fluid, subsamples, mask
        self._coupling = None
        self._key = None
        self._ids = []            # body ids in the coupling's order
        self._spheres = []        # (id, body) of the coupled spheres
        self._sphereFrames = _core.YadeBodies()  # their States (see _framesOfSpheres)
        self._scanned = -1        # len(O.bodies) at the last sphere scan
        self._loads = {}          # body id -> (force, torque about the body origin), held between exchanges
        self._hydrostatic = {}    # body id -> the superposed hydrostatic part of that force [N]

    @property
    def ids(self):
        return list(self._ids)

    def load(self, body):
        """Held (force [N], torque about the body origin [N m]) of a coupled body, or None."""
        return self._loads.get(body)

    def hydrostaticForce(self, body):
        """The part of load(body)'s force from the superposed hydrostatic pressure [N], or None."""
        return self._hydrostatic.get(body)

    # -- membership ----------------------------------------------------------
    def _blockRows(self):
        """(group, rows, ids) of the blocks to couple, per engine that provides bodies."""
        lower = np.asarray(self._fluid.origin)
        upper = lower + np.asarray(self._fluid.shape) * self._fluid.units.dx
        closed = np.array([self._fluid.settings.face(2 * a).type.name != "periodic" for a in range(3)])
        out = []
        for group in bodyGroups(O.engines):
            system, ids = group.system, group.ids
            positions = system.positions
            rows = []
            for row, i in enumerate(ids):
                if self._mask and not (O.bodies[i].mask & self._mask):
                    continue
                outside = np.any(closed & ((positions[row] < lower) | (positions[row] > upper)))
                if outside and system.is_fixed(row):
                    continue  # a wall around the grid: the grid's faces are the fluid's walls there
                rows.append(row)
            if rows:
                out.append((group, rows, [ids[r] for r in rows]))
        return out

    def _scanSpheres(self):
        bodies = O.bodies
        if len(bodies) == self._scanned and all(sameObject(bodies[i], b) for i, b in self._spheres):
            return
        self._spheres = [(b.id, b) for b in bodies if b is not None and isinstance(b.shape, _yw.Sphere)
                         and not (self._mask and not (b.mask & self._mask))]
        self._scanned = len(bodies)

    def _rebuild(self, blocks):
        c = self._fluid.couple(self._subsamples)
        for group, rows, _ in blocks:
            for row in rows:
                normals, offsets = group.system.body_planes(row)
                c.add_polyhedron(normals, offsets)
        for _, b in self._spheres:
            c.add_sphere(b.shape.radius)
        self._sphereFrames = self._framesOfSpheres()
        self._ids = [i for _, _, ids in blocks for i in ids] + [i for i, _ in self._spheres]
        c.set_naming(self._ids, "engine")  # refusals name YADE's body ids and the engine's attributes
        self._coupling = c

    # -- one exchange ----------------------------------------------------------
    def exchange(self, advance, steps, buoyancy):
        """Give the fluid the bodies' states, advance it ``steps`` lattice steps through
        ``advance(run, steps)`` (run(n) steps the coupled fluid), and hold the loads."""
        blocks = self._blockRows()
        self._scanSpheres()
        key = (tuple((id(g.system), tuple(i)) for g, _, i in blocks), tuple(i for i, _ in self._spheres))
        if key != self._key:
            self._rebuild(blocks)
            self._key = key
        if not self._ids:
            self._loads, self._hydrostatic = {}, {}
            advance(self._fluid.run, steps)
            return
        if not self._sphereFrames.holds([b.state for _, b in self._spheres]):
            self._sphereFrames = self._framesOfSpheres()  # a State replaced: read the new one
        self._sphereFrames.read()
        parts = [_core.BlockSystemBodies(group.system, rows) for group, rows, _ in blocks] + [self._sphereFrames]
        self._coupling.set_body_states(parts)
        # Loads are the mean over the steps; output may split them into chunks.
        n = len(self._ids)
        total = {"force": np.zeros((n, 3)), "torque": np.zeros((n, 3)), "steps": 0}

        def run(steps):
            self._coupling.advance(steps)
            total["force"] += steps * self._coupling.forces
            total["torque"] += steps * self._coupling.torques
            total["steps"] += steps

        advance(run, steps)
        force = total["force"] / max(total["steps"], 1)
        torque = total["torque"] / max(total["steps"], 1)
        if buoyancy is not None:
            force = force - self._fluid.units.rho * self._volumes(blocks)[:, None] * np.asarray(buoyancy)[None, :]
        torque = self._aboutOrigins(blocks, force, torque)
        self._loads = {i: (tuple(f), tuple(t)) for i, f, t in zip(self._ids, force.tolist(), torque.tolist())}
        # (the covered volumes are held through the exchange: the last advance's part is every step's)
        self._hydrostatic = {i: tuple(f) for i, f in zip(self._ids, self._coupling.hydrostatic_forces.tolist())}

    def _framesOfSpheres(self):
        """The spheres' States: centre = origin, orientation not used (a spinning sphere covers the same cells)."""
        frames = _core.YadeBodies()
        for _, b in self._spheres:
            frames.append(b.state, _NO_OFFSET, _NO_TURN, oriented=False)
        return frames

    def _aboutOrigins(self, blocks, force, torque):
        """Torques about the centres of mass made torques about YADE's body origins, by each owner's frames."""
        out, start = [], 0
        owners = [(group.frames, rows) for group, rows, _ in blocks]
        owners.append((self._sphereFrames, list(range(len(self._spheres)))))
        for frames, rows in owners:
            end = start + len(rows)
            if rows:
                out.append(frames.torques_about_origins(rows, force[start:end], torque[start:end]))
            start = end
        return np.vstack(out)

    def _volumes(self, blocks):
        """Volume of each coupled body [m^3], in the coupling's order."""
        volumes = [group.system.mass(r) / O.bodies[i].mat.density
                   for group, rows, ids in blocks for r, i in zip(rows, ids)]
        volumes += [4.0 / 3.0 * math.pi * b.shape.radius ** 3 for _, b in self._spheres]
        return np.array(volumes)

    # -- every YADE step ---------------------------------------------------------
    def applyLoads(self):
        """Add the held loads to O.forces (ForceResetter cleared them)."""
        if not self._loads:
            return
        bodies, addF, addT = O.bodies, O.forces.addF, O.forces.addT
        for i, (f, t) in self._loads.items():
            if i < len(bodies) and bodies[i] is not None:
                addF(i, f)
                addT(i, t)


__all__ = ["CoupledBodies"]

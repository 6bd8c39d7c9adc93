"""BlockEngine: contacts of polyhedral rock blocks in YADE's scene loop
(importable inside YADE only).

Each run: find the block bodies (new and erased ones included), read their
pose and velocity, impose them on the compiled BlockSystem, compute the
joint forces there (CGRID pairs, LP contact, Hart law) and add forces and
torques to O.forces. NewtonIntegrator then moves the bodies with its own
gravity and damping; the core never integrates in this mode.
"""

import numpy as np
import yade.wrapper as _yw

from . import _core
from .blocks import quaternion_product, rotate
from .yade_blocks import BlockMat, rockMassTags
from .yade_engine import BodyGroup, EngineError, PluginEngine, declared, documented, sameObject

O = _yw.Omega()


@documented
@declared("block_system", "block_engine")
class BlockEngine(PluginEngine):
    """Contacts of polyhedral rock blocks: the CGRID collider (Williams et
    al. 2003), contact by linear programming with the normal from the
    potential-particle gradient (Boon et al. 2012) and the Hart et al. (1988)
    joint law with its shear history, in one engine because they share the
    pair list and its history. Each run it reads the pose and velocity of
    the bodies it handles and adds their contact forces and torques to
    O.forces; NewtonIntegrator, after it, integrates them with its own
    gravity and damping::

        O.engines = [ForceResetter(), BlockEngine(label='blocks'),
                     NewtonIntegrator(gravity=(0, 0, -9.81), damping=0.2)]

    Bodies handled: those with a ``Polyhedra`` shape and a :class:`BlockMat`
    (``rockscour.block(...)``), among the bodies selected by ``mask``; other
    bodies (spheres...) are left to YADE's engines. Bodies added or erased
    between runs are taken in or dropped; the other contacts keep their
    history. Non-dynamic bodies are walls, moving ones included (their
    velocity enters the joints' shear). Refused with a message naming the
    fix: being after NewtonIntegrator or without a ForceResetter before it,
    iterPeriod other than 1, O.dt above :meth:`criticalDt`, a selected body
    with a Polyhedra shape but no BlockMat or a BlockMat but another shape,
    YADE Polyhedra contact functors in an InteractionLoop (double forces),
    and a scene restored by O.load. A blow-up stops the run at its step,
    naming the body. Changing ``verletMargin`` or ``mask`` rebuilds the
    contact list at the next run (contact history is lost)."""

    addsForces = True
    providesBodies = True
    def __init__(self, **kw):
        PluginEngine.__init__(self, **kw)
        self._reset()

    def _reset(self):
        self._system = None
        self._ids, self._bodies, self._states, self._dynamic = [], [], [], []
        self._frames = _core.YadeBodies()      # YADE's body frames <-> the core's, one row per block
        self._scanned = 0                      # len(O.bodies) at the last scan
        self._live = 0                         # bodies alive in O.bodies then
        self._materials = {}                   # id(BlockMat) -> (index, BlockMat, parameters)
        self._shapes = {}                      # vertex bytes -> (shape index, offset, turn)
        self._shapeInputs = []                 # per shape index: (key, corners in YADE's frame, face tags or None)
        self._strengths = None                 # (sets, intact) last given to set_joint_strengths
        self._dt = None
        self._lastDt = None
        self._rockMasses = {}                  # id(RockMassFaces) -> (it, (set offset, plane id offset))
        self._planeIds = 0                     # plane ids taken by the rock masses so far

    def _attributeChanged(self, name):
        system = getattr(self, "_system", None)
        if system is None:
            return
        if name == "solver":
            system.solver = self.solver
        else:
            self._reset()

    # -- what users call -------------------------------------------------
    @property
    def blockIds(self):
        """Ids of the bodies this engine handles, in its internal order."""
        return list(self._ids)

    @property
    def system(self):
        """The compiled rockscour BlockSystem behind the engine (None before the first run)."""
        return self._system

    def centroidOffsets(self):
        """Centroid of each block relative to its YADE body origin, in the core's principal
        frame (n, 3) [m]: rotated by ``system.orientations`` it is centroid - State.pos."""
        return self._frames.centroid_offsets()

    def bodyGroup(self):
        """The blocks as the FluidEngine couples them (None before the first run or without blocks)."""
        if self._system is None or not self._ids:
            return None
        return BodyGroup(self.name, list(self._ids), self._system, self._frames)

    def criticalDt(self):
        """Largest O.dt the blocks now in O.bodies accept [s]: (sqrt(1+zeta^2)-zeta) x min over
        moving blocks of sqrt(m/k), sqrt(I_min/(k R^2)), k = max(jkn, jks) x the largest face area."""
        self._syncBodies()
        return self._system.critical_time_step if self._system is not None else float("inf")

    def bondContacts(self):
        """Bond the joints now overlapping whose materials have cohesion or tensile strength;
        returns how many. Call after a run (contacts are those of the last run)."""
        return self._system.bond_contacts() if self._system is not None else 0

    @property
    def contactCount(self):
        """Contacts (overlapping or bonded joints) of the last run."""
        return self._system.contact_count if self._system is not None else 0

    def contacts(self):
        """Contacts of the last run, as arrays: bodies (m, 2) body ids (A, B), point (overlap centroid,
        where the force acts) [m], centre (analytic centre) [m], normal (A to B), depth [m],
        volume [m^3], area [m^2], normal_force [N] (> 0 compression), force on B [N], bonded, sliding."""
        if self._system is None:
            return {"bodies": np.zeros((0, 2), dtype=int)}
        c = self._system.contacts()
        c["bodies"] = np.asarray(self._ids, dtype=int)[c.pop("blocks")].reshape(-1, 2)
        return c

    # -- checkpoints (yade_checkpoint.py) -------------------------------------
    def _checkpointState(self, scene):
        """(arrays, meta): the blocks' ids in the engine's order, its bookkeeping (every shape's
        corners and face tags, the materials and rock masses in the BlockSystem's order: blocks
        erased since keep theirs there), the time steps it keeps and the BlockSystem's state.
        ``scene``: the checkpoint's indices of the BlockMats and rock-mass tables."""
        from . import checkpoint
        arrays = {f"shape_{k}": vertices for k, (_, vertices, _) in enumerate(self._shapeInputs)}
        meta = {"ids": list(self._ids), "lastDt": self._lastDt, "dt": self._dt, "scanned": self._scanned,
                "live": self._live, "planeIds": self._planeIds, "system": None,
                "shapes": [{"rockMassBody": key[1] if isinstance(key, tuple) else None,
                            "tags": None if tags is None else [list(map(int, t)) for t in tags]}
                           for key, _, tags in self._shapeInputs],
                "strengths": checkpoint._jsonable(self._strengths),
                "materials": [[index, scene["materials"].get(id(mat)), parameters]
                              for index, mat, parameters in sorted(self._materials.values(), key=lambda v: v[0])],
                "rockMasses": [{"table": scene["tables"].get(id(t)), "offsets": list(offsets), **t.saved()}
                               for t, offsets in self._rockMasses.values()]}
        if self._system is not None:
            systemArrays, meta["system"] = checkpoint.blocks_part(self._system)
            arrays.update({f"system_{k}": v for k, v in systemArrays.items()})
        return arrays, meta

    def _restoreCheckpointState(self, arrays, meta, scene):
        """The engine as it was: its BlockSystem rebuilt in the saved order (shapes, strengths,
        materials, then the blocks of ``meta['ids']`` from the loaded bodies) and its state put
        back. ``scene``: the BlockMats and rock-mass tables the checkpoint brought back."""
        from . import checkpoint
        from .yade_blocks import RockMassFaces
        if meta["system"] is None:
            return
        self._newSystem()
        for k, entry in enumerate(meta["shapes"]):
            vertices = arrays[f"shape_{k}"]
            tags = None if entry["tags"] is None else tuple(entry["tags"])
            self._addShape(_shapeKey(vertices, entry["rockMassBody"]), vertices,
                           _core.ConvexBlock.from_vertices(vertices), tags)
        if meta["strengths"] is not None:
            sets, intact = meta["strengths"]
            self._strengths = ([tuple(s) for s in sets], tuple(intact))
            self._system.set_joint_strengths(*self._strengths)
        for index, k, parameters in meta["materials"]:
            mat = scene["materials"][k] if k is not None else _RetiredMaterial(parameters)
            if self._system.add_material(**parameters) != index:
                raise checkpoint.CheckpointError(f"{self.name}: material {index} came back out of order")
            self._materials[id(mat)] = (index, mat, parameters)
        for entry in meta["rockMasses"]:
            if entry["table"] is not None:
                table = scene["tables"][entry["table"]]
            else:  # the rock mass's bodies are all gone
                table = RockMassFaces.fromSaved(entry)
            self._rockMasses[id(table)] = (table, tuple(entry["offsets"]))
        self._planeIds = meta["planeIds"]
        blocks = arrays["system_integer_blocks"].reshape(-1, 3)  # shape, material, fixed per block
        shapes = sorted(self._shapes.values(), key=lambda v: v[0])
        bodies = O.bodies
        for row, i in enumerate(meta["ids"]):
            b = bodies[i] if i < len(bodies) else None
            if b is None or not isinstance(b.shape, _yw.Polyhedra) or not isinstance(b.mat, BlockMat):
                raise checkpoint.CheckpointError(f"{self.name}: body {i}, block {row} of the checkpoint, is not a "
                                                 f"block in the loaded scene: the scene and the engine's state do "
                                                 f"not belong together")
            self._appendBlock(i, b, shapes[int(blocks[row, 0])], int(blocks[row, 1]))
        if self._ids:
            self._system.set_block_ids(self._ids)
        saved = {k[len("system_"):]: v for k, v in arrays.items() if k.startswith("system_")}
        try:
            checkpoint.restore_blocks(self._system, saved, meta["system"])
        except checkpoint.CheckpointError as e:
            raise checkpoint.CheckpointError(f"{self.name}: {e}") from None
        self._scanned, self._live = meta["scanned"], meta["live"]
        self._lastDt, self._dt = meta["lastDt"], meta["dt"]

    # -- one run in the scene loop -----------------------------------------
    def _run(self):
        if self.iterPeriod != 1 or self.virtPeriod or self.realPeriod:
            raise EngineError(f"{self.name}: iterPeriod = {self.iterPeriod}, virtPeriod = {self.virtPeriod}, "
                              f"realPeriod = {self.realPeriod}: contact forces are needed at every step "
                              f"(ForceResetter clears them); use iterPeriod = 1 and no virt/realPeriod")
        fresh = self._syncBodies()
        if not self._ids:
            return  # no blocks: nothing to do
        self._syncMaterials()
        if fresh or O.dt != self._dt:
            self._syncTimeStep()
        # the joints' shear accrues over the step that moved the bodies here: the
        # previous run's O.dt (0 at the first run: no motion yet)
        elapsed = 0.0 if self._lastDt is None else self._lastDt
        try:
            rows, forces, torques = _core.exchange_body_loads(self._system, self._frames, elapsed, O.iter)
        except (_core.BlockDivergenceError, RuntimeError, ValueError) as e:
            raise EngineError(f"{self.name} at O.iter = {O.iter}: {e}") from None
        self._lastDt = O.dt
        addF, addT, ids = O.forces.addF, O.forces.addT, self._ids
        for row, f, t in zip(rows, forces, torques):
            addF(ids[row], f)
            addT(ids[row], t)

    # -- keeping the core in step with O.bodies ------------------------------
    def _syncBodies(self):
        """Take in new block bodies and drop erased ones; True when the set changed.

        Cheap when nothing changed: YADE appends bodies at the end (len(O.bodies)
        grows) and erasing leaves a None slot, so the count of live bodies
        tells whether any was erased or inserted into an old slot (insertAtId);
        O.bodies.clear() shows in the length or in the first and last blocks no
        longer being there. Only then are the slots looked at one by one. (An
        erase and an insertAtId into the same slot between two runs go
        unnoticed.)"""
        bodies = O.bodies
        live, length = sum(1 for _ in bodies), len(bodies)
        ends = (0, -1) if self._ids else ()
        same = (length >= self._scanned and live == self._live + length - self._scanned
                and all(self._ids[r] < length and sameObject(bodies[self._ids[r]], self._bodies[r]) for r in ends))
        changed = False
        if same:
            candidates = range(self._scanned, length)
        else:
            changed = self._dropErased(bodies)
            candidates = range(length)
        dynamic = [b.dynamic for b in self._bodies]
        if dynamic != self._dynamic:
            for row in (r for r, (now, was) in enumerate(zip(dynamic, self._dynamic)) if now != was):
                self._system.set_fixed(row, not dynamic[row])
            self._dynamic = dynamic
            changed = True
        if candidates:
            changed |= self._takeIn(bodies, candidates)
        self._scanned, self._live = length, live
        return changed

    def _dropErased(self, bodies):
        """Drop the blocks whose body is gone or was replaced (or whose State was)."""
        length = len(bodies)
        keep = [row for row, (i, mine, state) in enumerate(zip(self._ids, self._bodies, self._states))
                if i < length and sameObject(bodies[i], mine) and sameObject(mine.state, state)]
        if len(keep) == len(self._ids):
            return False
        self._system.remove_blocks(sorted(set(range(len(self._ids))) - set(keep)))
        for name in ("_ids", "_bodies", "_states", "_dynamic"):
            setattr(self, name, [getattr(self, name)[r] for r in keep])
        self._frames.keep(keep)
        self._system.set_block_ids(self._ids)  # the core's messages name YADE's body ids
        return True

    def _takeIn(self, bodies, candidates):
        tracked = set(self._ids)
        added = False
        try:
            for i in candidates:
                b = bodies[i]
                if b is None or i in tracked or (self.mask and not (b.mask & self.mask)):
                    continue
                self._refuseMismatch(i, b)
                if isinstance(b.shape, _yw.Polyhedra):  # with a BlockMat: a block
                    self._addBlock(i, b)
                    added = True
        finally:  # the blocks added before a refused body are named too
            if added:
                self._system.set_block_ids(self._ids)  # the core's messages name YADE's body ids
        return added

    def _refuseMismatch(self, i, b):
        """Polyhedra and BlockMat go together; bodies with neither (spheres, facets...) are YADE's."""
        polyhedral, blockMat = isinstance(b.shape, _yw.Polyhedra), isinstance(b.mat, BlockMat)
        if blockMat and not polyhedral:
            raise EngineError(f"{self.name}: body {i} has a BlockMat but a {type(b.shape).__name__} shape: "
                              f"blocks need a Polyhedra shape (make them with rockscour.block(...)), or give "
                              f"the body another material or a mask outside {self.name}.mask")
        if polyhedral and not blockMat:
            raise EngineError(f"{self.name}: body {i} has a Polyhedra shape but a {type(b.mat).__name__} "
                              f"material: give it a rockscour BlockMat (block(..., material=BlockMat(...))), "
                              f"or a mask outside {self.name}.mask")

    def _newSystem(self):
        self._system = _core.BlockSystem(gravity=(0.0, 0.0, 0.0), damping=0.0, verlet_margin=self.verletMargin,
                                         solver=self.solver)

    def _addBlock(self, i, b):
        if self._system is None:
            self._newSystem()
        vertices = np.array([v.__getinitargs__() for v in b.shape.v], dtype=float)
        faces, table = rockMassTags(i, b)  # a rock mass block (rockscour.rockMass), or None
        key = _shapeKey(vertices, None if faces is None else i)
        if key not in self._shapes:  # a pile of equal blocks shares one shape
            shape = _core.ConvexBlock.from_vertices(vertices)  # in YADE's body frame
            self._addShape(key, vertices, shape, None if faces is None else self._faceTags(i, table, shape, faces))
        self._appendBlock(i, b, self._shapes[key], self._materialIndex(b.mat))

    def _addShape(self, key, vertices, shape, tags):
        index = self._system.add_shape(shape) if tags is None else self._system.add_shape(shape, *tags)
        self._shapes[key] = (index, *self._system.defined_pose(shape))
        self._shapeInputs.append((key, vertices, tags))

    def _appendBlock(self, i, b, shape, material):
        """Block of body ``b`` (id ``i``): ``shape`` its (index, offset, turn), ``material`` its index."""
        index, offset, turn = shape
        s = b.state
        pos, ori = np.array(s.pos.__getinitargs__()), np.array(s.ori.__getinitargs__())
        angVel = np.array(s.angVel.__getinitargs__())
        centroid = pos + rotate(ori, offset)
        self._system.add_block(index, material, centroid, quaternion_product(ori, turn),
                               np.array(s.vel.__getinitargs__()) + np.cross(angVel, centroid - pos), angVel,
                               not b.dynamic)
        self._ids.append(i)
        self._bodies.append(b)
        self._states.append(s)
        self._dynamic.append(b.dynamic)
        self._frames.append(s, np.asarray(offset), np.asarray(turn))

    def _faceTags(self, i, table, shape, faces):
        """Joint set and plane of each face of `shape` (in YADE's body frame), from the
        rock mass's tags of the same faces, renumbered so that several rock masses
        in one scene keep their sets and planes apart."""
        normals, kinds, planes = faces
        if id(table) not in self._rockMasses:
            setOffset = sum(len(t.sets) for t, _ in self._rockMasses.values())
            planeOffset = self._planeIds
            intact = self._rockMasses and next(iter(self._rockMasses.values()))[0].intact
            if intact and tuple(intact) != tuple(table.intact):
                raise EngineError(f"{self.name}: body {i}: rock masses with different intact-rock strengths "
                                  f"({intact} and {table.intact}) in one scene are not supported")
            self._rockMasses[id(table)] = (table, (setOffset, planeOffset))
            self._planeIds += table.planeCount
            sets = [s for t, _ in self._rockMasses.values() for s in t.sets]
            self._system.set_joint_strengths(sets, table.intact)
            self._strengths = (sets, table.intact)
        setOffset, planeOffset = self._rockMasses[id(table)][1]
        normals = np.asarray(normals)
        outKinds, outPlanes = [], []
        for n in np.asarray(shape.normals):
            f = int(np.argmax(normals @ n))
            if normals[f] @ n < 1 - 1e-9:
                raise EngineError(f"{self.name}: body {i}: its Polyhedra has a face (normal {n.tolist()}) that "
                                  f"its rock mass faces (rockscourFaces) do not have: was its shape changed?")
            k = kinds[f]
            outKinds.append(k + setOffset if k >= 0 else k)
            outPlanes.append(planes[f] + planeOffset if planes[f] >= 0 else planes[f])
        return outKinds, outPlanes

    def _materialIndex(self, mat):
        if id(mat) not in self._materials:
            parameters = mat.parameters()
            try:
                index = self._system.add_material(**parameters)
            except ValueError as e:  # YADE's density is set without a check
                raise EngineError(f"{self.name}: BlockMat {mat.label!r}: {e}") from None
            self._materials[id(mat)] = (index, mat, parameters)
        return self._materials[id(mat)][0]

    def _syncMaterials(self):
        """A BlockMat changed since the last run: the joints use its new values."""
        for key, (index, mat, parameters) in self._materials.items():
            if mat.parameters() != parameters:
                now = mat.parameters()
                try:
                    self._system.set_material(index, **now)
                except ValueError as e:
                    raise EngineError(f"{self.name}: BlockMat {mat.label!r}: {e}") from None
                self._materials[key] = (index, mat, now)
                self._dt = None

    def _syncTimeStep(self):
        critical = self._system.critical_time_step
        try:
            self._system.time_step = O.dt
        except ValueError:
            who = self.label or "the BlockEngine"
            raise EngineError(f"{self.name}: O.dt = {O.dt:.6g} s exceeds the critical time step {critical:.6g} s "
                              f"of its blocks (stiffest joint a block can form against its mass and inertia): "
                              f"set O.dt <= {critical:.6g}, e.g. O.dt = 0.5 * {who}.criticalDt()") from None
        self._dt = O.dt

    def _checkEngines(self, engines):
        for e in engines:
            if isinstance(e, BlockEngine) and e is not self and not e.dead and (
                    not self.mask or not e.mask or self.mask & e.mask):
                raise EngineError(f"{self.name}: {e.name} in O.engines acts on the same bodies (masks "
                                  f"{self.mask} and {e.mask}; 0 is every block): each contact force would be "
                                  f"counted twice; use one BlockEngine, or masks with no bit in common")
        if self.mask:
            return  # the user keeps YADE's Polyhedra law apart by masks
        for e in engines:
            functors = getattr(getattr(e, "geomDispatcher", None), "functors", [])
            doubled = [type(f).__name__ for f in functors if "Polyhedra_Polyhedra" in type(f).__name__]
            if doubled:
                raise EngineError(f"{self.name}: an InteractionLoop has {', '.join(doubled)}: YADE's own "
                                  f"Polyhedra contacts would act on the blocks as well (forces counted twice); "
                                  f"remove those functors, or keep YADE's Polyhedra on bodies outside "
                                  f"{self.name}.mask")


def _shapeKey(vertices, rockMassBody=None):
    """What equal blocks share a shape by: the corners in sorted order (YADE lists a Polyhedra's
    corners in an order that changes from run to run, and ConvexBlock.from_vertices does not
    depend on it); a rock mass block's shape is its own (its faces carry their joint sets)."""
    if rockMassBody is not None:
        return ("rock mass", rockMassBody)
    return np.array(sorted(map(tuple, vertices))).tobytes()


class _RetiredMaterial:
    """A material of blocks erased before a checkpoint (no body holds it any more): its
    parameters, for the BlockSystem's material order."""

    def __init__(self, parameters):
        self._parameters, self.label = dict(parameters), "(blocks erased before the checkpoint)"

    def parameters(self):
        return dict(self._parameters)


__all__ = ["BlockEngine"]

"""FluidEngine: the D3Q27 lattice Boltzmann fluid in YADE's scene loop
(importable inside YADE only).

Each run advances the fluid until its time catches up with YADE's time at
the end of the step, couples the rock blocks and spheres to it (partially
saturated cells; the hydrodynamic loads go to O.forces at every step),
writes ParaView files when asked, and refuses a scene where a moving rock
block has left the fluid grid.
"""
import math

import numpy as np
import yade.wrapper as _yw

from . import _core
from .fluid import Fluid
from .yade_coupling import CoupledBodies
from .yade_engine import EngineError, PluginEngine, attributes, bodyGroups, bodyProviders, declared, documented

O = _yw.Omega()


# Rounding slack when converting times to step counts: a time that is a whole number of fluid
# steps up to floating point error counts as that number of steps.
_STEP_SLACK = 1e-9


@documented
@declared("fluid", "coupling", "fluid_engine")
class FluidEngine(PluginEngine):
    """The D3Q27 lattice Boltzmann fluid (:class:`rockscour.Fluid`, MRT of
    Suga et al. 2015 or BGK, optional WALE LES) on a regular grid of
    ``shape`` cells of size ``dx`` whose lower corner is at ``origin``::

        O.engines = [ForceResetter(), BlockEngine(label='blocks'),
                     FluidEngine(label='water', shape=(64, 32, 32), dx=1e-3, fluidDt=1e-4,
                                 gravity=(0, 0, -9.81), boundaries={'z-': 'no_slip', 'z+': 'free_slip'}),
                     NewtonIntegrator(gravity=(0, 0, -9.81), damping=0)]

    The fluid is built from the attributes at the first run (or when
    ``fluid`` is first read, e.g. to call ``water.fluid.initialise(...)`` or
    ``set_solid``); a bad setting (tau <= 0.5, a Mach number above
    ``maxMach``, an unknown boundary rule...) is refused then, naming the
    attribute. From then on only ``vtkDir``, ``vtkPeriod`` and ``buoyancy`` may change.
    ``gravity`` acts on the fluid only; NewtonIntegrator has its own.

    Time keeping: the fluid has its own time step ``fluidDt`` (or the one
    ``uLattice`` and ``uRef`` choose). Each run advances it by
    ``floor((O.time + O.dt - fluidTime) / fluidDt)`` lattice steps (none if
    negative), so after a run its time lies within one fluidDt below YADE's
    time at the end of the step, whatever O.dt (smaller or larger than
    fluidDt) and iterPeriod; between runs it waits. ``dead`` pauses it
    (revived, it catches up with O.time). ``fluidTime`` is the fluid's time
    on YADE's clock: the two clocks are set equal at the first run, and again
    at the next run whenever the fluid's state was replaced from outside
    (``fluid.initialise``, ``fluid.lattice.set_populations(..., steps=N)``),
    so a restored state runs on from O.time rather than wait or race to it.

    Output: with ``vtkDir`` and ``vtkPeriod`` > 0, a ParaView .vti file of
    the fluid at every fluid time k x vtkPeriod (from the first run on, the
    start included), indexed by ``<label or 'fluid'>.pvd`` in vtkDir;
    nothing is written otherwise. The fields are copied at their step and,
    with ``vtkBackground`` (default), written while the scene runs on:
    ``flushOutput()`` waits for the last file (at the end of a script, ``yade -x``
    or python, it is waited for; call it before quitting an interactive YADE).

    Refused with a message naming the fix: a moving block of a BlockEngine
    in O.engines whose centroid is outside the grid box (fixed blocks, the
    walls, may stick out), and a scene restored by O.load. A blow-up stops
    the run at its step, naming O.iter, the lattice step and the cell.

    Coupling (``coupling=True``, the default): the blocks of every
    BlockEngine in O.engines and YADE's spheres (with ``couplingMask``: those
    whose mask shares a bit with it) cover the fluid cells they overlap
    (solid fractions from ``subsamples`` x ``subsamples`` exact chords per
    cell), the partially saturated method (Noble & Torczynski 1998, Holdych
    weighting) drives those cells to the bodies' rigid motion, and the force
    and torque of Owen et al. 2010 go to ``O.forces``. Each exchange uses
    the states at the start of the YADE step (the FluidEngine must come
    after the BlockEngines); the loads are the mean over the fluid steps of
    the run and are added again at every YADE step until the next exchange,
    so with O.dt = fluidDt / n the bodies take n DEM steps per fluid step
    (``couplingDt()`` picks n from the two stable steps). Fixed blocks whose
    centre lies outside the grid (walls around it) are not coupled: the
    grid's faces are the fluid's walls. ``buoyancy=True`` adds Archimedes'
    force -rho V g (g of NewtonIntegrator) to every coupled body, for a
    fluid that carries no gravity itself (refused if it does). A body whose
    surface moves faster than ``maxMach`` allows is refused at the exchange,
    naming it."""

    def __init__(self, **kw):
        PluginEngine.__init__(self, **kw)
        self._fluid = None
        self._builtFrom = {}        # attribute -> value the fluid was built from
        self._series = None         # ParaView series being written, in self._seriesDir
        self._seriesDir = None
        self._lastOutputStep = None
        self._bodies = None         # CoupledBodies, with the fluid
        self._placeCheckedWithForces = False
        self._clockOffset = 0.0     # O.time at the fluid's step 0 [s]: fluidTime = fluid.time + this
        self._stepsAfterRun = None  # the fluid's step count when the last run ended
        self._facePressure = None   # (FacePressure, every) of facePressure()

    def _attributeChanged(self, name):
        if getattr(self, "_fluid", None) is None:
            return
        if name not in self._builtFrom or self.__dict__[name] == self._builtFrom[name]:
            return  # output: the next run writes with the new setting; the same value: nothing changes
        # Keep the value the fluid was built from, so the attributes keep describing the fluid.
        refused = self.__dict__[name]
        self.__dict__[name] = self._builtFrom[name]
        raise EngineError(f"{self.name}.{name} = {refused!r} refused: the fluid already exists (built at the "
                          f"first run or when .fluid was read) with {name} = {self._builtFrom[name]!r}; only "
                          f"{' and '.join(_changeable(type(self)))} may change now. Set {name} before the first "
                          f"run, or build a new FluidEngine")

    # -- what users call -------------------------------------------------
    @property
    def fluid(self):
        """The rockscour Fluid behind the engine (built from the attributes on first access)."""
        _core.use_kokkos_in_this_thread()  # read from O.run's thread too: this engine's run, or a PyRunner
        if self._fluid is None:
            self._build()
        return self._fluid

    def facePressure(self, every=1, distanceCells=1.0):
        """Mean and rms pressure on each face of the coupled blocks (rockscour.FacePressure, keyed by
        body id), sampled at the end of every ``every``-th run of this engine from now on; returns it
        (``fp.mean(id)``, ``fp.rms(id)`` [Pa] per face of the body's Polyhedra planes, ``fp.to_csv``). Runs
        that advance the fluid no step (O.dt below the fluid's step) are not counted."""
        from .probes import FacePressure, _whole
        every = _whole(every, f"{self.name}.facePressure: every")
        self._facePressure = (FacePressure(self.fluid, distanceCells), every, 0)
        return self._facePressure[0]

    def _sampleFacePressure(self):
        fp, every, runs = self._facePressure
        runs += 1
        self._facePressure = (fp, every, runs)
        if runs % every:
            return
        for group in bodyGroups(O.engines):
            fp.sample_block_system(group.system, rows=range(len(group.ids)), keys=list(group.ids))

    @property
    def fluidTime(self):
        """Time of the fluid's current state [s] (0 before it is built)."""
        return 0.0 if self._fluid is None else self._fluid.time + self._clockOffset

    @property
    def addsForces(self):
        """True with coupling when O.engines has an engine that provides bodies (a BlockEngine) or
        bodies were coupled: then the engine's place in O.engines is checked."""
        if not self.coupling:
            return False
        coupled = getattr(self, "_bodies", None) is not None and bool(self._bodies.ids)
        return coupled or bool(bodyProviders(O.engines))

    @property
    def coupledIds(self):
        """Ids of the bodies coupled at the last exchange."""
        return [] if self._bodies is None else self._bodies.ids

    def hydrodynamicLoad(self, body):
        """(force [N], torque about the body origin [N m]) the fluid applies to a coupled body at
        every YADE step since the last exchange (buoyancy included), or None if it is not coupled."""
        return None if self._bodies is None else self._bodies.load(body)

    def hydrostaticForce(self, body):
        """The part of hydrodynamicLoad(body)'s force [N] that is the hydrostatic pressure
        (hydrostatics = 'superposed': -rho V g of the body's covered volume, g the fluid's
        gravity along its non-periodic axes); the rest is the lattice's (flow, dynamic pressure).
        None if the body is not coupled."""
        return None if self._bodies is None else self._bodies.hydrostaticForce(body)

    def couplingDt(self, safety=0.5):
        """O.dt for the coupled scene: fluidDt divided into the fewest DEM steps for which the
        blocks' stable step (the smallest criticalDt() of the engines providing bodies, x safety)
        is respected. Sets ``demStepsPerFluidStep`` and returns the DEM step [s]."""
        critical = min((e.criticalDt() for e in bodyProviders(O.engines)), default=math.inf)
        n, dt = _core.choose_coupling_steps(self.fluid.dt, critical, safety)
        self.demStepsPerFluidStep = n
        return dt

    def velocity(self):
        """Fluid velocity [m/s], shape (3, nz, ny, nx)."""
        return self.fluid.velocity()

    def density(self):
        """Fluid density [kg/m^3], shape (nz, ny, nx)."""
        return self.fluid.density()

    # -- building the fluid ------------------------------------------------
    def _build(self, fluid=None):
        """Build the fluid from the attributes, or adopt ``fluid`` (one a checkpoint rebuilt from them)."""
        if fluid is None:
            fluidNames = [p.spelled("engine") for p in _core.parameters("fluid")]
            given = {name: value for name, value in self.__dict__.items() if name in fluidNames}
            try:
                fluid = Fluid.from_parameters(given, spelling="engine", owner=self.name)
            except (ValueError, TypeError, RuntimeError) as e:
                raise EngineError(f"{self.name} cannot build its fluid: {e}") from None
        self._fluid = fluid
        self._builtFrom = {name: getattr(self, name) for name, a in attributes(type(self)).items()
                           if not a.changeable}
        if self.coupling:
            self._bodies = CoupledBodies(fluid, self.subsamples, self.couplingMask)

    # -- checkpoints (yade_checkpoint.py) -------------------------------------
    def _checkpointState(self, scene=None):
        """(arrays, meta) of what the engine carries besides its attributes: the fluid (built
        now if it is not yet: its boundaries, inlets included, are saved with it), the fluid
        clock, the output schedule and the loads held between exchanges."""
        from . import checkpoint
        meta = {"clockOffset": self._clockOffset, "stepsAfterRun": self._stepsAfterRun,
                "lastOutputStep": self._lastOutputStep}
        fluidArrays, meta["fluid"] = checkpoint.fluid_part(self.fluid)
        arrays = {f"fluid_{k}": v for k, v in fluidArrays.items()}
        if self._bodies is not None:
            meta["loads"] = [[i, list(f), list(t)] for i, (f, t) in self._bodies._loads.items()]
            meta["hydrostatic"] = [[i, list(f)] for i, f in self._bodies._hydrostatic.items()]
        return arrays, meta

    def _restoreCheckpointState(self, arrays, meta, scene=None):
        from . import checkpoint
        saved = {k[len("fluid_"):]: v for k, v in arrays.items() if k.startswith("fluid_")}
        fluid = checkpoint.restore_fluid(saved, meta["fluid"])
        boundaries = fluid._construction[0].get("boundaries")
        if boundaries is not None:  # the rules and inlets the fluid was built from, as attributes
            self.__dict__["boundaries"] = boundaries
        self._build(fluid)
        if self._bodies is not None:
            self._bodies._loads = {i: (tuple(f), tuple(t)) for i, f, t in meta.get("loads", [])}
            self._bodies._hydrostatic = {i: tuple(f) for i, f in meta.get("hydrostatic", [])}
        self._clockOffset = meta["clockOffset"]
        self._stepsAfterRun = meta["stepsAfterRun"]
        self._lastOutputStep = meta["lastOutputStep"]

    # -- one run in the scene loop -----------------------------------------
    def _run(self):
        fluid = self.fluid
        self._checkBlocksInside()
        if self._stepsAfterRun != fluid.lattice.steps:  # the first run, or a state put in from outside
            self._clockOffset = O.time - fluid.time
        behind = (O.time + O.dt - self.fluidTime) / fluid.dt
        steps = max(int(math.floor(behind + _STEP_SLACK)), 0)
        try:
            if self._bodies is None:
                self._advance(fluid.run, steps)
            elif steps:
                self._bodies.exchange(self._advance, steps, self._buoyancyGravity())
            if self._bodies is not None:
                if self.addsForces and not self._placeCheckedWithForces:
                    self._placeChecked, self._placeCheckedWithForces = None, True
                    self._checkPlace()
                self._bodies.applyLoads()
            if self._facePressure is not None and steps:  # a run that left the fluid as it was adds nothing
                self._sampleFacePressure()
        except _core.DivergenceError as e:
            raise EngineError(f"{self.name} at O.iter = {O.iter} (O.time = {O.time:.6g} s): {e}") from None
        except ValueError as e:
            raise EngineError(f"{self.name} at O.iter = {O.iter}: {e}") from None
        finally:
            self._stepsAfterRun = fluid.lattice.steps

    def _buoyancyGravity(self):
        """NewtonIntegrator's gravity when buoyancy is on, else None."""
        if not self.buoyancy:
            return None
        if any(self.gravity):
            raise EngineError(f"{self.name}: buoyancy = True with a fluid gravity {self.gravity}: the fluid's "
                              f"hydrostatic pressure already buoys the bodies (counted twice). Use one of the two")
        newtons = [e for e in O.engines if type(e).__name__ == "NewtonIntegrator"]
        return tuple(newtons[0].gravity) if newtons else (0.0, 0.0, 0.0)

    def _advance(self, run, steps):
        """``steps`` lattice steps by ``run(n)``, stopping to write the output that falls due on the way."""
        lattice = self._fluid.lattice
        target = lattice.steps + steps
        due = self._nextOutputStep()
        while due is not None and due <= target:
            if due > lattice.steps:
                run(due - lattice.steps)
            self._writeOutput()
            due = self._nextOutputStep()
        if target > lattice.steps:
            run(target - lattice.steps)

    def _checkEngines(self, engines):
        if not self.coupling:
            return
        mine = next(i for i, e in enumerate(engines) if e is self)
        later = [e.name for e in bodyProviders(engines[mine + 1:])]
        if later:
            raise EngineError(f"{self.name} comes before {', '.join(later)} in O.engines: the blocks' states it "
                              f"couples would be a step old. Put it after: O.engines = [ForceResetter(), "
                              f"BlockEngine(), FluidEngine(), NewtonIntegrator()]")

    def _nextOutputStep(self):
        """Lattice step of the next output at a fluid time k x vtkPeriod, or None without output."""
        if not (self.vtkDir and self.vtkPeriod > 0):
            return None
        dt, period = self._fluid.dt, self.vtkPeriod
        now = self._fluid.lattice.steps
        first = now if self._lastOutputStep is None else max(now, self._lastOutputStep + 1)
        k = math.ceil(first * dt / period - _STEP_SLACK)
        return max(math.ceil(k * period / dt - _STEP_SLACK), first)

    def _writeOutput(self):
        if self._seriesDir != self.vtkDir:  # first output, or vtkDir changed: a new series there
            self._series = _core.VtkImageSeries(self.vtkDir, self.label or "fluid", self._fluid.output)
            self._seriesDir = self.vtkDir
        _core.write_fluid_vtk(self._series, self._fluid.lattice, self._fluid.units, self._fluid.origin)
        self._lastOutputStep = self._fluid.lattice.steps

    def flushOutput(self):
        """Wait until every ParaView file asked for is on disk: with vtkBackground
        (the default) the last one is written while the scene runs on. Call it
        before reading the files in the same script, and before quitting an
        interactive YADE (whose exit skips Python's atexit); a script's end
        (yade -x, python) waits for it anyway."""
        if self._series is not None:
            self._series.flush()

    # -- misuse ------------------------------------------------------------
    def _checkBlocksInside(self):
        """A moving block outside the grid would move through no fluid: refuse it."""
        lower = np.array(self.origin)
        upper = lower + np.array(self.shape) * self.dx
        for group in bodyGroups(O.engines):
            system = group.system
            positions = system.positions
            outside = np.flatnonzero(np.any((positions < lower) | (positions > upper), axis=1))
            moving = [row for row in outside.tolist() if not system.is_fixed(row)]
            if moving:
                row = moving[0]
                body = group.ids[row]
                x, y, z = positions[row]
                raise EngineError(
                    f"{self.name}: body {body} (a moving block of {group.owner}) is at "
                    f"({x:.6g}, {y:.6g}, {z:.6g}) m, outside the fluid grid box "
                    f"[{_point(lower)}, {_point(upper)}] m (origin + shape dx)"
                    f"{f', and {len(moving) - 1} more' if len(moving) > 1 else ''}: enlarge {self.name}.shape "
                    f"or move {self.name}.origin so the grid covers where the blocks go, or make the body "
                    f"fixed (O.bodies[{body}].dynamic = False)")


def _changeable(cls):
    """Attributes that may change once the fluid exists (declared so: output, per-exchange options)."""
    return [name for name, a in attributes(cls).items() if a.changeable]


def _point(p):
    return "(" + ", ".join(f"{v:.6g}" for v in p) + ")"


__all__ = ["FluidEngine"]

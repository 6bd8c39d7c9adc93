"""D3Q27 lattice Boltzmann fluid in physical (SI) units.

The fluid lives on a regular grid of ``shape = (nx, ny, nz)`` cells of size
``dx``; cell ``(i, j, k)`` has its centre at ``origin + (i + 1/2, j + 1/2, k + 1/2) dx``.
Arrays returned to Python have shape ``(nz, ny, nx)`` (vectors ``(3, nz, ny, nx)``),
x varying fastest, matching the ParaView files.
"""
import numbers
import os

import numpy as np

from . import _core
from .inlets import Inlet
from .parameters import _signature, parameter_help
from .probes import Probe, Statistics

FACES = ("x-", "x+", "y-", "y+", "z-", "z+")

_FACE_TYPES = {
    "periodic": _core.FaceType.periodic,
    "no_slip": _core.FaceType.no_slip,
    "moving_wall": _core.FaceType.moving_wall,
    "velocity_inlet": _core.FaceType.velocity_inlet,
    "pressure_outlet": _core.FaceType.pressure_outlet,
    "free_slip": _core.FaceType.free_slip,
    "outflow": _core.FaceType.outflow,
    "equilibrium_outlet": _core.FaceType.equilibrium_outlet,
}



def whole_number(value, name):
    """``value`` as an int >= 0, or ValueError naming ``name`` (2.7, "10", -5 and
    True are refused rather than truncated, parsed or ignored)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 0:
        raise ValueError(f"{name} = {value!r} must be a whole number >= 0")
    return int(value)

def _physical_faces(boundaries):
    """The six face rules (x-, x+, y-, y+, z-, z+) in SI units from the
    ``boundaries`` dict; refusals start with the parameter's name."""
    faces = [_core.PhysicalFace()] * len(FACES)
    if boundaries is None:
        return faces
    if not isinstance(boundaries, dict):
        raise ValueError(f"boundaries = {boundaries!r} must be a dict face -> rule, e.g. {{'z-': 'no_slip'}}")
    for face, rule in boundaries.items():
        if face not in FACES:
            raise ValueError(f"boundaries: unknown face {face!r}; faces are {FACES}")
        faces[FACES.index(face)] = _face_rule(face, rule)
    return faces


def _face_rule(face, rule):
    if isinstance(rule, Inlet):
        return rule.outside_face(face)
    try:
        return _parse_face_rule(face, rule)
    except (IndexError, TypeError, ValueError) as e:
        if isinstance(e, ValueError) and str(e).startswith(f"boundaries: face {face}"):
            raise
        raise ValueError(f"boundaries: face {face}: rule {rule!r} is not a rule name or (name, value) "
                         f"with the value the rule needs ({e})") from None


def _parse_face_rule(face, rule):
    where = f"boundaries: face {face}"
    if isinstance(rule, str):
        name, value = rule, None
    elif len(rule) == 2:
        name, value = rule
    else:
        raise ValueError(f"{where}: rule {rule!r} must be a name or (name, value)")
    if name not in _FACE_TYPES:
        raise ValueError(f"{where}: unknown rule {name!r}; rules are {sorted(_FACE_TYPES)}")
    if name in ("moving_wall", "velocity_inlet"):
        if value is None or len(value) != 3:
            raise ValueError(f"{where}: {name} needs a velocity (ux, uy, uz) [m/s]")
        return _core.PhysicalFace(_FACE_TYPES[name], velocity=tuple(float(v) for v in value))
    if name in ("pressure_outlet", "equilibrium_outlet"):
        if value is None:
            raise ValueError(f"{where}: {name} needs a pressure [Pa]")
        return _core.PhysicalFace(_FACE_TYPES[name], pressure=float(value))
    if value is not None:
        raise ValueError(f"{where}: {name} takes no value")
    return _core.PhysicalFace(_FACE_TYPES[name])


class Fluid:
    """A 3-D lattice Boltzmann fluid (D3Q27, MRT of Suga et al. 2015 or BGK).

    Cell (i, j, k) has its centre at origin + (i + 1/2, j + 1/2, k + 1/2) dx. A
    run warns (MachWarning) once when a cell passes max_mach and stops with
    DivergenceError past stop_mach. Parameters (SI units; declared once, in
    pkg/lbm/FluidParameters.hpp):

"""

    def __init__(self, shape, dx=None, *more, **parameters):
        # positional arguments stand for the parameters in declaration order
        names = [p.name for p in _core.parameters("fluid")]
        if len(more) > len(names) - 2:
            raise TypeError(f"Fluid takes at most {len(names)} parameters, {len(more) + 2} given")
        given = dict(zip(names[2:], more))
        twice = set(given) & set(parameters)
        if twice:
            raise TypeError(f"Fluid got {', '.join(sorted(twice))} twice (by position and by name)")
        given.update(parameters, shape=shape)
        if dx is not None:
            given["dx"] = dx
        self._build(given, "python", "Fluid")

    @classmethod
    def from_parameters(cls, values, spelling="python", owner="Fluid"):
        """A Fluid from a dict of its parameters keyed as ``spelling`` ('python':
        snake_case, 'engine': YADE camelCase) spells them; refusals name them so."""
        fluid = cls.__new__(cls)
        fluid._build(dict(values), spelling, owner)
        return fluid

    def _build(self, values, spelling, owner):
        self._construction = (dict(values), spelling, owner)  # what a checkpoint rebuilds it from
        boundaries = values.pop("boundaries", None)
        setup = _core.fluid_setup(values, _physical_faces(boundaries), spelling, owner)
        self.units, self.settings, self.origin = setup.units, setup.settings, tuple(setup.origin)
        self.output = setup.output  # vtk_precision, vtk_compression, vtk_background
        self.lattice = _core.FluidLattice(setup.settings)
        self.inlets = {face: rule for face, rule in (boundaries or {}).items() if isinstance(rule, Inlet)}
        for face, inlet in self.inlets.items():
            inlet.apply(self, face)
        self.samplers = []  # Probes and Statistics attached, in order (checkpoints restore them)
        self.statistics_sampler = None  # the Statistics written into the ParaView files
        self._series = {}          # ParaView series: (folder, basename) -> [series, step of its last file]
        self._series_key = None    # the one written last

    @property
    def shape(self):
        return tuple(self.lattice.shape)

    @property
    def tau(self):
        return self.units.tau

    @property
    def dt(self):
        return self.units.dt

    @property
    def time(self):
        """Physical time [s] of the current state."""
        return self.lattice.steps * self.units.dt

    def cell_centres(self):
        """Coordinates x, y, z [m] of the cell centres, each of shape (n_axis,)."""
        return tuple(self.origin[a] + (np.arange(n) + 0.5) * self.units.dx
                     for a, n in enumerate(self.shape))

    def couple(self, subsamples=None):
        """A HydrodynamicCoupling of rigid bodies to this fluid (partially saturated
        cells, Noble & Torczynski 1998 with Holdych's weighting): add bodies with
        ``add_sphere(radius)`` / ``add_polyhedron(normals, offsets)``, then per
        exchange ``set_states(centres, orientations, velocities, angular_velocities)``
        (SI, world frame, quaternions w, x, y, z) and ``advance(steps)``; ``forces`` [N]
        and ``torques`` [N m, about the centres] are the means over those steps.
        ``subsamples`` chords per cell and axis integrate the solid fraction (None: the
        coupling's default)."""
        if subsamples is None:
            return _core.HydrodynamicCoupling(self.lattice, self.units, self.origin)
        subsamples = _core.check_parameter("coupling", "subsamples", subsamples, "subsamples")
        return _core.HydrodynamicCoupling(self.lattice, self.units, self.origin, subsamples)

    # -- checkpoints (checkpoint.py) ------------------------------------------
    def save(self, path):
        """Save this fluid's state and how it was built (parameters, inlets, probes,
        statistics) to ``path`` (HDF5, written atomically); :meth:`load` goes on from it."""
        from . import checkpoint
        return checkpoint.save(path, fluid=self)

    @classmethod
    def load(cls, path):
        """A Fluid rebuilt from a checkpoint, at its saved step: running it on gives, bitwise,
        what the saved run would have given. Its probes and statistics are in ``samplers``."""
        from . import checkpoint
        parts = checkpoint.read(path)  # (a block system saved beside it is left for BlockSystem.restore)
        if "fluid" not in parts:
            raise checkpoint.CheckpointError(f"checkpoint {path!r} holds no fluid")
        return checkpoint.restore_fluid(*parts["fluid"])

    def momentum(self):
        """Fluid momentum [kg m/s]: the sum of c f over the fluid cells (covered cells included)."""
        return np.array(self.lattice.total_momentum()) * self.units.momentum

    def set_solid(self, mask):
        """Fixed solid cells: boolean array (nz, ny, nx), True = solid (no-slip).
        Integer 0/1 is taken too; fractions (0.5) are refused: a fixed cell is
        solid or not (partly covered cells belong to moving bodies, ``couple``)."""
        mask = np.asarray(mask)
        if mask.dtype != bool:
            if not np.issubdtype(mask.dtype, np.number) or not np.isin(mask, (0, 1)).all():
                raise ValueError(f"solid mask must be boolean (or 0/1), got {mask.dtype} values "
                                 f"{np.unique(mask)[:5].tolist()}")
        self.lattice.set_solid(mask.astype(np.uint8))

    def initialise(self, velocity=None, density=None):
        """Equilibrium state from velocity [m/s] (3, nz, ny, nx) and density [kg/m^3]."""
        nx, ny, nz = self.shape
        u = np.zeros((3, nz, ny, nx)) if velocity is None else np.asarray(velocity, float)
        r = np.full((nz, ny, nx), self.units.rho) if density is None else np.broadcast_to(
            np.asarray(density, float), (nz, ny, nx))
        self.lattice.initialise(r / self.units.rho, u / self.units.velocity)

    # -- time stepping ----------------------------------------------------
    def run(self, steps, vtk_dir=None, vtk_every=0, basename="fluid"):
        """Advance ``steps`` time steps (a whole number >= 0). With ``vtk_dir`` and
        ``vtk_every > 0``, ParaView files are written every ``vtk_every`` steps
        (and at the end) into vtk_dir, indexed by ``<basename>.pvd``. Raises
        DivergenceError (step and cell) if the flow blows up or passes
        ``stop_mach``; warns (MachWarning) once when a cell first passes ``max_mach``."""
        steps = whole_number(steps, "steps")
        vtk_every = whole_number(vtk_every, "vtk_every")
        if vtk_dir is None or vtk_every == 0:
            self.lattice.step(steps)
            return
        self.write_vtk(vtk_dir, basename, wait=False)
        done = 0
        while done < steps:
            chunk = min(vtk_every, steps - done)
            self.lattice.step(chunk)  # while the last file is written in the background
            done += chunk
            self.write_vtk(vtk_dir, basename, wait=False)
        self.flush_vtk()

    def write_vtk(self, vtk_dir=None, basename="fluid", wait=True):
        """Write the current state as one .vti file of the ``<basename>.pvd``
        series in ``vtk_dir`` (default: the series written last, else "."). Each
        folder and basename keeps its own series (going back to one appends to
        it); a second call at the same step writes nothing more. The fields are
        copied now; with ``wait=False`` and vtk_background the file is written
        while the fluid steps on (flush_vtk() waits for it; run() writes so and
        waits at its end)."""
        key = (os.path.abspath(str(vtk_dir)), basename) if vtk_dir is not None else self._series_key
        key = key or (os.path.abspath("."), basename)
        entry = self._series.setdefault(key, [None, None])
        if entry[0] is None:
            entry[0] = _core.VtkImageSeries(*key, self.output)
        if entry[1] != self.lattice.steps:
            stats = self.statistics_sampler
            _core.write_fluid_vtk(entry[0], self.lattice, self.units, self.origin,
                                  stats.core if stats is not None and stats.samples else None)
            entry[1] = self.lattice.steps
        if wait:
            entry[0].flush()
        self._series_key = key
        return entry[0].pvd_path

    def flush_vtk(self):
        """Wait until every ParaView file asked for is on disk (with vtk_background
        they are written while the fluid steps on); raises a failure of the writer."""
        for series, _ in self._series.values():
            if series is not None:
                series.flush()

    # -- fields (SI) ------------------------------------------------------
    def velocity(self):
        """Velocity [m/s], shape (3, nz, ny, nx)."""
        return self.lattice.velocity() * self.units.velocity

    def density(self):
        """Density [kg/m^3], shape (nz, ny, nx)."""
        return self.lattice.density() * self.units.rho

    def pressure(self):
        """Pressure relative to the reference state [Pa]: cs^2 (rho - rho0), plus with
        hydrostatics='superposed' the hydrostatic rho g.(x - origin) taken out of the lattice."""
        return (self.units.pressure_of_density(self.lattice.density())
                + self.lattice.hydrostatic_pressure() * self.units.pressure)

    def eddy_viscosity(self):
        """WALE eddy viscosity [m^2/s] (les=True only)."""
        return self.lattice.eddy_viscosity() * self.units.viscosity

    def mass(self):
        """Fluid mass in the grid [kg]."""
        return self.lattice.total_mass() * self.units.mass

    def mass_flux(self, axis, position):
        """Mass flux [kg/s] along ``axis`` (0, 1, 2 or 'x', 'y', 'z') through the plane at
        ``position`` [m] between two cell layers (rounded to the nearest such plane inside the
        grid): what the next step carries across it, exact where the plane's edges meet periodic,
        no-slip or free-slip faces (links leaving through an open face's edge are not counted)."""
        if isinstance(axis, str):
            if axis not in ("x", "y", "z"):
                raise ValueError(f"axis = {axis!r} must be 'x', 'y', 'z' or 0, 1, 2")
            axis = "xyz".index(axis)
        n = self.shape[axis]
        plane = (float(position) - self.origin[axis]) / self.units.dx  # planes at whole numbers
        layer = int(round(plane)) - 1
        if not (0 <= layer < n - 1):
            lo = self.origin[axis] + self.units.dx
            hi = self.origin[axis] + (n - 1) * self.units.dx
            raise ValueError(f"position = {position!r} m: the planes between cell layers along "
                             f"{'xyz'[axis]} lie in [{lo:.6g}, {hi:.6g}] m")
        return self.lattice.plane_mass_flux(axis, layer) * self.units.mass / self.units.dt

    # -- probes and statistics (probes.py) ----------------------------------
    def probe(self, points, every=1, name="probe"):
        """A Probe sampling density, pressure and velocity at ``points`` (n, 3) [m]
        every ``every`` fluid steps from now on."""
        return Probe(self, points, every, name)

    def probe_line(self, start, end, n, every=1, name="line probe"):
        """A Probe at ``n`` points evenly spaced from ``start`` to ``end`` [m] (both included)."""
        n = int(n)
        if n < 2:
            raise ValueError(f"{name}: n = {n} must be >= 2 points")
        w = np.linspace(0.0, 1.0, n)[:, None]
        return Probe(self, (1 - w) * np.asarray(start, float) + w * np.asarray(end, float), every, name)

    def probe_plane(self, corner, edge_a, edge_b, counts, every=1, name="plane probe"):
        """A Probe on the parallelogram ``corner + s edge_a + t edge_b`` (s, t in [0, 1]) [m],
        ``counts = (n_a, n_b)`` points along the edges; samples are (samples, n_b * n_a), a fastest."""
        na, nb = (int(c) for c in counts)
        if na < 1 or nb < 1:
            raise ValueError(f"{name}: counts = {counts!r} must be two whole numbers >= 1")
        s = np.linspace(0.0, 1.0, na) if na > 1 else np.zeros(1)
        t = np.linspace(0.0, 1.0, nb) if nb > 1 else np.zeros(1)
        T, S = np.meshgrid(t, s, indexing="ij")
        pts = (np.asarray(corner, float) + S[..., None] * np.asarray(edge_a, float)
               + T[..., None] * np.asarray(edge_b, float)).reshape(-1, 3)
        probe = Probe(self, pts, every, name)
        probe.grid_shape = (nb, na)
        return probe

    def statistics(self, every=1, vtk=True, fused=True):
        """Running mean and rms of pressure and velocity per cell, sampled every ``every`` steps
        from now on (Statistics); with ``vtk`` its fields go into the ParaView files too.
        ``fused``: the fluid kernel takes the samples as it steps (no second pass over the
        populations); False runs a kernel of their own after the step (the cross-check)."""
        stats = Statistics(self, every, fused)
        if vtk:
            self.statistics_sampler = stats
        return stats


Fluid.__doc__ += parameter_help("fluid", "python") + "\n"
Fluid.__init__.__signature__ = _signature("fluid", required=("shape",))

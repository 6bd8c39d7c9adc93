"""D3Q27 lattice Boltzmann fluid in physical (SI) units.

The fluid lives on a regular grid of ``shape = (nx, ny, nz)`` cells of size
``dx``; cell ``(i, j, k)`` has its centre at ``origin + (i + 1/2, j + 1/2, k + 1/2) dx``.
Arrays returned to Python have shape ``(nz, ny, nx)`` (vectors ``(3, nz, ny, nx)``),
x varying fastest, matching the ParaView files.
"""
import math
import numbers
import os

import numpy as np

from . import _core

FACES = ("x-", "x+", "y-", "y+", "z-", "z+")

_FACE_TYPES = {
    "periodic": _core.FaceType.periodic,
    "no_slip": _core.FaceType.no_slip,
    "moving_wall": _core.FaceType.moving_wall,
    "velocity_inlet": _core.FaceType.velocity_inlet,
    "pressure_outlet": _core.FaceType.pressure_outlet,
    "free_slip": _core.FaceType.free_slip,
}



def whole_number(value, name):
    """``value`` as an int >= 0, or ValueError naming ``name`` (2.7, "10", -5 and
    True are refused rather than truncated, parsed or ignored)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 0:
        raise ValueError(f"{name} = {value!r} must be a whole number >= 0")
    return int(value)

class Fluid:
    """A 3-D lattice Boltzmann fluid (D3Q27, MRT of Suga et al. 2015 or BGK).

    Parameters (SI units):
      shape       (nx, ny, nz) number of cells.
      dx          cell size [m].
      nu          kinematic viscosity [m^2/s], default 1e-6 (water at 20 C).
      rho         density [kg/m^3], default 1000.
      dt          time step [s]; or give ``u_lattice`` and ``u_ref``: the lattice
                  velocity (e.g. 0.05) that the physical velocity ``u_ref`` [m/s]
                  maps to, which sets dt = u_lattice dx / u_ref.
      collision   'mrt' (default) or 'bgk'.
      les         WALE subgrid model on (default off); ``c_wale`` its constant (0.5).
      gravity     body acceleration vector [m/s^2], any direction.
      boundaries  dict face -> rule, faces 'x-', 'x+', 'y-', 'y+', 'z-', 'z+'
                  (missing faces are periodic). Rules: 'periodic', 'no_slip',
                  'free_slip', ('moving_wall', (ux, uy, uz) [m/s]),
                  ('velocity_inlet', (ux, uy, uz) [m/s]),
                  ('pressure_outlet', p [Pa] relative to the reference pressure).
      max_mach    largest lattice Mach number accepted in the settings (default 0.1, at
                  most 0.4); a run warns (MachWarning) once when a cell passes it.
      stop_mach   lattice Mach number of a cell that stops a run with DivergenceError
                  (default 0.5, in (max_mach, 1]).
      solid_weighting  weight B of moving solids in partly covered cells: 'holdych'
                  (default, B = eps (tau - 1/2) / ((1 - eps) + tau - 1/2)) or 'linear'
                  (B = eps), for tau close to 1/2 where Holdych's B vanishes unless eps = 1.
      origin      position of the grid's lower corner [m].
    """

    def __init__(self, shape, dx, nu=1e-6, rho=1000.0, dt=None, u_lattice=None, u_ref=None,
                 collision="mrt", les=False, c_wale=0.5, gravity=(0.0, 0.0, 0.0),
                 boundaries=None, max_mach=0.1, stop_mach=0.5, origin=(0.0, 0.0, 0.0), solid_weighting="holdych"):
        if isinstance(shape, (str, bytes)) or len(shape) != 3 or not all(
                isinstance(n, numbers.Integral) and not isinstance(n, bool) and n >= 1 for n in shape):
            raise ValueError(f"shape must be three whole, positive cell counts (nx, ny, nz), got {shape!r}")
        shape = tuple(int(n) for n in shape)
        try:
            origin_m = tuple(float(o) for o in origin)
        except (TypeError, ValueError):
            origin_m = ()
        if len(origin_m) != 3 or not all(math.isfinite(o) for o in origin_m):
            raise ValueError(f"origin must be three finite coordinates [m], got {origin!r}")
        self.units = _core.lattice_units(dx=dx, nu=nu, rho=rho, dt=dt, u_lattice=u_lattice,
                                         u_ref=u_ref, max_mach=max_mach)
        if collision not in ("mrt", "bgk"):
            raise ValueError(f"collision must be 'mrt' or 'bgk', got {collision!r}")
        s = _core.FluidSettings()
        s.shape = list(shape)
        s.collision = getattr(_core.CollisionModel, collision)
        s.tau = self.units.tau
        s.les = bool(les)
        s.c_wale = float(c_wale)
        s.max_mach = float(max_mach)
        if isinstance(stop_mach, bool) or not isinstance(stop_mach, numbers.Real):
            raise ValueError(f"stop_mach = {stop_mach!r} must be a number in (max_mach, 1]")
        s.stop_mach = float(stop_mach)
        if solid_weighting not in ("holdych", "linear"):
            raise ValueError(f"solid_weighting must be 'holdych' or 'linear', got {solid_weighting!r}")
        s.solid_weighting = getattr(_core.SolidWeighting, solid_weighting)
        s.gravity = self._lattice_acceleration(gravity)
        for face, rule in (boundaries or {}).items():
            if face not in FACES:
                raise ValueError(f"unknown face {face!r}; faces are {FACES}")
            s.set_face(FACES.index(face), self._face_rule(face, rule))
        self.settings = s
        self.lattice = _core.FluidLattice(s)
        self.origin = origin_m

        self._series = {}          # ParaView series: (folder, basename) -> [series, step of its last file]
        self._series_key = None    # the one written last

    # -- set-up ---------------------------------------------------------
    def _lattice_acceleration(self, g):
        g = [float(v) for v in g]
        if len(g) != 3 or not all(math.isfinite(v) for v in g):
            raise ValueError(f"gravity must be three finite numbers [m/s^2], got {g}")
        return [v / self.units.acceleration for v in g]

    def _face_rule(self, face, rule):
        try:
            return self._parse_face_rule(face, rule)
        except (IndexError, TypeError, ValueError) as e:
            if isinstance(e, ValueError) and str(e).startswith(f"boundary of face {face}"):
                raise
            raise ValueError(f"boundary of face {face}: rule {rule!r} is not a rule name or (name, value) "
                             f"with the value the rule needs ({e})") from None

    def _parse_face_rule(self, face, rule):
        if isinstance(rule, str):
            name, value = rule, None
        elif len(rule) == 2:
            name, value = rule
        else:
            raise ValueError(f"boundary of face {face}: rule {rule!r} must be a name or (name, value)")
        if name not in _FACE_TYPES:
            raise ValueError(f"boundary of face {face}: unknown rule {name!r}; "
                             f"rules are {sorted(_FACE_TYPES)}")
        velocity, density = (0.0, 0.0, 0.0), 1.0
        if name in ("moving_wall", "velocity_inlet"):
            if value is None or len(value) != 3:
                raise ValueError(f"boundary of face {face}: {name} needs a velocity (ux, uy, uz) [m/s]")
            velocity = tuple(float(v) / self.units.velocity for v in value)
        elif name == "pressure_outlet":
            if value is None:
                raise ValueError(f"boundary of face {face}: pressure_outlet needs a pressure [Pa]")
            density = float(self.units.density_of_pressure(float(value)))
        elif value is not None:
            raise ValueError(f"boundary of face {face}: {name} takes no value")
        return _core.FaceRule(_FACE_TYPES[name], velocity, density)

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

    def couple(self, subsamples=4):
        """A HydrodynamicCoupling of rigid bodies to this fluid (partially saturated
        cells, Noble & Torczynski 1998 with Holdych's weighting): add bodies with
        ``add_sphere(radius)`` / ``add_polyhedron(normals, offsets)``, then per
        exchange ``set_states(centres, orientations, velocities, angular_velocities)``
        (SI, world frame, quaternions w, x, y, z) and ``advance(steps)``; ``forces`` [N]
        and ``torques`` [N m, about the centres] are the means over those steps.
        ``subsamples`` chords per cell and axis integrate the solid fraction."""
        return _core.HydrodynamicCoupling(self.lattice, self.units, self.origin, int(subsamples))

    def momentum(self):
        """Fluid momentum [kg m/s]: the sum of c f over the fluid cells (covered cells included)."""
        scale = self.units.rho * self.units.dx ** 3 * self.units.velocity
        return np.array(self.lattice.total_momentum()) * scale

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
        self.write_vtk(vtk_dir, basename)
        done = 0
        while done < steps:
            chunk = min(vtk_every, steps - done)
            self.lattice.step(chunk)
            done += chunk
            self.write_vtk(vtk_dir, basename)

    def write_vtk(self, vtk_dir=None, basename="fluid"):
        """Write the current state as one .vti file of the ``<basename>.pvd``
        series in ``vtk_dir`` (default: the series written last, else "."). Each
        folder and basename keeps its own series (going back to one appends to
        it); a second call at the same step writes nothing more."""
        key = (os.path.abspath(str(vtk_dir)), basename) if vtk_dir is not None else self._series_key
        key = key or (os.path.abspath("."), basename)
        entry = self._series.setdefault(key, [None, None])
        if entry[0] is None:
            entry[0] = _core.VtkImageSeries(*key)
        if entry[1] != self.lattice.steps:
            _core.write_fluid_vtk(entry[0], self.lattice, self.units, self.origin)
            entry[1] = self.lattice.steps
        self._series_key = key
        return entry[0].pvd_path

    # -- fields (SI) ------------------------------------------------------
    def velocity(self):
        """Velocity [m/s], shape (3, nz, ny, nx)."""
        return self.lattice.velocity() * self.units.velocity

    def density(self):
        """Density [kg/m^3], shape (nz, ny, nx)."""
        return self.lattice.density() * self.units.rho

    def pressure(self):
        """Pressure relative to the reference state [Pa]: cs^2 (rho - rho0)."""
        return self.units.pressure_of_density(self.lattice.density())

    def eddy_viscosity(self):
        """WALE eddy viscosity [m^2/s] (les=True only)."""
        return self.lattice.eddy_viscosity() * self.units.viscosity

    def mass(self):
        """Fluid mass in the grid [kg]."""
        return self.lattice.total_mass() * self.units.rho * self.units.dx ** 3

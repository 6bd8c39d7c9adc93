"""Velocity inlets on part of a box face: a patch (rectangle, circle or
ellipse, or the whole face), a profile over it, a time factor (a ramp from
rest, an amplitude table) and an optional random fluctuation.

Given as the rule of a face in ``boundaries``::

    from rockscour import Fluid, Inlet, Circle
    jet = Inlet(velocity=(0, 0, -2.0), patch=Circle(centre=(0.2, 0.1), radius=0.02),
                profile="parabolic", ramp_time=0.05, outside="free_slip")
    fluid = Fluid((64, 32, 48), 5e-3, dt=1e-4, boundaries={"z+": jet, "x+": "outflow"})

Patch coordinates are the face's two other axes in metres, the lower-numbered
first (x face: (y, z); y face: (x, z); z face: (x, y)). A face cell belongs to
the patch when its centre lies inside. The profile is sampled once at the
face cells' centres; for a whole-face inlet (no patch) a built-in profile is
uniform along a periodic axis of the face.
"""
import math
import numbers

import numpy as np

from . import _core
from .parameters import _signature, choices, parameter_help

FACES = ("x-", "x+", "y-", "y+", "z-", "z+")
PROFILES = choices("inlet", "profile")
OUTSIDE_RULES = choices("inlet", "outside")


def _pair(value, name):
    try:
        a, b = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r} must be two numbers (face coordinates [m])") from None
    if not (math.isfinite(a) and math.isfinite(b)):
        raise ValueError(f"{name} = {value!r} must be finite")
    return a, b


class Rectangle:
    """Patch ``lo <= (a, b) <= hi`` in the face's coordinates [m]."""

    def __init__(self, lo, hi):
        self.lo, self.hi = _pair(lo, "Rectangle lo"), _pair(hi, "Rectangle hi")
        if not (self.hi[0] > self.lo[0] and self.hi[1] > self.lo[1]):
            raise ValueError(f"Rectangle: hi = {self.hi} must exceed lo = {self.lo} on both axes")

    def bounds(self):
        return self.lo, self.hi

    def normalised(self, a, b):
        """(s, t) in [-1, 1] across the patch, and the inside mask."""
        c = [(l + h) / 2 for l, h in zip(self.lo, self.hi)]
        r = [(h - l) / 2 for l, h in zip(self.lo, self.hi)]
        s, t = (a - c[0]) / r[0], (b - c[1]) / r[1]
        return s, t, (np.abs(s) <= 1) & (np.abs(t) <= 1)

    def __repr__(self):
        return f"Rectangle(lo={self.lo}, hi={self.hi})"


class Ellipse:
    """Patch ``((a - ca)/ra)^2 + ((b - cb)/rb)^2 <= 1`` [m]."""

    def __init__(self, centre, radii):
        self.centre = _pair(centre, "Ellipse centre")
        self.radii = _pair(radii, "Ellipse radii")
        if min(self.radii) <= 0:
            raise ValueError(f"Ellipse radii = {self.radii} must be > 0")

    def bounds(self):
        return ((self.centre[0] - self.radii[0], self.centre[1] - self.radii[1]),
                (self.centre[0] + self.radii[0], self.centre[1] + self.radii[1]))

    def normalised(self, a, b):
        s, t = (a - self.centre[0]) / self.radii[0], (b - self.centre[1]) / self.radii[1]
        return s, t, s * s + t * t <= 1

    def __repr__(self):
        return f"Ellipse(centre={self.centre}, radii={self.radii})"


class Circle(Ellipse):
    """A round nozzle: patch within ``radius`` of ``centre`` [m]."""

    def __init__(self, centre, radius):
        radius = float(radius)
        if not (math.isfinite(radius) and radius > 0):
            raise ValueError(f"Circle radius = {radius!r} must be finite and > 0")
        super().__init__(centre, (radius, radius))

    def __repr__(self):
        return f"Circle(centre={self.centre}, radius={self.radii[0]})"


def _number(value, name, low=None, high=None, low_open=False):
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value):
        raise ValueError(f"{name} = {value!r} must be a finite number")
    value = float(value)
    if low is not None and (value < low or (low_open and value == low)):
        raise ValueError(f"{name} = {value!r} must be {'>' if low_open else '>='} {low}")
    if high is not None and value > high:
        raise ValueError(f"{name} = {value!r} must be <= {high}")
    return value


class Inlet:
    """A velocity inlet on a face patch. Parameters (SI units; declared once, in
    pkg/lbm/InletParameters.hpp):

"""

    def __init__(self, velocity, patch=None, profile="uniform", exponent=7.0, outside="no_slip",
                 turbulence=0.0, correlation_time=None, ramp_time=0.0, amplitude=None, seed=0):
        def checked(name, value):
            return _core.check_parameter("inlet", name, value, f"Inlet {name}")

        self.velocity = checked("velocity", velocity)
        if patch is not None and not isinstance(patch, (Rectangle, Ellipse)):
            raise ValueError(f"Inlet patch = {patch!r} must be a Rectangle, Circle, Ellipse or None (whole face)")
        self.patch = patch
        if isinstance(profile, str):
            checked("profile", profile)
        elif not (callable(profile) or isinstance(profile, (list, tuple, np.ndarray))):
            raise ValueError(f"Inlet profile = {profile!r} must be one of {PROFILES}, an array or a callable")
        self.profile = profile
        self.exponent = checked("exponent", exponent)
        name = outside[0] if isinstance(outside, (tuple, list)) and outside else outside
        if not isinstance(name, str):
            raise ValueError(f"Inlet outside = {outside!r} must be a rule name, or ('pressure_outlet', p) or "
                             "('equilibrium_outlet', p)")
        checked("outside", name)
        self.outside = outside
        self.turbulence = checked("turbulence", turbulence)
        self.correlation_time = checked("correlation_time", correlation_time)
        self.ramp_time = checked("ramp_time", ramp_time)
        self.amplitude = None
        if amplitude is not None:
            try:
                times, values = (np.asarray(v, float) for v in amplitude)
            except (TypeError, ValueError):
                raise ValueError("Inlet amplitude must be a table (times [s], factors)") from None
            if times.ndim != 1 or times.shape != values.shape or times.size == 0:
                raise ValueError(f"Inlet amplitude: times {times.shape} and factors {values.shape} must be "
                                 "two 1-D arrays of one length")
            if not (np.isfinite(times).all() and np.isfinite(values).all()):
                raise ValueError("Inlet amplitude: times and factors must be finite")
            if (np.diff(times) <= 0).any():
                raise ValueError("Inlet amplitude: times must increase")
            self.amplitude = (times, values)
        self.seed = checked("seed", seed)

    def __repr__(self):
        return f"Inlet(velocity={self.velocity}, patch={self.patch!r}, profile={self.profile!r})"

    # -- what the face is outside the patch ------------------------------------
    def outside_face(self, face="?"):
        """The face's own rule (PhysicalFace) outside the patch, parsed as a face rule of
        ``boundaries`` is (so ('pressure_outlet', p) needs its p, 'no_slip' takes none)."""
        from .fluid import _face_rule  # fluid imports this module
        return _face_rule(face, self.outside)

    # -- the face cells ----------------------------------------------------------
    def face_velocity(self, fluid, face):
        """(velocity (n_b, n_a, 3) [m/s], inside (n_b, n_a) bool) at the face cells of ``face``."""
        where = f"boundaries: face {face} inlet"
        axis = FACES.index(face) // 2
        tangents = [a for a in range(3) if a != axis]
        dx, shape = fluid.units.dx, fluid.shape
        lows = [fluid.origin[t] for t in tangents]
        highs = [fluid.origin[t] + shape[t] * dx for t in tangents]
        centres = [fluid.origin[t] + (np.arange(shape[t]) + 0.5) * dx for t in tangents]
        b, a = np.meshgrid(centres[1], centres[0], indexing="ij")  # (n_b, n_a)
        periodic = [fluid.settings.face(2 * t).type == _core.FaceType.periodic for t in tangents]
        if self.patch is None:
            inside = np.ones(a.shape, bool)
            s = np.where(periodic[0], 0.0, (a - (lows[0] + highs[0]) / 2) / ((highs[0] - lows[0]) / 2))
            t = np.where(periodic[1], 0.0, (b - (lows[1] + highs[1]) / 2) / ((highs[1] - lows[1]) / 2))
            round_patch = False
        else:
            (plo, phi) = self.patch.bounds()
            axes = "xyz"
            for k in range(2):
                tol = 1e-9 * dx
                if plo[k] < lows[k] - tol or phi[k] > highs[k] + tol:
                    raise ValueError(
                        f"{where}: patch {self.patch!r} reaches {axes[tangents[k]]} = [{plo[k]:.6g}, {phi[k]:.6g}] m, "
                        f"outside the face's [{lows[k]:.6g}, {highs[k]:.6g}] m")
            s, t, inside = self.patch.normalised(a, b)
            round_patch = isinstance(self.patch, Ellipse)
            if not inside.any():
                raise ValueError(f"{where}: patch {self.patch!r} covers no face cell centre (cell size {dx} m)")
        u0 = np.array(self.velocity)
        if callable(self.profile) or not isinstance(self.profile, str):
            values = np.asarray(self.profile(a, b) if callable(self.profile) else self.profile, float)
            if values.shape == a.shape:
                velocity = values[..., None] * u0
            elif values.shape == a.shape + (3,):
                velocity = values
            else:
                raise ValueError(f"{where}: profile has shape {values.shape}, the face has {a.shape} cells "
                                 f"({'xyz'[tangents[1]]}, {'xyz'[tangents[0]]}): give "
                                 f"{a.shape} factors or {a.shape + (3,)} velocities [m/s]")
            if not np.isfinite(velocity).all():
                bad = np.argwhere(~np.isfinite(velocity).all(axis=-1))[0]
                raise ValueError(f"{where}: profile is not finite at face cell {tuple(int(i) for i in bad)}")
        else:
            if self.profile == "uniform":
                shape_factor = np.ones(a.shape)
            else:
                if round_patch:
                    r = np.sqrt(s * s + t * t)
                else:
                    r = None
                if self.profile == "parabolic":
                    shape_factor = (1 - r * r) if r is not None else (1 - s * s) * (1 - t * t)
                else:
                    k = 1.0 / self.exponent
                    shape_factor = (np.clip(1 - r, 0, None) ** k if r is not None
                                    else np.clip(1 - np.abs(s), 0, None) ** k * np.clip(1 - np.abs(t), 0, None) ** k)
            velocity = np.clip(shape_factor, 0, None)[..., None] * u0
        velocity = np.where(inside[..., None], velocity, 0.0)
        return velocity, inside

    def apply(self, fluid, face):
        """Put this inlet on ``face`` of ``fluid`` (a rockscour.Fluid)."""
        velocity, inside = self.face_velocity(fluid, face)
        units = fluid.units
        schedule = _core.InflowSchedule()
        schedule.ramp_steps = self.ramp_time / units.dt
        if self.amplitude is not None:
            schedule.table_steps = list(self.amplitude[0] / units.dt)
            schedule.table_values = list(self.amplitude[1])
        schedule.intensity = self.turbulence
        schedule.correlation_steps = max(1.0, (self.correlation_time or units.dt) / units.dt)
        schedule.seed = self.seed
        fluid.lattice.set_inflow_patch(FACES.index(face), (velocity / units.velocity).reshape(-1, 3),
                                       inside.reshape(-1).astype(np.uint8), schedule,
                                       f"boundaries: face {face} inlet")


Inlet.__doc__ += parameter_help("inlet", "python") + "\n"
Inlet.__init__.__signature__ = _signature("inlet", required=("velocity",))

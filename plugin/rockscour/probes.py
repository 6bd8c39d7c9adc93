"""Probes and running statistics of a Fluid, sampled on the device while it
steps (every ``every`` fluid steps) without copying the whole field.

    p = fluid.probe([(0.1, 0.05, 0.02)], every=10)           # points [m]
    line = fluid.probe_line((0, 0.05, 0.01), (0.4, 0.05, 0.01), 81, every=10)
    plane = fluid.probe_plane((0, 0, 0.01), (0.4, 0, 0), (0, 0.1, 0), (81, 21), every=50)
    stats = fluid.statistics(every=5)                          # mean and rms per cell
    fluid.run(2000)
    p.times, p.pressure, p.velocity                            # (samples,), (samples, points), (..., 3)
    p.to_csv("probe.csv"); plane.write_vtk("plane.vtp")
    stats.mean_velocity(), stats.rms_pressure()                # (3, nz, ny, nx), (nz, ny, nx)

Values are trilinear in the cell centres around each point, over its fluid
cells only (a point among solid cells only reads NaN). Pressure is relative
to the reference state, with the superposed hydrostatic part as in
Fluid.pressure().
"""
import csv

import numpy as np

from . import _core


def _pressure(fluid, rho, lattice_points):
    """Pressure [Pa] from lattice densities at lattice points, with the superposed
    hydrostatic part rho g_h.x (x from the grid's lower corner) as Fluid.pressure()."""
    u = fluid.units
    hydrostatic = (np.asarray(lattice_points) + 0.5) @ np.array(fluid.settings.hydrostatic_gravity)
    return u.pressure_of_density(rho) + hydrostatic * u.pressure


def _whole(value, name, low=1):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        raise ValueError(f"{name} = {value!r} must be a whole number >= {low}")
    return int(value)


class Probe:
    """Density, pressure and velocity at fixed points, one row per sample."""

    def __init__(self, fluid, points, every=1, name="probe"):
        self.fluid = fluid
        self.name = name
        every = _whole(every, f"{name}: every")
        points = np.asarray(points, float)
        if points.ndim == 1 and points.size == 3:
            points = points[None, :]
        if points.ndim != 2 or points.shape[1] != 3 or points.shape[0] == 0:
            raise ValueError(f"{name}: points must be an (n, 3) array of positions [m], got shape {points.shape}")
        self.points = points
        units, origin = fluid.units, np.array(fluid.origin)
        self._lattice_points = (points - origin) / units.dx - 0.5
        bad = ~np.isfinite(self._lattice_points).all(axis=1)
        if bad.any():
            raise ValueError(f"{name}: point {int(np.argmax(bad))} = {points[np.argmax(bad)].tolist()} is not finite")
        hi = np.array(fluid.shape) - 0.5
        outside = ((self._lattice_points < -0.5) | (self._lattice_points > hi)).any(axis=1)
        if outside.any():
            k = int(np.argmax(outside))
            box_hi = origin + np.array(fluid.shape) * units.dx
            raise ValueError(f"{name}: point {k} = {points[k].tolist()} m is outside the grid "
                             f"[{origin.tolist()}, {box_hi.tolist()}] m")
        self.core = _core.FluidProbe(fluid.lattice, self._lattice_points, every, name)
        fluid.lattice.attach(self.core)
        fluid.samplers.append(self)

    @property
    def every(self):
        return self.core.every

    def detach(self):
        """Stop sampling (the samples taken stay)."""
        self.fluid.lattice.detach(self.core)
        if self in self.fluid.samplers:
            self.fluid.samplers.remove(self)

    def clear(self):
        self.core.clear()

    def _convert(self, records):
        u = self.fluid.units
        rho = records[..., 0]
        return {"density": rho * u.rho, "pressure": _pressure(self.fluid, rho, self._lattice_points),
                "velocity": records[..., 1:4] * u.velocity}

    @property
    def steps(self):
        return np.asarray(self.core.steps)

    @property
    def times(self):
        """Fluid times [s] of the samples."""
        return self.steps * self.fluid.units.dt

    @property
    def density(self):
        return self._convert(self.core.records)["density"]

    @property
    def pressure(self):
        """(samples, points) [Pa]."""
        return self._convert(self.core.records)["pressure"]

    @property
    def velocity(self):
        """(samples, points, 3) [m/s]."""
        return self._convert(self.core.records)["velocity"]

    def now(self):
        """Density, pressure and velocity at the points at the current time (not kept)."""
        return self._convert(self.core.read(self.fluid.lattice))

    def to_csv(self, path):
        """One row per sample and point: step, time, point, x, y, z, p, ux, uy, uz, rho."""
        records = self._convert(self.core.records)
        with open(path, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["step", "time_s", "point", "x_m", "y_m", "z_m", "pressure_Pa", "ux_m_s", "uy_m_s",
                        "uz_m_s", "density_kg_m3"])
            for i, (step, time) in enumerate(zip(self.steps, self.times)):
                for k, x in enumerate(self.points):
                    w.writerow([int(step), f"{time:.9g}", k, *(f"{v:.9g}" for v in x),
                                f"{records['pressure'][i, k]:.9g}",
                                *(f"{v:.9g}" for v in records["velocity"][i, k]),
                                f"{records['density'][i, k]:.9g}"])
        return path

    def write_vtk(self, path, sample=-1):
        """The points with one sample's values (default: the last) as a ParaView .vtp file."""
        import vtk
        from vtk.util.numpy_support import numpy_to_vtk
        if not len(self.steps):
            raise ValueError(f"{self.name}: no samples yet (the fluid has not run {self.every} steps since)")
        records = self._convert(self.core.records[sample])
        poly = vtk.vtkPolyData()
        pts = vtk.vtkPoints()
        pts.SetData(numpy_to_vtk(np.ascontiguousarray(self.points), deep=True))
        poly.SetPoints(pts)
        verts = vtk.vtkCellArray()
        for k in range(len(self.points)):
            verts.InsertNextCell(1)
            verts.InsertCellPoint(k)
        poly.SetVerts(verts)
        for key in ("pressure", "density", "velocity"):
            arr = numpy_to_vtk(np.ascontiguousarray(records[key]), deep=True)
            arr.SetName(key)
            poly.GetPointData().AddArray(arr)
        writer = vtk.vtkXMLPolyDataWriter()
        writer.SetFileName(str(path))
        writer.SetInputData(poly)
        if not writer.Write():
            raise OSError(f"{self.name}: could not write {path}")
        return path


class Statistics:
    """Running mean and rms (standard deviation over the samples) of pressure
    and velocity in every cell, from the samples since it started or was reset."""

    def __init__(self, fluid, every=1, fused=True):
        self.fluid = fluid
        self.core = _core.FluidStatistics(fluid.lattice, _whole(every, "statistics: every"), bool(fused))
        fluid.lattice.attach(self.core)
        fluid.samplers.append(self)

    @property
    def every(self):
        return self.core.every

    @property
    def samples(self):
        return self.core.samples

    @property
    def window(self):
        """(first, last) fluid time [s] of the samples, or None before the first."""
        if not self.core.samples:
            return None
        dt = self.fluid.units.dt
        return self.core.first_step * dt, self.core.last_step * dt

    def reset(self):
        """Start a new window: the next sample is the first."""
        self.core.reset()

    def detach(self):
        self.fluid.lattice.detach(self.core)
        if self in self.fluid.samplers:
            self.fluid.samplers.remove(self)

    def _grid(self, values, components):
        nx, ny, nz = self.fluid.shape
        return values.reshape((components, nz, ny, nx) if components > 1 else (nz, ny, nx))

    def mean_pressure(self):
        """(nz, ny, nx) [Pa], with the superposed hydrostatic part as Fluid.pressure()."""
        u = self.fluid.units
        mean = self.core.mean()[0]
        return self._grid(mean * u.pressure, 1) + self.fluid.lattice.hydrostatic_pressure() * u.pressure

    def rms_pressure(self):
        return self._grid(self.core.rms()[0] * self.fluid.units.pressure, 1)

    def mean_velocity(self):
        """(3, nz, ny, nx) [m/s]."""
        return self._grid(self.core.mean()[1:] * self.fluid.units.velocity, 3)

    def rms_velocity(self):
        return self._grid(self.core.rms()[1:] * self.fluid.units.velocity, 3)


def _rotation(q):
    """Rotation matrix of a unit quaternion (w, x, y, z)."""
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def face_polygons(normals, offsets, vertices):
    """Per face plane n.x <= d of a convex polyhedron, its corners in order around
    the face (counter-clockwise seen from outside); (0, 3) for a plane without a face."""
    normals, offsets, vertices = (np.asarray(a, float) for a in (normals, offsets, vertices))
    scale = max(1.0, float(np.abs(vertices).max()))
    out = []
    for n, d in zip(normals, offsets):
        on = vertices[np.abs(vertices @ n - d) <= 1e-9 * scale]
        if len(on) < 3:
            out.append(np.zeros((0, 3)))
            continue
        centre = on.mean(axis=0)
        e1 = on[0] - centre
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(n, e1)
        angle = np.arctan2((on - centre) @ e2, (on - centre) @ e1)
        out.append(on[np.argsort(angle)])
    return out


def face_sample_points(normals, offsets, vertices, distance):
    """Per face of a convex polyhedron (world planes n.x <= d, its corners), the
    points where its pressure is read: the face centroid and the midpoints from
    it to each corner, moved ``distance`` [m] out along the normal (into the
    fluid, past the cells the body covers). Returns a list of (k, 3) arrays."""
    out = []
    for n, polygon in zip(np.asarray(normals, float), face_polygons(normals, offsets, vertices)):
        if not len(polygon):
            out.append(np.zeros((0, 3)))
            continue
        centre = polygon.mean(axis=0)
        out.append(np.vstack([centre, 0.5 * (centre + polygon)]) + distance * n)
    return out


class FacePressure:
    """Mean and rms (over the samples) of the pressure on each face of
    polyhedral bodies, the face's pressure being the mean over its sample points
    (face_sample_points, ``distance_cells`` cells out along the normal: outside
    the partially covered cells). ``sample(bodies)`` takes one sample; with a
    FluidEngine, ``water.facePressure(every)`` samples its coupled blocks.
    Results per body key: ``mean(key)``, ``rms(key)`` [Pa], one value per face
    (NaN for a face with no point in the grid); ``to_csv``, ``write_vtk`` (.vtp)."""

    def __init__(self, fluid, distance_cells=1.0):
        self.fluid = fluid
        self.distance = float(distance_cells) * fluid.units.dx
        self._stats = {}  # key -> [count (faces,), mean (faces,), m2 (faces,)]
        self._polygons = {}  # key -> the face polygons of the last sample (for write_vtk)
        self.samples = 0

    def sample(self, bodies):
        """bodies: iterable of (key, normals (m, 3), offsets (m,), vertices (k, 3)), world frame [m]."""
        fluid = self.fluid
        units, origin = fluid.units, np.array(fluid.origin)
        hi = np.array(fluid.shape) - 0.5
        entries, chunks = [], []
        for key, normals, offsets, vertices in bodies:
            faces = face_sample_points(normals, offsets, vertices, self.distance)
            self._polygons[key] = face_polygons(normals, offsets, vertices)
            for f, pts in enumerate(faces):
                lattice = (pts - origin) / units.dx - 0.5
                keep = ((lattice >= -0.5) & (lattice <= hi)).all(axis=1)
                entries.append((key, len(faces), f, int(keep.sum())))
                chunks.append(pts[keep])
        points = np.vstack([c for c in chunks if len(c)]) if any(len(c) for c in chunks) else np.zeros((0, 3))
        pressure = np.zeros(0)
        if len(points):  # a one-off read at this time, not attached to the stepping
            lattice = (points - origin) / units.dx - 0.5
            rho = _core.FluidProbe(fluid.lattice, lattice, 1, "face pressure").read(fluid.lattice)[:, 0]
            pressure = _pressure(fluid, rho, lattice)
        start = 0
        for key, count, f, k in entries:
            stats = self._stats.setdefault(key, [np.zeros(count), np.zeros(count), np.zeros(count)])
            if k:
                value = float(np.nanmean(pressure[start:start + k]))
                if np.isfinite(value):
                    n, mean, m2 = stats
                    n[f] += 1
                    delta = value - mean[f]
                    mean[f] += delta / n[f]
                    m2[f] += delta * (value - mean[f])
            start += k
        self.samples += 1

    def sample_block_system(self, system, rows=None, keys=None):
        """One sample of the blocks ``rows`` (default all) of a rockscour BlockSystem, keyed by
        ``keys`` (default the rows)."""
        rows = range(len(system)) if rows is None else rows
        keys = list(rows) if keys is None else keys
        positions, orientations = system.positions, system.orientations
        bodies = []
        for key, row in zip(keys, rows):
            normals, offsets = system.body_planes(row)
            rotation = _rotation(orientations[row])
            nw = np.asarray(normals) @ rotation.T
            bodies.append((key, nw, np.asarray(offsets) + nw @ positions[row], system.world_vertices(row)))
        self.sample(bodies)

    def keys(self):
        return list(self._stats)

    def mean(self, key):
        n, mean, _ = self._stats[key]
        return np.where(n > 0, mean, np.nan)

    def rms(self, key):
        n, _, m2 = self._stats[key]
        return np.where(n > 0, np.sqrt(m2 / np.maximum(n, 1)), np.nan)

    def write_vtk(self, path):
        """The faces (as at the last sample) with their mean and rms pressure [Pa] and the
        body key's index as cell data, one ParaView .vtp polygon per face (vtk_blocks.write_faces)."""
        from .vtk_blocks import write_faces
        corners, loops, fields = [], [], {"mean_pressure": [], "rms_pressure": [], "body": []}
        for index, key in enumerate(self._stats):
            kept = [(p, m, r) for p, m, r in zip(self._polygons[key], self.mean(key), self.rms(key)) if len(p)]
            corners.append(np.vstack([p for p, _, _ in kept]) if kept else np.zeros((0, 3)))
            starts = np.cumsum([0] + [len(p) for p, _, _ in kept])
            loops.append([list(range(a, a + len(p))) for a, (p, _, _) in zip(starts, kept)])
            for p, m, r in kept:
                fields["mean_pressure"].append(m), fields["rms_pressure"].append(r), fields["body"].append(index)
        write_faces(path, corners, loops, fields)
        return path

    def to_csv(self, path):
        with open(path, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["body", "face", "samples", "mean_pressure_Pa", "rms_pressure_Pa"])
            for key, (n, _, _) in self._stats.items():
                for face, (m, r) in enumerate(zip(self.mean(key), self.rms(key))):
                    w.writerow([key, face, int(n[face]), f"{m:.9g}", f"{r:.9g}"])
        return path

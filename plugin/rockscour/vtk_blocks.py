"""Polyhedral blocks for ParaView: one VTK unstructured grid of polyhedron
cells (.vtu, written by VTK's XML writer), and series of them (.pvd).
Used by :meth:`rockscour.rockmass.RockMass.write_vtk` and the examples."""
import os
import xml.sax.saxutils

import numpy as np


def _add_cell_arrays(data, fields, count, what):
    """Per-cell arrays (name -> count values, or (count, 3)) on a VTK data set."""
    from vtkmodules.util.numpy_support import numpy_to_vtk
    for name, values in fields.items():
        values = np.ascontiguousarray(values, dtype=float)
        if len(values) != count:
            raise ValueError(f"field {name!r} has {len(values)} values for {count} {what}")
        a = numpy_to_vtk(values, deep=True)
        a.SetName(name)
        data.GetCellData().AddArray(a)


def write_polyhedra(path, corners, faces, cell_fields=None):
    """Write blocks as polyhedron cells: ``corners[i]`` (k_i, 3) [m] and
    ``faces[i]`` (corner loops, counter-clockwise seen from outside) of block
    i; ``cell_fields``: name -> per-block values, (n,) or (n, 3)."""
    from vtkmodules.vtkCommonCore import vtkIdList, vtkPoints
    from vtkmodules.vtkCommonDataModel import VTK_POLYHEDRON, vtkUnstructuredGrid
    from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridWriter

    points, grid = vtkPoints(), vtkUnstructuredGrid()
    points.SetDataTypeToDouble()  # float32 corners would move faces by 1e-7 of the coordinates
    base = 0
    for c, loops in zip(corners, faces):
        for p in np.asarray(c, dtype=float):
            points.InsertNextPoint(*p)
        ids = vtkIdList()
        ids.InsertNextId(len(loops))
        for loop in loops:
            ids.InsertNextId(len(loop))
            for v in loop:
                ids.InsertNextId(base + int(v))
        grid.InsertNextCell(VTK_POLYHEDRON, ids)
        base += len(c)
    grid.SetPoints(points)
    _add_cell_arrays(grid, cell_fields or {}, len(corners), "blocks")
    w = vtkXMLUnstructuredGridWriter()
    w.SetFileName(str(path))
    w.SetInputData(grid)
    if not w.Write():
        raise OSError(f"VTK could not write {path}")


def write_faces(path, corners, faces, face_fields):
    """Write the blocks' faces as polygons (.vtp), with per-face data
    ``face_fields``: name -> one value per face, blocks in order."""
    from vtkmodules.vtkCommonCore import vtkPoints
    from vtkmodules.vtkCommonDataModel import vtkCellArray, vtkPolyData
    from vtkmodules.vtkIOXML import vtkXMLPolyDataWriter

    points, polys, surface = vtkPoints(), vtkCellArray(), vtkPolyData()
    points.SetDataTypeToDouble()
    base, count = 0, 0
    for c, loops in zip(corners, faces):
        for p in np.asarray(c, dtype=float):
            points.InsertNextPoint(*p)
        for loop in loops:
            polys.InsertNextCell(len(loop), [base + int(v) for v in loop])
            count += 1
        base += len(c)
    surface.SetPoints(points)
    surface.SetPolys(polys)
    _add_cell_arrays(surface, face_fields, count, "faces")
    w = vtkXMLPolyDataWriter()
    w.SetFileName(str(path))
    w.SetInputData(surface)
    if not w.Write():
        raise OSError(f"VTK could not write {path}")


class PolyhedraSeries:
    """A time series of :func:`write_polyhedra` files and the .pvd that
    ParaView opens as one animated data set."""

    def __init__(self, directory, name="blocks"):
        self.directory, self.name = str(directory), name
        os.makedirs(self.directory, exist_ok=True)
        self.entries = []

    def write(self, time, corners, faces, cell_fields=None):
        file = f"{self.name}_{len(self.entries):05d}.vtu"
        write_polyhedra(os.path.join(self.directory, file), corners, faces, cell_fields)
        self.entries.append((float(time), file))
        self._write_pvd()
        return os.path.join(self.directory, file)

    def _write_pvd(self):
        rows = "\n".join(f'    <DataSet timestep="{t!r}" part="0" file={xml.sax.saxutils.quoteattr(f)}/>'
                         for t, f in self.entries)
        text = ('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n  <Collection>\n'
                f"{rows}\n  </Collection>\n</VTKFile>\n")
        path = os.path.join(self.directory, f"{self.name}.pvd")
        with open(path + ".tmp", "w") as f:
            f.write(text)
        os.replace(path + ".tmp", path)

    @property
    def pvd(self):
        return os.path.join(self.directory, f"{self.name}.pvd")


__all__ = ["write_polyhedra", "write_faces", "PolyhedraSeries"]

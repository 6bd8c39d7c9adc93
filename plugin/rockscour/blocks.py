"""Polyhedral rock blocks in Python: shapes, walls and placement helpers for
:class:`rockscour._core.BlockSystem` (SI units throughout).

A block's pose is that of its body frame (centroid, principal axes); the
helpers here place blocks where their geometry was defined, so scripts can
think in corners and planes instead of principal frames.
"""
import math

import numpy as np

from . import _core

ConvexBlock = _core.ConvexBlock
BlockSystem = _core.BlockSystem
BlockDivergenceError = _core.BlockDivergenceError

_AXES = np.vstack([np.eye(3), -np.eye(3)])


def box(size_x, size_y, size_z, centre=(0.0, 0.0, 0.0)):
    """Rectangular block with edges along x, y, z [m], centred at ``centre``."""
    half = np.array([size_x, size_y, size_z], dtype=float) / 2
    c = np.asarray(centre, dtype=float)
    return ConvexBlock.from_planes(_AXES, list(half + c) + list(half - c))


def rotation_quaternion(axis, angle):
    """Quaternion (w, x, y, z) of a rotation by ``angle`` [rad] about ``axis``."""
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    return np.concatenate([[math.cos(angle / 2)], math.sin(angle / 2) * a])


def quaternion_product(p, q):
    """Hamilton product of quaternions (w, x, y, z); arrays (..., 4) broadcast."""
    p, q = np.asarray(p, dtype=float), np.asarray(q, dtype=float)
    w1, v1, w2, v2 = p[..., :1], p[..., 1:], q[..., :1], q[..., 1:]
    return np.concatenate([w1 * w2 - np.sum(v1 * v2, axis=-1, keepdims=True),
                           w1 * v2 + w2 * v1 + np.cross(v1, v2)], axis=-1)


def rotate(q, v):
    """Vectors v (..., 3) turned by unit quaternions q (..., 4) (w, x, y, z)."""
    q, v = np.asarray(q, dtype=float), np.asarray(v, dtype=float)
    w, u = q[..., :1], q[..., 1:]
    return v + 2 * np.cross(u, np.cross(u, v) + w * v)


def add_block(system, block, material, offset=(0.0, 0.0, 0.0), rotation=(1.0, 0.0, 0.0, 0.0),
              velocity=(0.0, 0.0, 0.0), angular_velocity=(0.0, 0.0, 0.0), fixed=False):
    """Add ``block`` (a ConvexBlock) as it was defined, then rotated by the
    quaternion ``rotation`` (w, x, y, z; normalised here, as the core does) about
    the origin of its defining frame and moved by ``offset`` [m]. Returns the
    block index."""
    position, orientation = system.defined_pose(block)
    rotation = np.asarray(rotation, dtype=float)
    norm = np.linalg.norm(rotation) if rotation.shape == (4,) else 0.0
    if not (np.isfinite(norm) and norm > 0):
        raise ValueError(f"rotation = {rotation.tolist()} must be a finite, non-zero quaternion (w, x, y, z)")
    rotation = rotation / norm
    position = rotate(rotation, np.asarray(position)) + np.asarray(offset, dtype=float)
    orientation = quaternion_product(rotation, np.asarray(orientation))
    shape = system.add_shape(block)
    return system.add_block(shape, material, position, orientation, velocity, angular_velocity, fixed)


def plane_slab(point, normal, extent, thickness=None):
    """ConvexBlock whose top face lies in the plane through ``point`` with
    outward ``normal``: a square slab of side ``extent`` [m] and
    ``thickness`` [m] (default extent / 10), in world coordinates."""
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n)
    t = extent / 10 if thickness is None else thickness
    slab = box(extent, extent, t, centre=(0.0, 0.0, -t / 2))
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(z, n)
    angle = math.atan2(np.linalg.norm(axis), z @ n)
    # (anti)parallel to z: any horizontal axis turns z onto n
    rotation = rotation_quaternion(axis if np.linalg.norm(axis) > 1e-15 else np.array([1.0, 0.0, 0.0]), angle)
    return ConvexBlock.from_vertices(rotate(rotation, slab.vertices) + np.asarray(point, dtype=float))


def box_wall_slabs(lo, hi, thickness, lid=False):
    """ConvexBlocks walling the box [lo, hi] [m]: floor and four sides (and a
    lid if asked), each ``thickness`` [m] thick, outside the box."""
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    size = hi - lo
    centre = (lo + hi) / 2
    slabs = []
    for axis in range(3):
        for side in (-1, 1):
            if axis == 2 and side == 1 and not lid:
                continue
            extent = size + 2 * thickness
            extent[axis] = thickness
            c = centre.copy()
            c[axis] = (lo if side < 0 else hi)[axis] + side * thickness / 2
            slabs.append(box(*extent, centre=c))
    return slabs


def plane_wall(system, material, point, normal, extent, thickness=None):
    """Fixed block :func:`plane_slab` added to ``system``. Returns its index."""
    return add_block(system, plane_slab(point, normal, extent, thickness), material, fixed=True)


def box_walls(system, material, lo, hi, thickness, lid=False):
    """Fixed blocks :func:`box_wall_slabs` added to ``system``. Returns their indices."""
    return [add_block(system, slab, material, fixed=True) for slab in box_wall_slabs(lo, hi, thickness, lid)]


def _save(system, path):
    """Save this system's state (blocks, contact history, materials, collider) to ``path``
    (HDF5, atomically); :meth:`restore` puts it back into a system built the same way."""
    from . import checkpoint
    return checkpoint.save(path, blocks=system)


def _restore(system, path):
    """Put back the state saved by :meth:`save` into this system, built as the saved one was
    (same shapes, materials and blocks in the same order): refused, naming what differs."""
    from . import checkpoint
    checkpoint.load(path, blocks=system)
    return system


BlockSystem.save = _save
BlockSystem.restore = _restore

__all__ = ["ConvexBlock", "BlockSystem", "BlockDivergenceError", "box", "rotation_quaternion",
           "quaternion_product", "rotate", "add_block", "plane_slab", "box_wall_slabs", "plane_wall", "box_walls"]

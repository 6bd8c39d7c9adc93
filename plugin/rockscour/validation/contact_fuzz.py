"""Exactly touching block pairs, the contacts a rock mass cut from joint sets
is made of, shared by tests/test_dem_exact_contact.py and bench/dem_contact_fuzz.py.

Each class puts two blocks so that they touch with no overlap beyond
round-off: face-face boxes (one slid along the other), a random hull and its
mirror image in one of its faces, a hull's lowest corner on a box's top face,
two cubes edge on edge (crossed). B is then moved along the contact normal by
``gap`` (a fraction of ``size``: +1e-12 apart, -1e-12 overlapping), the pair is
turned by a random rotation about the origin and moved to ``centre``.
"""
import time

import numpy as np

from .. import blocks

CLASSES = ("face-face boxes", "mirrored faces", "vertex on face", "edge on edge")
GAPS = (0.0, 1e-12, -1e-12)  # B moved along the contact normal by this x size
# Corners far from the origin are known only to ~eps |x| (1e-10 m at 1e6 m): the
# pair may start that far into each other, and be pushed apart by as much.
ROUND_OFF = 64 * np.finfo(float).eps
CUBE_CORNERS = np.array([[x, y, z] for x in (-.5, .5) for y in (-.5, .5) for z in (-.5, .5)])


def random_rotation(rng):
    q = rng.normal(size=4)
    return q / np.linalg.norm(q)


def random_hull(rng, radius, points=10):
    p = rng.normal(size=(points, 3))
    return radius * p / np.linalg.norm(p, axis=1)[:, None]


def mirrored(vertices, normal, distance):
    """``vertices`` mirrored in the plane normal . x = distance."""
    return vertices - 2 * np.outer(vertices @ normal - distance, normal)


def touching_vertices(kind, rng, size):
    """Corners (A, B) of one pair of class ``kind`` and the contact normal (A to B)."""
    up = np.array([0.0, 0.0, 1.0])
    if kind == "face-face boxes":
        e = size * rng.uniform(0.5, 2.0, 3)
        a = CUBE_CORNERS * e
        return a, a + np.array([rng.uniform(-0.3, 0.3) * e[0], 0.0, e[2]]), up
    if kind == "mirrored faces":
        a = blocks.ConvexBlock.from_vertices(random_hull(rng, size))
        face = int(rng.integers(len(a.normals)))
        v, n = np.asarray(a.vertices), np.asarray(a.normals[face])
        return v, mirrored(v, n, a.distances[face]), n
    if kind == "vertex on face":
        a = CUBE_CORNERS * (size * np.array([2.0, 2.0, 1.0]))
        b = blocks.rotate(random_rotation(rng), random_hull(rng, 0.5 * size))
        b[:, 2] += a[:, 2].max() - b[:, 2].min()  # its lowest corner on A's top face
        return a, b, up
    if kind == "edge on edge":
        turn = blocks.rotation_quaternion
        a = blocks.rotate(turn((1, 0, 0), np.pi / 4), CUBE_CORNERS * size)   # an edge along x on top
        b = blocks.rotate(turn((0, 1, 0), np.pi / 4), CUBE_CORNERS * size)   # an edge along y below
        b[:, 2] += a[:, 2].max() - b[:, 2].min()
        return a, b, up
    raise ValueError(f"kind = {kind!r}: one of {CLASSES}")


def pair_system(kind, rng, size=0.1, centre=(0.0, 0.0, 0.0), gap=0.0, solver=None):
    """A BlockSystem (no gravity) of one pair of class ``kind``, B moved by
    ``gap`` x size along the contact normal."""
    a, b, normal = touching_vertices(kind, rng, size)
    b = b + gap * size * normal
    q = random_rotation(rng)
    system = blocks.BlockSystem(gravity=(0.0, 0.0, 0.0), solver=solver or "dedicated")
    material = system.add_material()
    for corners in (a, b):
        block = blocks.ConvexBlock.from_vertices(blocks.rotate(q, corners) + np.asarray(centre, dtype=float))
        blocks.add_block(system, block, material)
    system.time_step = 0.5 * system.critical_time_step
    return system


def run(count, seed=0, sizes=(0.1, 0.1), centres=((0.0, 0.0, 0.0),), steps=1, solver=None):
    """Step ``count`` pairs (classes in turn, then the gaps of GAPS, then the
    centres; sizes log-uniform in ``sizes``): per class the pairs refused at
    set-up, that raised or turned non-finite, or that moved by more than 1e-9
    of their size (no gravity: a pair at most 1e-12 of its size into each
    other has no reason to) plus the rounding of their coordinates
    (ROUND_OFF |centre|), the first message, and the time."""
    rng = np.random.default_rng(seed)
    tally = {kind: {"pairs": 0, "refused": 0, "non_finite": 0, "moved": 0} for kind in CLASSES}
    first = None
    start = time.perf_counter()
    for k in range(count):
        kind = CLASSES[k % len(CLASSES)]
        size = float(np.exp(rng.uniform(np.log(sizes[0]), np.log(sizes[1]))))
        gap = GAPS[(k // len(CLASSES)) % len(GAPS)]
        centre = centres[(k // (len(CLASSES) * len(GAPS))) % len(centres)]
        t = tally[kind]
        t["pairs"] += 1
        try:
            system = pair_system(kind, rng, size, centre, gap, solver)
        except ValueError as e:  # a shape refused at set-up
            t["refused"] += 1
            first = first or f"{kind}, gap {gap:g}, size {size:.3g} m at {centre}: {e}"
            continue
        before = system.positions.copy()
        try:
            system.step(steps)
        except (ValueError, RuntimeError) as e:  # a NaN caught by a check is still a NaN
            t["non_finite"] += 1
            first = first or f"{kind}, gap {gap:g}, size {size:.3g} m at {centre}: {e}"
            continue
        contacts = system.contacts()
        if not (np.isfinite(system.positions).all() and all(
                np.isfinite(np.asarray(v, dtype=float)).all() for name, v in contacts.items() if name != "blocks")):
            t["non_finite"] += 1
            first = first or f"{kind}, gap {gap:g}, size {size:.3g} m at {centre}: non-finite state"
        elif np.abs(system.positions - before).max() > 1e-9 * size + ROUND_OFF * np.abs(centre).max():
            t["moved"] += 1
            first = first or f"{kind}, gap {gap:g}, size {size:.3g} m at {centre}: moved " \
                              f"{np.abs(system.positions - before).max():.3g} m"
    return {"classes": tally, "first": first, "seconds": time.perf_counter() - start, "pairs": count}

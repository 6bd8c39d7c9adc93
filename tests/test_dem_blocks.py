"""Convex polyhedral blocks (pkg/dem/ConvexBlock): exact mass properties
against analytic values and an independent formula, frame invariance, and
refusal of open, redundant, non-convex and degenerate definitions."""
import numpy as np
import pytest

from rockscour import _core, blocks
from helpers_errors import refused

Block = _core.ConvexBlock
AXES = np.vstack([np.eye(3), -np.eye(3)])


def box(a, b, c):
    return Block.from_planes(AXES, [a / 2, b / 2, c / 2, a / 2, b / 2, c / 2])


def random_rotation(rng):
    q, r = np.linalg.qr(rng.standard_normal((3, 3)))
    q *= np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def test_box_mass_properties():
    a, b, c = 2.0, 1.0, 0.5
    blk = box(a, b, c)
    V = a * b * c
    print("box volume", blk.volume, "inertia", np.diag(blk.inertia))
    assert blk.volume == pytest.approx(V, rel=1e-14)
    expected = V / 12 * np.array([b * b + c * c, a * a + c * c, a * a + b * b])
    assert np.allclose(np.diag(blk.inertia), expected, rtol=1e-13)
    assert np.abs(blk.inertia - np.diag(np.diag(blk.inertia))).max() < 1e-15
    assert np.allclose(blk.principal_moments, np.sort(expected), rtol=1e-13)
    assert len(blk.vertices) == 8 and all(len(f) == 4 for f in blk.faces)


def test_tetrahedron_from_vertices():
    blk = Block.from_vertices(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]]))
    print("tetrahedron volume", blk.volume, "centroid", blk.centroid)
    assert blk.volume == pytest.approx(1 / 6, rel=1e-14)
    assert np.allclose(blk.centroid, 0.25, rtol=1e-14)
    # int x^2 = 1/60, int xy = 1/120 about the origin; shifted to the centroid:
    expected = np.full((3, 3), 1 / 480.0) + np.eye(3) * (1 / 80.0 - 1 / 480.0)
    assert np.allclose(blk.inertia, expected, rtol=1e-12)


def test_random_polytopes_agree_with_divergence_theorem_and_vertex_path():
    rng = np.random.default_rng(4)
    for trial in range(20):
        normals = np.vstack([AXES, rng.standard_normal((8, 3))])  # the axes keep it closed
        normals /= np.linalg.norm(normals, axis=1)[:, None]
        blk = Block.from_planes(normals, rng.uniform(0.5, 1.5, 14), drop_redundant=True)
        # V = (1/3) sum over faces of distance * area (origin inside)
        volume = 0.0
        for n, d, face in zip(blk.normals, blk.distances, blk.faces):
            p = blk.vertices[face]
            area = 0.5 * np.dot(n, np.sum(np.cross(p, np.roll(p, -1, axis=0)), axis=0))
            volume += d * area / 3
        again = Block.from_vertices(blk.vertices)
        assert blk.volume == pytest.approx(volume, rel=1e-12)
        assert again.volume == pytest.approx(blk.volume, rel=1e-12)
        assert np.allclose(again.inertia, blk.inertia, rtol=1e-10, atol=1e-14)
    print("20 random polytopes: volume matches the divergence theorem and the hull of the corners")


def test_rigid_motion_leaves_mass_properties_invariant():
    rng = np.random.default_rng(9)
    normals = np.vstack([AXES, rng.standard_normal((10, 3))])
    base = Block.from_planes(normals, rng.uniform(0.5, 1.5, 16) * np.linalg.norm(normals, axis=1),
                             drop_redundant=True)
    R, t = random_rotation(rng), np.array([3.0, -2.0, 7.5])
    moved = Block.from_vertices(base.vertices @ R.T + t)
    assert moved.volume == pytest.approx(base.volume, rel=1e-12)
    assert np.allclose(moved.centroid, R @ base.centroid + t, atol=1e-12)
    assert np.allclose(moved.inertia, R @ base.inertia @ R.T, rtol=1e-10, atol=1e-13)
    assert np.allclose(moved.principal_moments, base.principal_moments, rtol=1e-10)
    axes = moved.principal_axes
    assert np.linalg.det(axes) == pytest.approx(1.0, abs=1e-12)
    assert np.allclose(axes.T @ moved.inertia @ axes, np.diag(moved.principal_moments), atol=1e-12)


def test_distances_from_centroid():
    blk = Block.from_vertices(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]]) + 5.0)
    d = np.array(blk.distances_from_centroid)
    assert np.all(d > 0)
    assert np.allclose(blk.normals @ blk.centroid + d, blk.distances, rtol=1e-14)


def test_pyramid_apex_shared_by_four_faces():
    s = 1 / np.sqrt(2)
    normals = np.array([[s, 0, s], [-s, 0, s], [0, s, s], [0, -s, s], [0, 0, -1.0]])
    blk = Block.from_planes(normals, [0, 0, 0, 0, 1.0])  # apex at origin, base z = -1
    assert len(blk.vertices) == 5
    assert blk.volume == pytest.approx(4 / 3, rel=1e-13)  # base 2x2, height 1


def test_hull_of_many_vertices_is_exact_and_order_free():
    """A prism on a regular 31-gon (62 vertices, 33 faces): volume and inertia
    against the analytic values, the same block whatever the vertex order."""
    n, R, h = 31, 0.7, 0.4
    t = 2 * np.pi * np.arange(n) / n
    ring = np.stack([R * np.cos(t), R * np.sin(t)], axis=1)
    points = np.vstack([np.c_[ring, np.zeros(n)], np.c_[ring, np.full(n, h)]]) + (3.0, -2.0, 1.0)
    area = 0.5 * n * R * R * np.sin(2 * np.pi / n)
    Izz = area * h * R * R * (2 + np.cos(2 * np.pi / n)) / 6  # polar moment of a regular polygon, times h
    for order in (np.arange(2 * n), np.random.default_rng(3).permutation(2 * n)):
        blk = Block.from_vertices(points[order])
        print("31-gon prism: faces", len(blk.normals), "volume", blk.volume, "exact", area * h,
              "I_zz", blk.inertia[2, 2], "exact", Izz)
        assert len(blk.normals) == n + 2 and len(blk.vertices) == 2 * n
        assert blk.volume == pytest.approx(area * h, rel=1e-13)
        assert blk.inertia[2, 2] == pytest.approx(Izz, rel=1e-12)
        assert np.allclose(blk.centroid, (3.0, -2.0, 1.0 + h / 2), atol=1e-14)


def test_too_many_faces_are_refused_at_once():
    """Points on a sphere: their hull has about 2n faces, more than the 64 a
    block may have. Refused when built, naming both counts (it used to take
    minutes for 400 points and fail only at add_block)."""
    rng = np.random.default_rng(4)
    for n in (40, 400, 4000):
        p = rng.normal(size=(n, 3))
        p /= np.linalg.norm(p, axis=1)[:, None]
        message = refused(lambda: Block.from_vertices(p), f"the {n} vertices has", "at most 64")
        assert int(message.split(" faces;")[0].split()[-1]) > 64
    # the plane route: more than 64 planes refused before the corners are searched
    t = 2 * np.pi * np.arange(70) / 70
    side = np.c_[np.cos(t), np.sin(t), np.zeros(70)]
    normals = np.vstack([side, [[0, 0, 1], [0, 0, -1]]])
    refused(lambda: Block.from_planes(normals, [1.0] * 72), "72 face planes given", "at most 64")
    refused(lambda: Block.from_planes(normals, [1.0] * 72, drop_redundant=True), "72 faces", "at most 64")
    refused(lambda: Block.from_planes(np.tile(normals, (4, 1)), [1.0] * 288, drop_redundant=True),
            "288 face planes", "at most 256")


def test_bad_definitions_are_refused_with_the_culprit_named():
    refused(lambda: Block.from_planes(AXES[:5], [0.5] * 5), "open", "(0, 0, -1)")
    refused(lambda: Block.from_planes(np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0.0]]),
                                      [1.0] * 4), "open")  # a prism: unbounded along z
    refused(lambda: Block.from_planes(np.vstack([AXES, [[1, 1, 0]]]), [0.5] * 6 + [5.0]),
            "plane(s) 6", "redundant", "drop_redundant")
    kept = Block.from_planes(np.vstack([AXES, [[1, 1, 0]]]), [0.5] * 6 + [5.0], drop_redundant=True)
    assert kept.volume == pytest.approx(1.0) and len(kept.normals) == 6
    cube = box(1, 1, 1).vertices
    refused(lambda: Block.from_vertices(np.vstack([cube, [[0.1, 0.0, 0.2]]])), "vertex 8",
            "not convex")
    refused(lambda: Block.from_vertices(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0.0]])),
            "coplanar")
    refused(lambda: Block.from_vertices(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0.0]])), "at least 4")
    refused(lambda: Block.from_vertices(np.vstack([cube, cube[:1]])), "coincide")
    refused(lambda: Block.from_planes(np.vstack([AXES[:2], [[np.nan, 0, 1]], AXES[3:]]), [0.5] * 6),
            "plane 2")
    refused(lambda: Block.from_planes(AXES, [0.5] * 5), "6 normals but 5 distances")
    # inconsistent planes: x <= -1 and -x <= -1 (x >= 1) leave nothing
    refused(lambda: Block.from_planes(AXES, [-1, 0.5, 0.5, -1, 0.5, 0.5]), "no volume")


def test_rotation_that_is_not_unit_is_normalised():
    """add_block's rotation (1, 1, 0, 0) is the quarter turn about x, as the core
    reads it: the block lands where the unit quaternion puts it (it landed at
    (0, -1, 2) for a centroid at (0, 0, 1) before), and a zero or non-finite
    quaternion is refused by name."""
    placed = []
    for q in ((1.0, 1.0, 0.0, 0.0), (2 ** -0.5, 2 ** -0.5, 0.0, 0.0)):
        system = blocks.BlockSystem()
        k = blocks.add_block(system, blocks.box(.1, .1, .1, centre=(0, 0, 1)), system.add_material(), rotation=q)
        placed.append(system.positions[k].copy())
    assert np.abs(placed[0] - [0, -1, 0]).max() < 1e-12
    assert np.abs(placed[0] - placed[1]).max() < 1e-15
    for q in ((0, 0, 0, 0), (np.nan, 1, 0, 0), (1, 0, 0)):
        with pytest.raises(ValueError, match="rotation"):
            blocks.add_block(blocks.BlockSystem(), blocks.box(.1, .1, .1), 0, rotation=q)


def test_the_same_corners_in_any_order_give_the_same_block_bit_for_bit():
    """YADE lists a Polyhedra's corners in an order that changes from run to run;
    the block built from them (planes, corners, mass properties) must not change."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        p = rng.normal(size=(12, 3))
        corners = 0.05 * p / np.linalg.norm(p, axis=1)[:, None] + rng.uniform(-1, 1, 3)
        a = Block.from_vertices(corners)
        b = Block.from_vertices(corners[rng.permutation(len(corners))])
        for name in ("normals", "distances", "vertices", "centroid", "inertia"):
            assert np.array_equal(np.asarray(getattr(a, name)), np.asarray(getattr(b, name))), name
        assert a.volume == b.volume

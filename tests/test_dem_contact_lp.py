"""Contact detection between convex blocks by linear programming
(pkg/dem/OverlapLp, Boon et al. 2012): minimise s subject to a_i . x - b_i <= s
over the planes of both blocks; s* < 0 overlap, 0 touching, > 0 apart.

* The dedicated solver agrees with GLPK (the reference) on >= 1e4 random pairs
  and on explicit degenerate families (face-face with parallel and coplanar
  overlapping faces, crossed edges, vertex on face, exactly touching, barely
  separated and barely overlapping, identical and nested blocks), several of
  them with a clearance known in closed form.
* The LP agrees with an exact polyhedron intersection (ConvexBlock of A and B):
  overlap <=> the intersection has volume; the ball of radius -s* at x* fits
  and obeys the volume and inradius bounds; the analytic centre lies strictly
  inside both blocks and inside the intersection's corners' hull.
* Analytic centre: closed-form cases, symmetry, translation invariance,
  convergence.
* Warm starts give the cold answer along trajectories and with invalid bases.
* Errors name the parameter.
All pairs are solved in C++ by _bench.overlap_lp_batch (the benchmark module).
"""
import math

import numpy as np
import pytest

from rockscour import _bench, _core
from helpers_errors import refused

Block = _core.ConvexBlock
AXES = np.vstack([np.eye(3), -np.eye(3)])

CLEARANCE_TOL = 1e-9  # |s_dedicated - s_glpk| <= CLEARANCE_TOL * size
TOUCH_TOL = 1e-11     # |s| <= TOUCH_TOL * size counts as touching (gaps of the families: >= 3e-10 size)
EXPECTED_TOL = 1e-11  # closed-form clearances of the degenerate families, * size
MIN_RANDOM_PAIRS = 10_000


# --------------------------------------------------------------------------- geometry helpers

def random_rotation(rng):
    q, r = np.linalg.qr(rng.standard_normal((3, 3)))
    q *= np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def axis_rotation(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k


def rotation_taking(u, v):
    """A rotation taking unit vector u to unit vector v (not antiparallel)."""
    axis = np.cross(u, v)
    s, c = np.linalg.norm(axis), float(np.dot(u, v))
    return axis_rotation(axis, math.atan2(s, c)) if s > 1e-15 else np.eye(3)


def unit(rng):
    v = rng.standard_normal(3)
    return v / np.linalg.norm(v)


class Shape:
    """Planes n . x <= d and corners in the body frame (origin at the centroid)."""

    def __init__(self, normals, offsets, vertices):
        self.normals = np.asarray(normals, float)
        self.offsets = np.asarray(offsets, float)
        self.vertices = np.asarray(vertices, float)
        self.radius = float(np.linalg.norm(self.vertices, axis=1).max())

    @staticmethod
    def of_block(blk):
        return Shape(blk.normals, blk.distances_from_centroid, blk.vertices - blk.centroid)

    def scaled(self, factor):
        return Shape(self.normals, self.offsets * factor, self.vertices * factor)

    def placed(self, rotation, centre):
        """World-frame planes for the pose x = rotation @ body + centre."""
        n = self.normals @ rotation.T
        return n, self.offsets + n @ centre


def box_shape(dims):
    dims = np.asarray(dims, float)
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * dims / 2
    return Shape(AXES, np.concatenate([dims / 2, dims / 2]), corners)


def random_plane_shape(rng, extra):
    normals = np.vstack([AXES, rng.standard_normal((extra, 3))])  # the axes keep it closed
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    return Shape.of_block(Block.from_planes(normals, rng.uniform(0.35, 0.65, len(normals)), drop_redundant=True))


def random_hull_shape(rng, points):
    for _ in range(20):
        p = rng.standard_normal((points, 3))
        p /= np.linalg.norm(p, axis=1)[:, None]
        try:
            return Shape.of_block(Block.from_vertices(p * rng.uniform(0.3, 0.7, 3)))
        except ValueError:
            continue
    raise RuntimeError("no hull")


def shape_pool(rng):
    pool = [box_shape(rng.uniform(0.4, 1.2, 3)) for _ in range(40)]
    pool += [random_plane_shape(rng, int(rng.integers(2, 30))) for _ in range(60)]
    pool += [random_hull_shape(rng, int(rng.integers(5, 31))) for _ in range(60)]
    return pool


class PairSet:
    """Pairs stacked for _bench.overlap_lp_batch, with a size, a family name and
    (where known in closed form) the expected clearance of each pair."""

    def __init__(self):
        self.normals, self.offsets, self.counts = [], [], []
        self.size, self.family, self.expected = [], [], []

    def add(self, family, a, b, size, expected=math.nan):
        (na, ba), (nb, bb) = a, b
        self.normals += [na, nb]
        self.offsets += [ba, bb]
        self.counts.append((len(ba), len(bb)))
        self.size.append(size)
        self.family.append(family)
        self.expected.append(expected)

    def planes(self, k):
        return self.normals[2 * k], self.offsets[2 * k], self.normals[2 * k + 1], self.offsets[2 * k + 1]

    def arrays(self):
        return np.vstack(self.normals), np.concatenate(self.offsets), np.array(self.counts, dtype=np.int64)

    def __len__(self):
        return len(self.counts)


def add_random_pairs(rng, pairs, pool, count, family="random"):
    """Random shapes, rotations, scales 1e-2..1e2 and positions up to 10 sizes
    from the origin; centre distance 0..1.2 (r_A + r_B): overlaps and gaps."""
    for _ in range(count):
        sa, sb = pool[rng.integers(len(pool))], pool[rng.integers(len(pool))]
        scale = 10 ** rng.uniform(-2, 2)
        sa, sb = sa.scaled(scale), sb.scaled(scale * rng.uniform(0.5, 2))
        reach = sa.radius + sb.radius
        ca = rng.uniform(-10, 10, 3) * reach
        cb = ca + unit(rng) * rng.uniform(0, 1.2) * reach
        pairs.add(family, sa.placed(random_rotation(rng), ca), sb.placed(random_rotation(rng), cb),
                  max(sa.radius, sb.radius))


def add_degenerate_pairs(rng, pairs, per_family=300):
    """Families with many active constraints at the optimum. Each pair is built
    in a frame, then both blocks get the same random rotation and translation.
    gap g: face-face s* = g/2, crossed edges g/(2 sqrt 2), vertex-face
    g/(1 + sqrt 3) (valid while |g| is small against the contact's extent)."""

    def gaps(size):
        return [0.0, 1e-9 * size, -1e-9 * size, rng.uniform(0.01, 0.2) * size, -rng.uniform(0.01, 0.1) * size]

    def common_pose(size):
        return random_rotation(rng), rng.uniform(-5, 5, 3) * size

    for k in range(per_family):
        g_index = k % 5
        # face-face: parallel faces, coplanar overlapping faces (g = 0), sometimes fully
        # coincident side faces (duplicated planes)
        a, b = box_shape(rng.uniform(0.5, 1.5, 3)), box_shape(rng.uniform(0.5, 1.5, 3))
        size = max(a.radius, b.radius)
        g = gaps(size)[g_index]
        lateral = np.zeros(2) if k % 3 == 0 else rng.uniform(-0.2, 0.2, 2) * size
        if k % 3 == 0:
            b = box_shape([b.offsets[0] * 2, a.offsets[1] * 2, a.offsets[2] * 2])
        offset = np.array([a.offsets[0] + b.offsets[0] + g, *lateral])
        Q, T = common_pose(size)
        pairs.add("face-face", a.placed(Q, T), b.placed(Q, T + Q @ offset), size, g / 2)

        # crossed edges: A turned 45 deg about x (top edge along x), B 45 deg about y
        # (bottom edge along y); the edges cross inside both of their lengths
        a, b = box_shape(rng.uniform(0.5, 1.5, 3)), box_shape(rng.uniform(0.5, 1.5, 3))
        size = max(a.radius, b.radius)
        g = gaps(size)[g_index]
        RA, RB = axis_rotation([1, 0, 0], math.pi / 4), axis_rotation([0, 1, 0], math.pi / 4)
        (ax, ay, az), (bx, by, bz) = a.offsets[:3], b.offsets[:3]  # half-widths
        top_a, edge_a_y = (ay + az) / math.sqrt(2), (ay - az) / math.sqrt(2)
        bottom_b, edge_b_x = (bx + bz) / math.sqrt(2), (bx - bz) / math.sqrt(2)
        offset = np.array([rng.uniform(-0.5, 0.5) * ax - edge_b_x, edge_a_y + rng.uniform(-0.5, 0.5) * by,
                           top_a + g + bottom_b])
        Q, T = common_pose(size)
        pairs.add("edge-edge", a.placed(Q @ RA, T), b.placed(Q @ RB, T + Q @ offset), size,
                  g / (2 * math.sqrt(2)))

        # vertex on face: cube B with its diagonal pointing down onto A's top face
        a, side = box_shape(rng.uniform(0.8, 1.5, 3)), rng.uniform(0.3, 0.8)
        b = box_shape([side] * 3)
        size = max(a.radius, b.radius)
        g = gaps(size)[g_index]
        RB = rotation_taking(np.ones(3) / math.sqrt(3), np.array([0.0, 0.0, -1.0]))
        offset = np.array([*(rng.uniform(-0.3, 0.3, 2) * a.offsets[:2]), a.offsets[2] + g + side * math.sqrt(3) / 2])
        Q, T = common_pose(size)
        pairs.add("vertex-face", a.placed(Q, T), b.placed(Q @ RB, T + Q @ offset), size, g / (1 + math.sqrt(3)))

        # exactly touching in exact arithmetic: unit cubes side by side (face, edge or
        # corner contact), offsets multiples of 1/8, no rotation
        shift = rng.integers(-7, 8, 2) / 8.0
        touch = [np.array([1.0, *shift]), np.array([1.0, 1.0, shift[0]]), np.array([1.0, 1.0, 1.0])][k % 3]
        cube = box_shape([1.0, 1.0, 1.0])
        base = rng.integers(-16, 17, 3) / 4.0
        pairs.add("touching", cube.placed(np.eye(3), base), cube.placed(np.eye(3), base + touch), cube.radius, 0.0)

    pool = [random_plane_shape(rng, int(rng.integers(2, 20))) for _ in range(20)]
    pool += [random_hull_shape(rng, int(rng.integers(5, 20))) for _ in range(20)]
    for k in range(per_family):
        s = pool[k % len(pool)]
        R, c = random_rotation(rng), rng.uniform(-5, 5, 3)
        # identical blocks: every plane twice
        pairs.add("identical", s.placed(R, c), s.placed(R, c), s.radius)
        # nested: a small block deep inside
        inner = pool[(k * 7 + 3) % len(pool)].scaled(0.1)
        pairs.add("nested", s.placed(R, c), inner.placed(random_rotation(rng), c), s.radius)


def classify(s, size):
    """-1 overlap, 0 touching, +1 separated (|s| <= TOUCH_TOL * size: touching)."""
    s, size = np.asarray(s), np.asarray(size)
    return np.where(s < -TOUCH_TOL * size, -1, np.where(s > TOUCH_TOL * size, 1, 0))


def max_slack_violation(na, ba, nb, bb, x):
    return max((na @ x - ba).max(), (nb @ x - bb).max())


def min_slack(na, ba, nb, bb, x):
    return min((ba - na @ x).min(), (bb - nb @ x).min())


def exact_intersection(na, ba, nb, bb):
    """A and B as one ConvexBlock, or (None, message) when it has no volume.
    Planes with identical normals are merged first (the tighter kept; exact):
    ConvexBlock refuses coincident parallel planes."""
    tight = {}
    for n, d in zip(np.vstack([na, nb]), np.concatenate([ba, bb])):
        key = tuple(n)
        tight[key] = min(d, tight.get(key, math.inf))
    normals = np.array(list(tight.keys()))
    try:
        return Block.from_planes(normals, np.array(list(tight.values())), drop_redundant=True), None
    except ValueError as e:
        return None, str(e)


EMPTY_MESSAGES = ("enclose no volume", "zero volume")


def surface_area(blk):
    v = blk.vertices
    return sum(0.5 * np.linalg.norm(np.sum(np.cross(v[f], np.roll(v[f], -1, axis=0)), axis=0)) for f in blk.faces)


# --------------------------------------------------------------------------- shared data

@pytest.fixture(scope="module")
def solved():
    """>= 1e4 random pairs + the degenerate families, solved by both solvers (and
    the analytic centre of the overlaps) in one batch call."""
    rng = np.random.default_rng(2012)
    pairs = PairSet()
    add_random_pairs(rng, pairs, shape_pool(rng), MIN_RANDOM_PAIRS)
    add_degenerate_pairs(rng, pairs)
    normals, offsets, counts = pairs.arrays()
    before = _bench.overlap_lp_fallback_count()
    out = _bench.overlap_lp_batch(normals, offsets, counts, analytic_centre=True)
    out["fallbacks_total"] = _bench.overlap_lp_fallback_count() - before
    return pairs, out


# --------------------------------------------------------------------------- dedicated vs GLPK

def test_dedicated_agrees_with_glpk_on_random_and_degenerate_pairs(solved):
    pairs, out = solved
    size = np.array(pairs.size)
    family = np.array(pairs.family)
    s_d, s_g = out["clearance_dedicated"], out["clearance_glpk"]
    assert out["pairs"] == len(pairs) and np.isfinite(s_d).all() and np.isfinite(s_g).all()
    discrepancy = np.abs(s_d - s_g) / size
    # The dedicated point is optimal by GLPK's measure, GLPK's point by its own.
    point_d = np.abs(out["objective_dedicated"] - s_g) / size
    point_g = np.abs(out["objective_glpk"] - s_g) / size
    cls_d, cls_g = classify(s_d, size), classify(s_g, size)
    random = family == "random"
    print(f"\n{len(pairs)} pairs ({random.sum()} random, {(~random).sum()} degenerate); "
          f"fallbacks to GLPK: {out['fallbacks']}")
    print(f"random pairs: {np.mean(cls_g[random] == -1):.1%} overlapping, {np.mean(cls_g[random] == 1):.1%} apart; "
          f"planes per pair {pairs.arrays()[2].sum(axis=1).min()}..{pairs.arrays()[2].sum(axis=1).max()}")
    print(f"{'family':<12} {'pairs':>6} {'max|s_ded-s_glpk|/size':>24} {'max obj err/size':>17} "
          f"{'overlap/touch/apart':>20} {'pivots mean/max':>16}")
    for name in dict.fromkeys(pairs.family):
        sel = family == name
        counts = [int(np.sum(cls_g[sel] == c)) for c in (-1, 0, 1)]
        it = out["iterations_dedicated"][sel]
        print(f"{name:<12} {sel.sum():>6} {discrepancy[sel].max():>24.2e} "
              f"{max(point_d[sel].max(), point_g[sel].max()):>17.2e} {str(counts):>20} "
              f"{it.mean():>9.2f}/{it.max():<6}")
    print(f"all: max |s_ded - s_glpk| / size = {discrepancy.max():.2e} (tolerance {CLEARANCE_TOL:g}); "
          f"classification disagreements: {int(np.sum(cls_d != cls_g))}")
    assert random.sum() >= MIN_RANDOM_PAIRS
    assert discrepancy.max() <= CLEARANCE_TOL
    assert point_d.max() <= CLEARANCE_TOL and point_g.max() <= CLEARANCE_TOL
    assert np.array_equal(cls_d, cls_g)
    assert out["fallbacks"] == 0, "the dedicated solver gave up on some pairs"
    for name in ("face-face", "edge-edge", "vertex-face", "touching"):  # every class present
        assert set(cls_g[family == name]) == ({-1, 0, 1} if name != "touching" else {0}), name


def test_degenerate_families_match_their_closed_form_clearance(solved):
    pairs, out = solved
    expected, size = np.array(pairs.expected), np.array(pairs.size)
    family = np.array(pairs.family)
    known = np.isfinite(expected)
    # Closed forms hold while the gap is small against the contact's extent: the
    # +-1e-9 size and 0 gaps (the first three of every five), and all touching pairs.
    small = known & (np.abs(expected) <= 1e-9 * size)
    print()
    for solver in ("dedicated", "glpk"):
        err = np.abs(out["clearance_" + solver] - expected) / size
        for name in ("face-face", "edge-edge", "vertex-face", "touching"):
            sel = small & (family == name)
            print(f"{solver:<9} {name:<12} {sel.sum():>4} pairs with |gap| <= 1e-9 size: "
                  f"max |s - s_exact| / size = {err[sel].max():.2e}")
        assert err[small].max() <= EXPECTED_TOL
    exact_zero = family == "touching"
    print("exactly touching unit cubes: max |s| =",
          max(np.abs(out["clearance_dedicated"][exact_zero]).max(), np.abs(out["clearance_glpk"][exact_zero]).max()))
    assert np.abs(out["clearance_dedicated"][exact_zero]).max() <= 1e-15


# --------------------------------------------------------------------------- exact intersection

def test_lp_agrees_with_exact_intersection(solved):
    pairs, out = solved
    family = np.array(pairs.family)
    s = out["clearance_dedicated"]
    planes = pairs.arrays()[2].sum(axis=1)
    # ConvexBlock enumerates all plane triples: pairs with <= 48 planes keep this quick
    indices = [k for k in range(len(pairs)) if family[k] == "random" and planes[k] <= 48][:1500]
    indices += [k for k in range(len(pairs)) if family[k] in ("face-face", "edge-edge", "vertex-face",
                                                             "identical", "nested")][::3]
    # ConvexBlock's own tolerances (corners within 1e-9 |d|, volume > 1e-12 |d|^3) cannot
    # decide slivers: overlaps need -s > 1e-3 size, gaps s > 1e-6 size to be checked.
    overlap_margin, gap_margin = 1e-3, 1e-6
    checked = skipped = overlaps = 0
    worst_ball = worst_inradius = 0.0
    worst_centre = -math.inf
    for k in indices:
        na, ba, nb, bb = pairs.planes(k)
        size = pairs.size[k]
        if -overlap_margin * size <= s[k] <= gap_margin * size:
            skipped += 1
            continue
        checked += 1
        # in a frame at the LP point (translation changes neither answer; ConvexBlock's
        # tolerances scale with the distances from the origin)
        x = out["point_dedicated"][k]
        blk, message = exact_intersection(na, ba - na @ x, nb, bb - nb @ x)
        if s[k] > 0:
            assert blk is None, f"pair {k} ({family[k]}): LP says apart (s = {s[k]:.3g}) but A and B intersect"
            assert any(m in message for m in EMPTY_MESSAGES), message
            continue
        assert blk is not None, f"pair {k} ({family[k]}): LP overlap s = {s[k]:.3g} but no intersection: {message}"
        assert blk.volume > 0
        overlaps += 1
        r = -s[k]
        # the ball of radius -s at x* fits in both blocks ...
        assert min_slack(na, ba, nb, bb, x) >= r - 1e-12 * size
        # ... so it bounds the volume from below; V >= r S / 3 (every face is >= r from x*) from above
        worst_ball = max(worst_ball, 4 / 3 * math.pi * r ** 3 / blk.volume)
        worst_inradius = max(worst_inradius, r / (3 * blk.volume / surface_area(blk)))
        # analytic centre: strictly inside both, and inside the faces through the intersection's corners
        c = out["centre"][k]
        assert out["centre_converged"][k]
        assert min_slack(na, ba, nb, bb, c) > 0
        c = c - x  # the intersection's frame
        v = blk.vertices
        for face in blk.faces:
            p = v[face]
            n = np.sum(np.cross(p, np.roll(p, -1, axis=0)), axis=0)  # Newell: outward, from the corners only
            n /= np.linalg.norm(n)
            worst_centre = max(worst_centre, float(np.max(n @ (c - p).T)) / size)
    print(f"\nexact intersection: {checked} pairs checked ({overlaps} overlapping), {skipped} with "
          f"-{overlap_margin:g} <= s / size <= {gap_margin:g} skipped; max ball volume / V = {worst_ball:.4f} (<= 1), "
          f"max r / (3V/S) = {worst_inradius:.4f} (<= 1); analytic centre: max signed distance to the "
          f"corner faces / size = {worst_centre:.2e} (< 0: inside)")
    assert checked >= 1200 and overlaps >= 300
    assert worst_ball <= 1 + 1e-9 and worst_inradius <= 1 + 1e-9
    assert worst_centre < 0


def test_analytic_centre_of_all_overlaps_converges_strictly_inside(solved):
    pairs, out = solved
    # overlaps beyond rounding (touching pairs may come out at s = -1e-16: no interior to centre)
    overlap = out["clearance_dedicated"] < -TOUCH_TOL * np.array(pairs.size)
    it = out["centre_iterations"][overlap]
    worst = math.inf
    worst_decrement = 0.0
    for k in np.flatnonzero(overlap)[::7]:
        na, ba, nb, bb = pairs.planes(k)
        c = out["centre"][k]
        worst = min(worst, min_slack(na, ba, nb, bb, c) / -out["clearance_dedicated"][k])
        n, sigma = np.vstack([na, nb]), np.concatenate([ba - na @ c, bb - nb @ c])
        G = n / sigma[:, None]  # Newton: min |G d + 1| (G^T G is too ill-conditioned for thin overlaps)
        d = np.linalg.lstsq(G, -np.ones(len(G)), rcond=None)[0]
        worst_decrement = max(worst_decrement, float(np.sum((G @ d) ** 2)))
    thin = overlap & (out["clearance_dedicated"] > -1e-6 * np.array(pairs.size))
    print(f"\nanalytic centre of {overlap.sum()} overlaps ({thin.sum()} thinner than 1e-6 size): converged {out['centre_converged'][overlap].mean():.1%}, "
          f"Newton iterations mean {it.mean():.2f}, max {it.max()}; min slack / LP radius = {worst:.3g}; "
          f"max decrement^2 at the centre (every 7th) = {worst_decrement:.2e}; "
          f"{out['ns_per_centre']:.0f} ns per centre")
    assert out["centre_converged"][overlap].all()
    assert worst > 0
    assert worst_decrement < 2e-10  # the tolerance 1e-10 on decrement^2 / 2, before the last step


# --------------------------------------------------------------------------- analytic centre

def box_planes(lo, hi):
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return AXES, np.concatenate([hi, -lo])


def test_analytic_centre_closed_forms():
    centre = lambda a, b, x0: _core.analytic_centre(*a, *b, start=x0, tolerance=1e-14)
    # A = B: the doubled planes of one box: its centre
    a = box_planes([0, 0, 0], [2, 1, 0.5])
    p1, it1, ok1 = centre(a, a, [0.1, 0.1, 0.1])
    # box with box = box, redundant planes symmetric about the intersection's centre
    p2, it2, ok2 = centre(box_planes([0, 0, 0], [2, 1, 1]), box_planes([1, 0, 0], [3, 1, 1]), [1.2, 0.2, 0.7])
    # [0,1]^3 with [0,3]^3: per axis 2/x = 1/(1-x) + 1/(3-x)  =>  x = 3/2 - sqrt(3)/2
    p3, it3, ok3 = centre(box_planes([0, 0, 0], [1, 1, 1]), box_planes([0, 0, 0], [3, 3, 3]), [0.9, 0.1, 0.5])
    x3 = 1.5 - math.sqrt(3) / 2
    # symmetric: cube and octahedron with a common centre and rotation
    R, c = random_rotation(np.random.default_rng(5)), np.array([3.0, -1.0, 2.0])
    octa = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) / math.sqrt(3)
    cube_n, octa_n = AXES @ R.T, octa @ R.T
    p4, it4, ok4 = _core.analytic_centre(cube_n, 0.5 + cube_n @ c, octa_n, 0.6 + octa_n @ c, c + [0.1, -0.2, 0.05],
                                         tolerance=1e-14)
    errors = [np.abs(p1 - [1, 0.5, 0.25]).max(), np.abs(p2 - [1.5, 0.5, 0.5]).max(), np.abs(p3 - x3).max(),
              np.abs(p4 - c).max()]
    print(f"\nanalytic centre errors: box twice {errors[0]:.1e} ({it1} it), box with box {errors[1]:.1e} ({it2} it), "
          f"x = 3/2 - sqrt(3)/2 case {errors[2]:.1e} ({it3} it), cube with octahedron {errors[3]:.1e} ({it4} it)")
    assert ok1 and ok2 and ok3 and ok4
    assert max(errors) < 1e-12
    # the convergence test is not vacuous: a tiny iteration budget does not converge
    _, it, ok = _core.analytic_centre(*box_planes([0, 0, 0], [1, 1, 1]), *box_planes([0, 0, 0], [3, 3, 3]),
                                      start=[0.999, 0.001, 0.5], max_iterations=2)
    print(f"2 iterations from a corner: converged = {ok}")
    assert not ok and it == 2


def test_analytic_centre_is_translation_invariant(solved):
    pairs, out = solved
    rng = np.random.default_rng(17)
    overlaps = np.flatnonzero((out["clearance_dedicated"] < -1e-3 * np.array(pairs.size)))
    worst = 0.0
    for k in rng.choice(overlaps, 200, replace=False):
        na, ba, nb, bb = pairs.planes(k)
        size = pairs.size[k]
        t = rng.uniform(-50, 50, 3) * size
        x0 = out["point_dedicated"][k]
        c0, _, ok0 = _core.analytic_centre(na, ba, nb, bb, x0)
        c1, _, ok1 = _core.analytic_centre(na, ba + na @ t, nb, bb + nb @ t, x0 + t)
        s1, x1, _ = _core.overlap_lp(na, ba + na @ t, nb, bb + nb @ t)
        assert ok0 and ok1
        assert abs(s1 - out["clearance_dedicated"][k]) <= 1e-11 * size * 50
        worst = max(worst, np.abs(c1 - t - c0).max() / size)
    print(f"\nanalytic centre, 200 overlaps translated by up to 50 sizes: max |c(t) - t - c(0)| / size = {worst:.2e}")
    assert worst < 1e-8


# --------------------------------------------------------------------------- warm starts

def test_warm_start_matches_cold_start_along_trajectories():
    rng = np.random.default_rng(33)
    pool = shape_pool(rng)
    pairs = PairSet()
    steps = 60
    for _ in range(40):
        sa, sb = pool[rng.integers(len(pool))], pool[rng.integers(len(pool))]
        reach = sa.radius + sb.radius
        RA, ca = random_rotation(rng), rng.uniform(-3, 3, 3)
        RB, u = random_rotation(rng), unit(rng)
        spin = axis_rotation(unit(rng), 0.01)  # small rotation per step
        for step in range(steps):  # from deep overlap to apart
            cb = ca + u * reach * (0.2 + 0.9 * step / steps)
            pairs.add("trajectory", sa.placed(RA, ca), sb.placed(RB, cb), max(sa.radius, sb.radius))
            RB = spin @ RB
    normals, offsets, counts = pairs.arrays()
    cold = _bench.overlap_lp_batch(normals, offsets, counts, solvers=["dedicated", "glpk"], warm="cold")
    warm = _bench.overlap_lp_batch(normals, offsets, counts, solvers=["dedicated"], warm="previous")
    own = _bench.overlap_lp_batch(normals, offsets, counts, solvers=["dedicated"], warm="own")
    size = np.array(pairs.size)
    d_warm = np.abs(warm["clearance_dedicated"] - cold["clearance_dedicated"]) / size
    d_own = np.abs(own["clearance_dedicated"] - cold["clearance_dedicated"]) / size
    d_glpk = np.abs(warm["clearance_dedicated"] - cold["clearance_glpk"]) / size
    it_cold, it_warm, it_own = (r["iterations_dedicated"].mean() for r in (cold, warm, own))
    print(f"\n{len(pairs)} poses on 40 trajectories: max |warm - cold| / size = {d_warm.max():.2e}, "
          f"own basis {d_own.max():.2e}, warm vs GLPK {d_glpk.max():.2e}; pivots cold {it_cold:.2f}, "
          f"warm {it_warm:.2f}, own basis {it_own:.2f}; fallbacks {warm['fallbacks']}")
    assert max(d_warm.max(), d_own.max(), d_glpk.max()) <= CLEARANCE_TOL
    assert it_own == 0  # its own optimal basis is optimal at once
    assert it_warm < it_cold
    assert warm["fallbacks"] == 0


def test_invalid_warm_bases_are_ignored():
    rng = np.random.default_rng(8)
    a = Shape.of_block(Block.from_planes(AXES, np.full(6, 0.5)))
    b = random_hull_shape(rng, 12)
    na, ba = a.placed(random_rotation(rng), np.zeros(3))
    nb, bb = b.placed(random_rotation(rng), np.array([0.6, 0.1, 0.0]))
    s_cold, x_cold, basis = _core.overlap_lp(na, ba, nb, bb)
    s_glpk, _, _ = _core.overlap_lp(na, ba, nb, bb, solver="glpk")
    m = len(ba) + len(bb)
    warm_bases = {"none": (-1, -1, -1, -1), "out of range": (0, 1, 2, m), "repeated": (0, 0, 1, 2),
                  "singular (+-x, +-y of A)": (0, 3, 1, 4),
                  "valid but not optimal": (0, 1, 2, 6), "its own": basis}
    print(f"\ncold s = {s_cold:.15f}, GLPK {s_glpk:.15f}, basis {basis}")
    for name, warm in warm_bases.items():
        s, x, _ = _core.overlap_lp(na, ba, nb, bb, warm=list(warm))
        print(f"warm {name:<32} {warm}: s = {s:.15f}")
        assert abs(s - s_cold) <= 1e-12
        assert abs(max_slack_violation(na, ba, nb, bb, x) - s) <= 1e-12


# --------------------------------------------------------------------------- errors

def test_errors_name_the_parameter():
    cube_n, cube_b = AXES, np.full(6, 0.5)
    rng = np.random.default_rng(1)
    many = rng.standard_normal((100, 3))
    many /= np.linalg.norm(many, axis=1)[:, None]
    many_b = np.ones(100)
    other = many[:40].copy()
    print()
    assert _core.OVERLAP_LP_MAX_PLANES == 128
    refused(lambda: _core.overlap_lp(many, many_b, other, np.ones(40)), "normals_a and normals_b", "128")
    refused(lambda: _core.overlap_lp(many, many_b, other, np.ones(40), solver="glpk"), "128")
    refused(lambda: _core.analytic_centre(many, many_b, other, np.ones(40), np.zeros(3)), "128")
    bad = cube_n.copy()
    bad[2, 1] = np.nan
    refused(lambda: _core.overlap_lp(bad, cube_b, cube_n, cube_b), "normals_a", "row 2", "not finite")
    refused(lambda: _core.overlap_lp(cube_n, cube_b, cube_n, [0.5, 0.5, np.inf, 0.5, 0.5, 0.5], solver="glpk"),
            "offsets_b", "entry 2", "not finite")
    refused(lambda: _core.overlap_lp(cube_n * 2, cube_b, cube_n, cube_b), "normals_a", "unit")
    refused(lambda: _core.overlap_lp(cube_n, cube_b[:5], cube_n, cube_b), "offsets_a")
    refused(lambda: _core.overlap_lp(cube_n, cube_b, cube_n, cube_b, solver="simplex"), "solver")
    refused(lambda: _core.overlap_lp(cube_n[:3], cube_b[:3], cube_n[:3], cube_b[:3]), "unbounded")
    refused(lambda: _core.overlap_lp(cube_n[:3], cube_b[:3], cube_n[:3], cube_b[:3], solver="glpk"), "unbounded")
    refused(lambda: _core.analytic_centre(cube_n, cube_b, cube_n, cube_b, [np.nan, 0, 0]), "start")
    refused(lambda: _core.analytic_centre(cube_n, cube_b, cube_n, cube_b + 1, [0.5, 0, 0]), "strictly inside",
            "plane 0 of block A")
    refused(lambda: _bench.overlap_lp_batch(np.vstack([cube_n, cube_n]), np.ones(12), [[6, 5]]), "counts")
    refused(lambda: _bench.overlap_lp_batch(np.vstack([many, other]), np.ones(140), [[100, 40]]),
            "counts: pair 0", "128")
    refused(lambda: _bench.overlap_lp_batch(np.vstack([bad, cube_n]), np.ones(12), [[6, 6]]), "normals", "row 2")


def test_overlap_volume_and_centroid_match_the_exact_intersection():
    """The clipped overlap (the force of the joint law is jkn x its volume, at
    its centroid) against the intersection polytope built from both plane
    sets, on random overlapping pairs of boxes and hulls."""
    rng = np.random.default_rng(7)

    def on_ellipsoid(k, axes):  # every point is a corner of the hull
        p = rng.normal(size=(k, 3))
        return p / np.linalg.norm(p, axis=1)[:, None] * axes

    worst_v = worst_c = 0.0
    checked = 0
    for _ in range(400):
        a = _core.ConvexBlock.from_vertices(on_ellipsoid(12, [1.0, 0.8, 0.6]))
        centre = rng.normal(size=3) * 0.8
        b = _core.ConvexBlock.from_vertices(on_ellipsoid(10, [0.7, 0.7, 0.7]) + centre)
        g = _core.block_overlap(a, b)
        if g["clearance"] > -1e-3:
            continue
        try:
            exact = _core.ConvexBlock.from_planes(np.vstack([a.normals, b.normals]),
                                                  list(a.distances) + list(b.distances), drop_redundant=True)
        except ValueError:
            continue  # coincident planes of the two blocks: from_planes refuses them
        worst_v = max(worst_v, abs(g["volume"] / exact.volume - 1))
        worst_c = max(worst_c, np.linalg.norm(g["centroid"] - exact.centroid) / exact.volume ** (1 / 3))
        checked += 1
    print(f"{checked} overlapping pairs: worst relative volume error {worst_v:.1e}, "
          f"worst centroid offset {worst_c:.1e} x size")
    assert checked > 100
    assert worst_v < 1e-9 and worst_c < 1e-9


def test_face_contact_normal_is_the_face_normal():
    """A small cube pressed into a big block's face, tilted and off centre:
    the potential-gradient normal is the big block's face normal."""
    big = _core.ConvexBlock.from_planes(np.vstack([np.eye(3), -np.eye(3)]), [5, 5, 1, 5, 5, 1])
    rng = np.random.default_rng(3)
    worst = 0.0
    for _ in range(50):
        q, _r = np.linalg.qr(rng.normal(size=(3, 3)))
        corners = np.array([[x, y, z] for x in (-0.1, 0.1) for y in (-0.1, 0.1) for z in (-0.1, 0.1)]) @ q.T
        corners += [rng.uniform(-2, 2), rng.uniform(-2, 2), 1.0 - corners[:, 2].min() - 1e-3]
        small = _core.ConvexBlock.from_vertices(corners)  # its lowest corner 1 mm into the face z = 1
        g = _core.block_overlap(small, big)
        worst = max(worst, np.linalg.norm(g["normal"] - [0, 0, -1]))
    print(f"vertex/edge/face into a face, 50 poses: worst normal deviation {worst:.1e}")
    assert worst < 1e-3

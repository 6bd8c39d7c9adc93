"""Fractured rock masses: a region cut into convex blocks by joint sets
(after SparkRocks, Gardner et al. 2017), for a :class:`BlockSystem` or a YADE
scene. The cutting is the compiled core's (``pkg/dem/RockMass.hpp``).

Conventions (world frame x = east, y = north, z = up; lengths in m):

* orientation in degrees: ``dip`` (0..90 below horizontal) and
  ``dip_direction`` (clockwise from north), or ``strike`` and ``dip`` by the
  right-hand rule (the plane dips to the right of the strike: dip direction =
  strike + 90), or a ``normal`` vector;
* friction angles in radians, as :class:`BlockMat` takes them; cohesion and
  tensile strength in Pa.

Faces made by joint set k carry set k's friction, cohesion and tensile
strength into the contact law; fictitious faces (cuts made only to keep the
blocks convex: around a non-persistent joint's edge, on the seams of a
non-convex region) start bonded with the intact rock's strength
(:class:`IntactRock`) and open only when it is exceeded.

    region = Region.box((0, 0, 0), (10, 10, 5))
    sets = [JointSet(dip=60, dip_direction=90, spacing=1.0, friction_angle=0.6),
            JointSet(dip=80, dip_direction=0, spacing=1.5),
            JointSet(dip=0, dip_direction=0, spacing=1.0)]
    mass = RockMass(region, sets, min_radius=0.05)
    system = BlockSystem(); mass.add_to(system, material=system.add_material())
"""
import json
import math

import numpy as np

from . import _core

FACE_REGION = -1      # face_kinds: the region's outer boundary
FACE_FICTITIOUS = -2  # face_kinds: a cut made only to keep blocks convex


def _finite_vector(value, name, size=3):
    v = np.asarray(value, dtype=float).reshape(-1)
    if v.shape != (size,) or not np.all(np.isfinite(v)):
        raise ValueError(f"{name} = {value!r} must be {size} finite numbers")
    return v


def _angle(value, name, lo, hi, hi_open=False):
    v = float(value)
    if not (math.isfinite(v) and lo <= v and (v < hi if hi_open else v <= hi)):
        raise ValueError(f"{name} = {value!r} degrees must be in [{lo}, {hi}{')' if hi_open else ']'}")
    return v


def normal_from_orientation(dip=None, dip_direction=None, strike=None, normal=None, where="plane"):
    """Upward unit normal of a plane given by dip and dip direction, or strike
    and dip (right-hand rule), in degrees, or by a normal vector."""
    if normal is not None:
        if dip is not None or dip_direction is not None or strike is not None:
            raise ValueError(f"{where}: give either normal or dip with dip_direction / strike, not both")
        n = _finite_vector(normal, f"{where}: normal")
        length = np.linalg.norm(n)
        if not length > 0:
            raise ValueError(f"{where}: normal = {normal!r} must be non-zero")
        return n / length
    if dip is None or (dip_direction is None) == (strike is None):
        raise ValueError(f"{where}: give dip with exactly one of dip_direction or strike (degrees), or a normal")
    d = math.radians(_angle(dip, f"{where}: dip", 0, 90))
    if strike is not None:
        a = math.radians((_angle(strike, f"{where}: strike", 0, 360) + 90.0) % 360.0)
    else:
        a = math.radians(_angle(dip_direction, f"{where}: dip_direction", 0, 360))
    return np.asarray(_core.normal_from_dip(d, a))


def orientation_of(normal):
    """(dip, dip_direction) in degrees of a plane of this normal (either sign)."""
    dip, direction = _core.dip_of(np.asarray(normal, dtype=float))
    return math.degrees(dip), math.degrees(direction)


class Region:
    """The rock volume: one convex polyhedron, or a non-convex one as a union
    of convex pieces that only touch (a slope with a bench, a stepped bed).
    Each piece is a list of half-spaces n . x <= d (outward normals)."""

    def __init__(self, pieces):
        self.pieces = []
        for i, (normals, offsets) in enumerate(pieces):
            normals = np.asarray(normals, dtype=float)
            offsets = np.asarray(offsets, dtype=float).reshape(-1)
            if normals.ndim != 2 or normals.shape[1] != 3 or len(offsets) != len(normals):
                raise ValueError(f"region piece {i}: normals must be (k, 3) with one offset per normal")
            if not (np.all(np.isfinite(normals)) and np.all(np.isfinite(offsets))):
                raise ValueError(f"region piece {i}: planes must be finite")
            length = np.linalg.norm(normals, axis=1)
            if not np.all(length > 0):
                raise ValueError(f"region piece {i}: a normal is zero")
            self.pieces.append((normals / length[:, None], offsets / length))
        if not self.pieces:
            raise ValueError("region: no convex piece given")

    @staticmethod
    def box(lo, hi):
        """The box [lo, hi] [m]."""
        lo, hi = _finite_vector(lo, "lo"), _finite_vector(hi, "hi")
        if not np.all(hi > lo):
            raise ValueError(f"box: hi = {hi.tolist()} must exceed lo = {lo.tolist()} on every axis")
        axes = np.vstack([np.eye(3), -np.eye(3)])
        return Region([(axes, np.concatenate([hi, -lo]))])

    @staticmethod
    def from_planes(planes):
        """One convex piece from planes, each a dict with ``point`` and either
        ``normal`` (outward) or the orientation (dip/dip_direction or
        strike/dip, degrees) and ``outward``: 'up' or 'down' (which side of
        the plane is outside the rock)."""
        normals, offsets = [], []
        for i, p in enumerate(planes):
            p = dict(p)
            point = _finite_vector(p.pop("point"), f"plane {i}: point")
            outward = p.pop("outward", None)
            n = normal_from_orientation(where=f"plane {i}", **p)
            if outward is not None:
                if outward not in ("up", "down"):
                    raise ValueError(f"plane {i}: outward = {outward!r} must be 'up' or 'down'")
                if outward == "down":
                    n = -n
            normals.append(n)
            offsets.append(float(n @ point))
        return Region([(np.array(normals), np.array(offsets))])

    @staticmethod
    def union(*regions):
        """A region made of the pieces of several (they must only touch)."""
        return Region([piece for r in regions for piece in r.pieces])


class IntactRock:
    """Strength of the intact rock, carried by fictitious faces: friction
    angle [rad], cohesion and tensile strength [Pa]."""

    def __init__(self, friction_angle=math.radians(40), cohesion=1e6, tensile_strength=5e5):
        self.friction_angle, self.cohesion, self.tensile_strength = (float(friction_angle), float(cohesion),
                                                                     float(tensile_strength))


class Joint:
    """One joint: a plane through ``point`` (orientation as
    :func:`normal_from_orientation`), persistent, or a disc of ``radius`` [m]
    (a regular polygon of ``sides``), or a convex ``polygon`` (k, 3) in its
    plane."""

    def __init__(self, point, radius=None, polygon=None, sides=8, **orientation):
        self.point = _finite_vector(point, "joint point")
        self.normal = normal_from_orientation(where="joint", **orientation)
        if radius is not None and polygon is not None:
            raise ValueError("joint: give radius or polygon, not both")
        self.polygon = None
        if radius is not None:
            if not (math.isfinite(radius) and radius > 0):
                raise ValueError(f"joint: radius = {radius!r} m must be finite and > 0")
            if not 3 <= int(sides) <= 32:
                raise ValueError(f"joint: sides = {sides!r} must be in [3, 32]")
            self.polygon = np.asarray(_core.disc_polygon(self.point, self.normal, float(radius), int(sides)))
        elif polygon is not None:
            p = np.asarray(polygon, dtype=float)
            if p.ndim != 2 or p.shape[1] != 3 or len(p) < 3 or not np.all(np.isfinite(p)):
                raise ValueError("joint: polygon must be (k >= 3, 3) finite corners")
            off = np.abs((p - self.point) @ self.normal)
            if off.max() > 1e-9 * max(1.0, np.abs(p).max()):
                raise ValueError(f"joint: polygon corners are up to {off.max():.3g} m off the joint's plane")
            # counter-clockwise about the normal, as the core expects
            c = p.mean(axis=0)
            area = sum(np.cross(p[k] - c, p[(k + 1) % len(p)] - c) @ self.normal for k in range(len(p)))
            self.polygon = p if area > 0 else p[::-1].copy()

    def plane(self, set_index):
        poly = np.zeros((0, 3)) if self.polygon is None else self.polygon
        return _core.JointPlane(set_index, self.normal, float(self.normal @ self.point), poly)


class JointSet:
    """A joint set.

    :param dip, dip_direction, strike, normal: orientation (degrees), see the module doc.
    :param spacing: mean spacing along the normal [m].
    :param spacing_law: 'fixed', 'exponential' (mean = spacing) or 'log_normal'
        (mean = spacing, standard deviation ``spacing_deviation`` [m]).
    :param origin, offset: the set's planes are measured from the plane through
        ``origin`` [m] shifted by ``offset`` [m] along the normal.
    :param fisher_kappa: Fisher concentration of the planes' normals about the
        mean (0: all parallel).
    :param radius: non-persistent joints: each joint is a disc of this radius
        [m] (a regular polygon of ``disc_sides``), centred on a square grid
        of pitch ``disc_spacing`` [m] (default 2 radius) in its plane, shifted
        at random per plane; None: persistent.
    :param friction_angle: [rad]; ``cohesion``, ``tensile_strength``: [Pa].
    :param joints: instead of spacing, the set's joints one by one (:class:`Joint`).
    """

    def __init__(self, dip=None, dip_direction=None, strike=None, normal=None, spacing=None, spacing_law="fixed",
                 spacing_deviation=0.0, origin=(0.0, 0.0, 0.0), offset=0.0, fisher_kappa=0.0, radius=None,
                 disc_spacing=None, disc_sides=8, friction_angle=math.radians(30), cohesion=0.0,
                 tensile_strength=0.0, joints=None, name=""):
        self.name = str(name)
        where = f"joint set '{name}'" if name else "joint set"
        self.joints = list(joints or [])
        if self.joints:
            if spacing is not None:
                raise ValueError(f"{where}: give spacing or joints, not both")
            normal = self.joints[0].normal if normal is None and dip is None else normal
        self.normal = normal_from_orientation(dip, dip_direction, strike, normal, where)
        if not self.joints:
            if spacing is None:
                raise ValueError(f"{where}: spacing [m] is required (or joints)")
        laws = {"fixed": _core.SpacingLaw.fixed, "exponential": _core.SpacingLaw.exponential,
                "log_normal": _core.SpacingLaw.log_normal}
        if spacing_law not in laws:
            raise ValueError(f"{where}: spacing_law = {spacing_law!r} must be one of {sorted(laws)}")
        s = _core.JointSetSpec()
        s.normal = self.normal
        s.spacing = 1.0 if spacing is None else float(spacing)
        s.spacing_law = laws[spacing_law]
        s.spacing_deviation = float(spacing_deviation)
        s.origin = _finite_vector(origin, f"{where}: origin")
        s.offset = float(offset)
        s.fisher_kappa = float(fisher_kappa)
        s.radius = 0.0 if radius is None else float(radius)
        if radius is not None and not (math.isfinite(s.radius) and s.radius > 0):
            raise ValueError(f"{where}: radius = {radius!r} m must be finite and > 0 (None: persistent)")
        s.disc_spacing = 0.0 if disc_spacing is None else float(disc_spacing)
        s.disc_sides = int(disc_sides)
        s.friction_angle, s.cohesion, s.tensile_strength = float(friction_angle), float(cohesion), float(
            tensile_strength)
        s.name = self.name
        self.spec = s

    @property
    def strength(self):
        return (self.spec.friction_angle, self.spec.cohesion, self.spec.tensile_strength)


class RockMass:
    """A region cut into convex blocks by joint sets.

    :param region: a :class:`Region`.
    :param joint_sets: list of :class:`JointSet`.
    :param min_radius: a cut is not made where either part's inscribed radius
        would be below this [m] (SparkRocks' minRadius); 0: no limit.
    :param max_aspect_ratio: nor where either part's bounding radius would
        exceed this times its inscribed radius (SparkRocks' maxAspectRatio).
    :param max_blocks: refused before cutting when the estimated count is larger.
    :param seed: stochastic sets (drawn spacings, Fisher normals, disc
        positions) are drawn from it: the same seed gives the same blocks.
    :param intact: :class:`IntactRock` of the fictitious faces.
    """

    def __init__(self, region, joint_sets, min_radius=0.0, max_aspect_ratio=math.inf, max_blocks=1e6, seed=0,
                 intact=None):
        if not isinstance(region, Region):
            raise TypeError(f"region must be a rockscour.rockmass.Region, not {type(region).__name__}")
        self.region = region
        self.joint_sets = list(joint_sets)
        self.intact = intact or IntactRock()
        spec = _core.RockMassSpec()
        for normals, offsets in region.pieces:
            spec.add_region_piece(normals, list(offsets))
        for k, js in enumerate(self.joint_sets):
            if not isinstance(js, JointSet):
                raise TypeError(f"joint_sets[{k}] must be a JointSet, not {type(js).__name__}")
            spec.add_set(js.spec)
            for j in js.joints:
                spec.add_joint(j.plane(k))
        spec.min_radius = float(min_radius)
        spec.max_aspect_ratio = float(max_aspect_ratio)
        spec.max_blocks = float(max_blocks)
        seed = int(seed)
        if not 0 <= seed < 2 ** 64:
            raise ValueError(f"seed = {seed} must be in [0, 2^64)")
        spec.seed = seed
        self.spec = spec
        self.blocks = _core.generate_rock_mass(spec)

    def __len__(self):
        return len(self.blocks)

    @property
    def volumes(self):
        return np.asarray(self.blocks.volumes())

    @property
    def centroids(self):
        return np.asarray(self.blocks.centroids())

    def block(self, i):
        """Block i as a ConvexBlock (faces in the order of :meth:`face_kinds`)."""
        return self.blocks.block(i)

    def face_kinds(self, i):
        """Per face of block i: joint set index, FACE_REGION or FACE_FICTITIOUS."""
        return list(self.blocks.face_kinds(i))

    def face_planes(self, i):
        """Per face of block i: the id of the plane that made it (-1: region boundary)."""
        return list(self.blocks.face_planes(i))

    def fixed_mask(self, fixed):
        """Which blocks ``fixed`` selects (None, a callable of the centroid, or a
        plane (point, normal): centroids on the normal's negative side)."""
        c = self.centroids
        if fixed is None:
            return np.zeros(len(c), dtype=bool)
        if callable(fixed):
            return np.array([bool(fixed(x)) for x in c], dtype=bool)
        # a plane: (point, normal): blocks whose centroid lies on the normal's negative side are fixed
        point, normal = fixed
        point, normal = _finite_vector(point, "fixed point"), _finite_vector(normal, "fixed normal")
        return (c - point) @ normal < 0

    def joint_strengths(self):
        """(friction_angle, cohesion, tensile_strength) per joint set, and the intact rock's."""
        return ([js.strength for js in self.joint_sets],
                (self.intact.friction_angle, self.intact.cohesion, self.intact.tensile_strength))

    def add_to(self, system, material, fixed=None):
        """Add the blocks to a BlockSystem, with their face tags and the sets'
        strengths; ``fixed``: None, a callable of the centroid, or a plane
        (point, normal) below which (centroid on the normal's negative side)
        blocks are fixed. Returns the block indices."""
        mask = self.fixed_mask(fixed)
        sets, intact = self.joint_strengths()
        system.set_joint_strengths(sets, intact)
        out = []
        for i in range(len(self)):
            b = self.block(i)
            shape = system.add_shape(b, face_kinds=self.face_kinds(i), face_planes=self.face_planes(i))
            position, orientation = system.defined_pose(b)
            out.append(system.add_block(shape, material, position, orientation, fixed=bool(mask[i])))
        return out

    # ----------------------------------------------------------------- output
    def to_json(self):
        """The blocks as JSON-ready dicts: id, volume, centroid, and per face
        the outward normal, offset d (n . x <= d), corners and joint set."""
        out = []
        vol, cen = self.volumes, self.centroids
        for i in range(len(self)):
            corners = np.asarray(self.blocks.corners(i))
            normals = np.asarray(self.blocks.normals(i))
            offsets = self.blocks.offsets(i)
            kinds, planes = self.face_kinds(i), self.face_planes(i)
            faces = [{"normal": normals[f].tolist(), "offset": offsets[f], "corners": loop,
                      "joint_set": kinds[f], "plane": planes[f]} for f, loop in enumerate(self.blocks.loops(i))]
            out.append({"id": i, "volume": vol[i], "centroid": cen[i].tolist(), "vertices": corners.tolist(),
                        "faces": faces})
        return out

    def write_json(self, path):
        joint_sets = [{"name": js.name, "normal": js.normal.tolist(), "friction_angle": js.strength[0],
                       "cohesion": js.strength[1], "tensile_strength": js.strength[2]} for js in self.joint_sets]
        with open(path, "w") as f:
            json.dump({"format": "rockscour-rockmass", "version": 1, "joint_sets": joint_sets,
                       "face_kinds": {"region": FACE_REGION, "fictitious": FACE_FICTITIOUS},
                       "blocks": self.to_json()}, f)

    def write_vtk(self, path, fields=None):
        """The blocks as polyhedron cells for ParaView (.vtu): cell data
        block_id, volume, the number of faces made by each joint set
        (``faces_set_k``) and fictitious faces, and ``fields`` (name ->
        per-block values); and their faces as polygons beside it
        (``<stem>.faces.vtp``: per face joint_set (-1 region, -2 fictitious),
        plane and block_id). Returns the .vtp's path."""
        from .vtk_blocks import write_faces, write_polyhedra
        n = len(self)
        kinds = [self.face_kinds(i) for i in range(n)]
        cell = {"block_id": np.arange(n, dtype=float), "volume": self.volumes,
                "faces_fictitious": [k.count(FACE_FICTITIOUS) for k in kinds]}
        for s in range(len(self.joint_sets)):
            cell[f"faces_set_{s}"] = [k.count(s) for k in kinds]
        cell.update(fields or {})
        corners = [self.blocks.corners(i) for i in range(n)]
        loops = [self.blocks.loops(i) for i in range(n)]
        write_polyhedra(path, corners, loops, cell)
        faces_path = str(path).rsplit(".", 1)[0] + ".faces.vtp"
        write_faces(faces_path, corners, loops,
                    {"joint_set": [k for ks in kinds for k in ks],
                     "plane": [p for i in range(n) for p in self.face_planes(i)],
                     "block_id": [i for i in range(n) for _ in kinds[i]]})
        return faces_path


# --------------------------------------------------------------------- SparkRocks input

def sparkrocks_normal(strike, dip):
    """SparkRocks' plane normal for strike and dip in degrees (its frame:
    x north, y west, z up; right-hand rule): (sin s sin d, cos s sin d,
    -cos d), the downward normal, in the file's own coordinates."""
    s, d = math.radians(strike), math.radians(dip)
    return np.array([math.sin(s) * math.sin(d), math.cos(s) * math.sin(d), -math.cos(d)])


def read_sparkrocks(path, **options):
    """A :class:`RockMass` from a SparkRocks input file, as SparkRocks reads it:
    line 1 the global origin, line 2 the bounding box (xmin ymin zmin xmax
    ymax zmax), then one rock-volume face per line (strike dip x y z phi
    cohesion), an empty line, then one joint set per line (strike dip
    spacing persistence phi cohesion [strike_sd dip_sd spacing_sd
    [persistence_sd]]). Angles in degrees (phi included), coordinates in
    the file's frame (SparkRocks': x north, y west, z up). Each set's first
    joint passes through the bounding-box corner SparkRocks starts it from.
    Only what SparkRocks itself generates is accepted: persistence 100 and
    zero standard deviations (it refuses others too). ``options`` go to
    :class:`RockMass` (min_radius, max_aspect_ratio, ...)."""
    with open(path) as f:
        lines = f.read().split("\n")
    if lines and lines[-1] == "":
        lines = lines[:-1]

    def numbers(k, counts):
        try:
            values = [float(t) for t in lines[k].split(" ")]
        except ValueError:
            raise ValueError(f"{path}:{k + 1}: not a line of numbers separated by single spaces: {lines[k]!r}")
        if len(values) not in counts:
            raise ValueError(f"{path}:{k + 1}: expected {' or '.join(map(str, counts))} numbers, got {len(values)}")
        return values

    if len(lines) < 4:
        raise ValueError(f"{path}: too short for a SparkRocks input (origin, box, faces, empty line, joint sets)")
    origin = np.array(numbers(0, [3]))
    box = numbers(1, [6])
    lo, hi = np.array(box[:3]), np.array(box[3:])
    try:
        blank = lines.index("", 2)
    except ValueError:
        raise ValueError(f"{path}: no empty line separating the rock-volume faces from the joint sets")
    normals, offsets = [], []
    for k in range(2, blank):
        strike, dip, x, y, z, _phi, _c = numbers(k, [7])
        n = sparkrocks_normal(strike, dip)
        d = n @ (np.array([x, y, z]) - origin)
        if d <= 0:  # SparkRocks turns each face's normal away from the origin
            n, d = -n, -d
        normals.append(n)
        offsets.append(d + n @ origin)
    region = Region([(np.array(normals), np.array(offsets))])
    sets = []
    corners_lo = [lo, np.array([hi[0], lo[1], lo[2]]), np.array([hi[0], hi[1], lo[2]]),
                  np.array([lo[0], hi[1], lo[2]])]
    for k in range(blank + 1, len(lines)):
        values = numbers(k, [6, 9, 10])
        strike, dip, spacing, persistence, phi, cohesion = values[:6]
        if persistence != 100.0:
            raise ValueError(f"{path}:{k + 1}: persistence {persistence} %: SparkRocks generates persistent joints "
                             f"only (100); give non-persistent sets as rockscour JointSet(radius=...)")
        if any(v != 0 for v in values[6:]):
            raise ValueError(f"{path}:{k + 1}: non-zero standard deviations: SparkRocks refuses stochastic sets too; "
                             f"use JointSet(fisher_kappa=..., spacing_law=...)")
        n = sparkrocks_normal(strike, dip)
        # SparkRocks starts a set at the lower corner of the box diagonal most parallel to its normal.
        start = max(corners_lo, key=lambda c: abs((hi + lo - 2 * c) @ n / np.linalg.norm(hi + lo - 2 * c)))
        sets.append(JointSet(normal=n, spacing=spacing, origin=start, friction_angle=math.radians(phi),
                             cohesion=cohesion, name=f"line {k + 1}"))
    return RockMass(region, sets, **options)


__all__ = ["Region", "JointSet", "Joint", "IntactRock", "RockMass", "normal_from_orientation", "orientation_of",
           "read_sparkrocks", "sparkrocks_normal", "FACE_REGION", "FACE_FICTITIOUS"]

"""Polyhedral rock blocks as YADE bodies (importable inside YADE only).

:func:`block` is to rockscour what ``utils.polyhedron`` is to YADE: a body
with a YADE ``Polyhedra`` shape (so YADE's viewer and VTK exporters show it),
its mass and inertia, and a :class:`BlockMat` carrying the joint law's
parameters. :class:`~rockscour.block_engine.BlockEngine` gives such bodies
their contacts; NewtonIntegrator moves them.
"""

import numpy as np
import yade.utils as _yu
import yade.wrapper as _yw
from yade.minieigenHP import Vector3

from . import _core
from .blocks import box, box_wall_slabs, plane_slab, rotate
from .yade_engine import declared, documented, sameObject, setAttributes

O = _yw.Omega()


@documented
@declared("block_material", leave=("density",))
class BlockMat(_yw.Material):
    """Material of polyhedral rock blocks: the joint law of Hart, Cundall &
    Lemos (1988) as in 3DEC. Joint stiffnesses are per unit contact area;
    cohesion and tensile strength are stresses, active once a joint is
    bonded (BlockEngine.bondContacts()) and lost at its first failure. Two
    materials in contact combine stiffnesses by the harmonic mean and
    strengths by the weaker side. ``density`` [kg/m^3] is YADE's Material
    attribute (default here the block material table's)."""

    def __init__(self, density=None, label="", **kw):
        density = _DENSITY.default if density is None else density
        density = _core.check_parameter("block_material", "density", density, "BlockMat.density", "engine")
        _yw.Material.__init__(self, density=density, label=label)
        setAttributes(self, kw)

    def parameters(self):
        """Keyword arguments of BlockSystem.add_material (snake_case, as the core's table names them)."""
        return {p.name: self.density if p.name == "density" else getattr(self, p.spelled("engine"))
                for p in _core.parameters("block_material")}


_DENSITY = next(p for p in _core.parameters("block_material") if p.name == "density")


def defaultBlockMat():
    """The BlockMat labelled 'rockscour-default' in O.materials, made if missing."""
    for m in O.materials:
        if isinstance(m, BlockMat) and m.label == "rockscour-default":
            return m
    m = BlockMat(label="rockscour-default")
    O.materials.append(m)
    return m


def _blockMat(material):
    if isinstance(material, (int, np.integer)) and material < 0:
        return defaultBlockMat()
    m = O.materials[material] if isinstance(material, (int, np.integer, str)) else material
    if not isinstance(m, BlockMat):
        raise TypeError(f"material = {material!r} is a {type(m).__name__}: blocks need a rockscour BlockMat "
                        f"(O.materials.append(BlockMat(...)))")
    return m


def block(vertices=None, planes=None, material=-1, fixed=False, color=None, wire=False, highlight=False,
          mask=1):
    """A polyhedral rock block body, from its corners or its face planes.

    :param vertices: corners (k, 3) [m], world coordinates; the block is their convex hull.
    :param planes: or ``(normals (k, 3), distances (k,))``: faces n . x <= d [m], world coordinates.
    :param material: a BlockMat, its index or label in O.materials; -1: :func:`defaultBlockMat`.
    :param fixed: a wall (blocked in all six degrees of freedom).
    :param color, wire, highlight: YADE display of the Polyhedra shape.
    :param mask: YADE's body mask (BlockEngine.mask selects bodies by it).

    Open, non-convex or degenerate input is refused, naming the culprit. The
    body's position is the centroid and its orientation the principal axes,
    as YADE's own ``utils.polyhedron`` does."""
    if (vertices is None) == (planes is None):
        raise TypeError("block(): give either vertices or planes")
    if vertices is not None:
        shape = _core.ConvexBlock.from_vertices(np.asarray(vertices, dtype=float))
    else:
        normals, distances = planes
        shape = _core.ConvexBlock.from_planes(np.asarray(normals, dtype=float), list(map(float, distances)))
    return _bodyOf(shape, _blockMat(material), fixed, color, wire, highlight, mask)


def boxBlock(center, extents, material=-1, fixed=False, **kw):
    """A rectangular block with edges along x, y, z: ``extents`` full sizes
    (a, b, c) [m], centred at ``center`` [m]. Other arguments as :func:`block`."""
    return _bodyOf(box(*extents, centre=center), _blockMat(material), fixed, **kw)


def planeWall(point, normal, extent, thickness=None, material=-1, **kw):
    """A fixed square slab whose top face lies in the plane through ``point``
    [m] with outward ``normal``: side ``extent`` [m], ``thickness`` [m]
    (default extent / 10). Other arguments as :func:`block`."""
    return _bodyOf(plane_slab(point, normal, extent, thickness), _blockMat(material), True, **kw)


def boxWalls(lo, hi, thickness, lid=False, material=-1, **kw):
    """Fixed walls around the box [lo, hi] [m]: floor, four sides (and a lid),
    each ``thickness`` [m] thick, outside the box. Returns a list of bodies."""
    return [_bodyOf(s, _blockMat(material), True, **kw) for s in box_wall_slabs(lo, hi, thickness, lid)]


class RockMassFaces:
    """What BlockEngine needs of a rock mass besides the bodies: the joint
    sets' strengths and the intact rock's (rockscour.rockmass), shared by
    every body of one mass (``body.rockscourRockMass``)."""

    def __init__(self, mass):
        self.sets, self.intact = mass.joint_strengths()
        self.planeCount = 1 + max((max(mass.face_planes(i)) for i in range(len(mass))), default=-1)

    def saved(self):
        """The table as a checkpoint keeps it (JSON: lists of numbers)."""
        return {"sets": [list(map(float, s)) for s in self.sets], "intact": list(map(float, self.intact)),
                "planeCount": int(self.planeCount)}

    @classmethod
    def fromSaved(cls, saved):
        """The table back from :meth:`saved`."""
        table = cls.__new__(cls)
        table.sets = [tuple(s) for s in saved["sets"]]
        table.intact, table.planeCount = tuple(saved["intact"]), saved["planeCount"]
        return table


# Rock-mass face tags of the bodies rockscour.load brought back: body id ->
# (the body, (faces, table)). A Python attribute does not stay on a body YADE
# made itself (YADE makes a new Python wrapper at each access), so they are
# kept here, for that body only (not for another put in its slot later).
_LOADED_TAGS = {}


def rockMassTags(i, b):
    """(rockscourFaces, rockscourRockMass) of body ``b`` (id ``i``): its rock mass's
    face tags (:func:`rockMass`), or (None, None) for a block of no rock mass."""
    faces = getattr(b, "rockscourFaces", None)
    if faces is not None:
        return faces, b.rockscourRockMass
    body, tags = _LOADED_TAGS.get(i, (None, (None, None)))
    return tags if sameObject(body, b) else (None, None)


def rockMass(mass, material=-1, fixed=None, color=None, wire=False, mask=1):
    """The blocks of a :class:`rockscour.rockmass.RockMass` as YADE bodies,
    for ``O.bodies.append(...)``:

    :param mass: the rock mass.
    :param material: a BlockMat (its stiffnesses, density and, for faces that
        are not joints of a set, its strengths), index or label; -1: the default.
    :param fixed: None, a callable of a block's centroid, or a plane (point,
        normal): blocks whose centroid lies on the normal's negative side
        (below a basal plane with normal up) are fixed.

    Each body keeps its faces' joint set and plane (``body.rockscourFaces``),
    so the BlockEngine gives a contact along faces of one joint the set's
    friction, cohesion and tension, and bonds fictitious faces with the
    intact rock's strength (not kept by O.save)."""
    from .rockmass import RockMass
    if not isinstance(mass, RockMass):
        raise TypeError(f"mass must be a rockscour.rockmass.RockMass, not {type(mass).__name__}")
    mat = _blockMat(material)
    table = RockMassFaces(mass)
    mask_fixed = mass.fixed_mask(fixed)
    bodies = []
    for i in range(len(mass)):
        shape = mass.block(i)
        b = _bodyOf(shape, mat, bool(mask_fixed[i]), color, wire, False, mask)
        # the faces' outward normals in the body's frame (YADE's Polyhedra frame)
        conj = np.array(b.state.ori.__getinitargs__()) * np.array([1.0, -1.0, -1.0, -1.0])  # (w, x, y, z)
        b.rockscourFaces = (rotate(conj, np.asarray(shape.normals)), mass.face_kinds(i), mass.face_planes(i))
        b.rockscourRockMass = table
        bodies.append(b)
    return bodies


def _bodyOf(shape, mat, fixed, color=None, wire=False, highlight=False, mask=1):
    b = _yw.Body()
    b.shape = _yw.Polyhedra(v=[Vector3(*v) for v in shape.vertices], color=color or _yu.randomColor(),
                            wire=wire, highlight=highlight)
    # YADE's Polyhedra frame (its centroid and principal axes) is the body
    # frame, as in utils.polyhedron; so are its volume and inertia (they
    # agree with the ConvexBlock's to round-off, tested).
    _yu._commonBodySetup(b, b.shape.GetVolume(), b.shape.GetInertia(), mat, pos=b.shape.GetCentroid(),
                         noBound=True, fixed=fixed)
    b.aspherical = True
    b.state.ori = b.shape.GetOri()
    b.mask = mask
    return b


__all__ = ["BlockMat", "defaultBlockMat", "block", "boxBlock", "planeWall", "boxWalls", "rockMass", "RockMassFaces"]

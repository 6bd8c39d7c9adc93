"""Rock mass generator (rockscour.rockmass, pkg/dem/RockMass.hpp): geometry of
the blocks against exact counts and volumes, reproducibility, SparkRocks
input, joint properties in the contact law, and kinematic limits with the DEM."""
import math

import numpy as np
import pytest

from rockscour import _core
from rockscour import rockmass as rm

BOX_LO, BOX_HI = np.array([0.0, 0.0, 0.0]), np.array([4.0, 3.0, 2.0])
BOX_VOLUME = float(np.prod(BOX_HI - BOX_LO))

OBLIQUE = [dict(dip=34, dip_direction=20, spacing=0.37), dict(dip=70, dip_direction=200, spacing=0.5),
           dict(dip=62, dip_direction=300, spacing=0.3)]


def oblique_mass(**kw):
    return rm.RockMass(rm.Region.box(BOX_LO, BOX_HI), [rm.JointSet(**s) for s in OBLIQUE], **kw)


def test_orthogonal_persistent_sets_give_exactly_the_product_of_the_counts():
    spacings = (1.0, 0.5, 0.25)
    sets = [rm.JointSet(normal=np.eye(3)[a], spacing=spacings[a]) for a in range(3)]
    mass = rm.RockMass(rm.Region.box(BOX_LO, BOX_HI), sets)
    expected = int(np.prod([(BOX_HI[a] - BOX_LO[a]) / spacings[a] for a in range(3)]))
    assert len(mass) == expected == 4 * 6 * 8
    assert np.allclose(mass.volumes, np.prod(spacings), rtol=1e-13)
    assert abs(mass.volumes.sum() - BOX_VOLUME) <= 1e-12 * BOX_VOLUME


def test_oblique_sets_volumes_sum_to_the_region_and_blocks_match_point_sampling():
    mass = oblique_mass()
    total = mass.volumes.sum()
    print(f"oblique: {len(mass)} blocks, volume error {abs(total - BOX_VOLUME) / BOX_VOLUME:.2e}")
    assert abs(total - BOX_VOLUME) <= 1e-12 * BOX_VOLUME
    # Independent count: a block of persistent sets in a convex region is one
    # cell of the planes' arrangement, named by how many planes of each set
    # lie below a point. Every block's centroid names a different cell, and
    # random points find only those cells, each block with the frequency of its volume.
    normals = [rm.normal_from_orientation(s["dip"], s["dip_direction"]) for s in OBLIQUE]
    spacing = [s["spacing"] for s in OBLIQUE]

    def cell(points):
        return [tuple(int(math.floor(p @ n / d)) for n, d in zip(normals, spacing)) for p in points]

    block_cells = cell(mass.centroids)
    assert len(set(block_cells)) == len(mass)
    rng = np.random.default_rng(1)
    samples = BOX_LO + (BOX_HI - BOX_LO) * rng.random((200_000, 3))
    hits = {}
    for c in cell(samples):
        hits[c] = hits.get(c, 0) + 1
    assert set(hits) <= set(block_cells)
    expected = mass.volumes / BOX_VOLUME * len(samples)
    big = expected > 50  # missed with probability below e^-50
    found = np.array([hits.get(c, 0) for c in block_cells])
    assert np.all(found[big] > 0)
    # counts agree with the volumes within 5 standard deviations
    assert np.all(np.abs(found[big] - expected[big]) < 5 * np.sqrt(expected[big]) + 1)
    print(f"sampling: {len(hits)} cells hit of {len(mass)} blocks ({int(big.sum())} large enough to be sure)")


def test_no_two_blocks_overlap_and_every_face_is_a_set_or_region_plane():
    mass = oblique_mass()
    normals = [rm.normal_from_orientation(s["dip"], s["dip_direction"]) for s in OBLIQUE]
    blocks = [mass.block(i) for i in range(len(mass))]
    centres = mass.centroids
    radii = np.array([np.linalg.norm(b.vertices - c, axis=1).max() for b, c in zip(blocks, centres)])
    size = np.cbrt(BOX_VOLUME)
    checked = 0
    for i in range(len(blocks)):
        near = np.nonzero(np.linalg.norm(centres[i + 1:] - centres[i], axis=1) < radii[i] + radii[i + 1:])[0] + i + 1
        for j in near:
            clearance = _core.block_overlap(blocks[i], blocks[j])["clearance"]
            assert clearance >= -1e-9 * size, (i, j, clearance)
            checked += 1
    print(f"{checked} candidate pairs, none overlapping")
    assert checked > len(blocks)
    axes = list(np.eye(3)) + list(-np.eye(3))
    for i in range(len(mass)):
        for n, kind in zip(blocks[i].normals, mass.face_kinds(i)):
            if kind >= 0:
                assert abs(abs(n @ normals[kind]) - 1) < 1e-12
            else:
                assert kind == rm.FACE_REGION and max(n @ a for a in axes) > 1 - 1e-12


def test_same_seed_gives_the_same_blocks_bitwise_and_another_seed_others():
    sets = [rm.JointSet(dip=40, dip_direction=120, spacing=0.5, spacing_law="exponential", fisher_kappa=40),
            rm.JointSet(dip=80, dip_direction=10, spacing=0.6, spacing_law="log_normal", spacing_deviation=0.2),
            rm.JointSet(dip=10, dip_direction=250, spacing=0.8, radius=0.6)]

    def corners(seed):
        mass = rm.RockMass(rm.Region.box(BOX_LO, BOX_HI), sets, seed=seed)
        return [np.asarray(mass.blocks.corners(i)) for i in range(len(mass))], mass

    a, mass = corners(7)
    b, _ = corners(7)
    c, _ = corners(8)
    assert len(a) == len(b) and all(np.array_equal(x, y) for x, y in zip(a, b))
    assert len(a) != len(c) or any(not np.array_equal(x, y) for x, y in zip(a, c))
    assert abs(mass.volumes.sum() - BOX_VOLUME) <= 1e-12 * BOX_VOLUME
    kinds = {k for i in range(len(mass)) for k in mass.face_kinds(i)}
    assert {0, 1, 2, rm.FACE_FICTITIOUS} <= kinds


def test_a_disc_joint_cuts_only_within_its_extent_and_leaves_fictitious_faces():
    radius = 0.7
    joint = rm.Joint(point=(2.0, 1.5, 1.0), dip=0, dip_direction=0, radius=radius)
    mass = rm.RockMass(rm.Region.box(BOX_LO, BOX_HI), [rm.JointSet(joints=[joint], friction_angle=0.3)])
    assert abs(mass.volumes.sum() - BOX_VOLUME) <= 1e-12 * BOX_VOLUME
    joint_area, fictitious = 0.0, 0
    for i in range(len(mass)):
        b = mass.block(i)
        for f, kind in enumerate(mass.face_kinds(i)):
            corners = b.vertices[b.faces[f]]
            if kind == 0:
                # a joint face lies in z = 1 and inside the octagon of the disc
                assert np.allclose(corners[:, 2], 1.0, atol=1e-12)
                assert np.all(np.linalg.norm(corners[:, :2] - (2.0, 1.5), axis=1) <= radius + 1e-12)
                c = corners - corners.mean(axis=0)
                joint_area += 0.5 * abs(sum(np.cross(c[k], c[(k + 1) % len(c)])[2] for k in range(len(c))))
            fictitious += kind == rm.FACE_FICTITIOUS
    octagon = 0.5 * 8 * radius ** 2 * math.sin(2 * math.pi / 8)
    assert abs(joint_area / 2 - octagon) < 1e-12 * octagon  # both faces of the joint
    assert fictitious > 0


def test_non_convex_region_as_a_union_has_fictitious_seams():
    lower = rm.Region.box((0, 0, 0), (4, 3, 1))
    upper = rm.Region.box((0, 0, 1), (2, 3, 2))  # a bench: the upper half covers x < 2 only
    mass = rm.RockMass(rm.Region.union(lower, upper), [rm.JointSet(normal=(0, 1, 0), spacing=1.0)])
    assert len(mass) == 6
    assert abs(mass.volumes.sum() - 18.0) <= 1e-12 * 18.0
    seams = [i for i in range(len(mass)) if rm.FACE_FICTITIOUS in mass.face_kinds(i)]
    assert len(seams) == 6  # every block touches the seam z = 1 (0 < x < 2)
    with pytest.raises(ValueError, match="overlap"):
        rm.RockMass(rm.Region.union(rm.Region.box((0, 0, 0), (2, 2, 2)), rm.Region.box((1, 1, 1), (3, 3, 3))), [])
    # pieces touching along an edge only share no face: no seam
    edge = rm.RockMass(rm.Region.union(rm.Region.box((0, 0, 0), (1, 1, 1)), rm.Region.box((1, 0, 1), (2, 1, 2))), [])
    assert all(rm.FACE_FICTITIOUS not in edge.face_kinds(i) for i in range(len(edge)))


def test_min_radius_and_aspect_ratio_reject_cuts_but_keep_the_volume():
    free = oblique_mass()
    limited = oblique_mass(min_radius=0.06, max_aspect_ratio=6)
    assert len(limited) < len(free) and limited.blocks.rejected_cuts > 0
    assert abs(limited.volumes.sum() - BOX_VOLUME) <= 1e-12 * BOX_VOLUME
    # blocks made by an accepted cut respect the limits; blocks left uncut were
    # not made by a cut that broke them
    for i in range(len(limited)):
        r = limited.blocks.inscribed_radius(i)
        corners = np.asarray(limited.blocks.corners(i))
        bounding = np.linalg.norm(corners - corners.mean(axis=0), axis=1).max()
        assert r >= 0.06 - 1e-12 and bounding <= 6 * r * (1 + 1e-12)


SPARKROCKS_README = """0.0 0.0 0.0
-2.0 -2.0 -2.0 2.0 2.0 2.0
0.0 90.0 0.0 -1.0 0.0 30.0 0.0
0.0 90.0 0.0 1.0 0.0 30.0 0.0
90.0 90.0 -1.0 0.0 0.0 30.0 0.0
90.0 90.0 1.0 0.0 0.0 30.0 0.0
0.0 0.0 0.0 0.0 -1.0 30.0 0.0
0.0 0.0 0.0 0.0 1.0 30.0 0.0

34.0 23.0 1.0 100.0 30.0 0.0
192.0 47.0 0.7 100.0 30.0 0.0
321.0 62.0 0.4 100.0 30.0 0.0
"""


def test_sparkrocks_readme_input_gives_blocks_filling_its_cube(tmp_path):
    # SparkRocks' README example (its line 4 reads "1.0.0", a typo its own
    # parser rejects; written here as the y = 1 face it stands for).
    path = tmp_path / "readme.txt"
    path.write_text(SPARKROCKS_README)
    mass = rm.read_sparkrocks(path)
    print(f"SparkRocks README input: {len(mass)} blocks, volume {mass.volumes.sum():.15f} (cube [-1, 1]^3 = 8)")
    assert abs(mass.volumes.sum() - 8.0) <= 1e-12 * 8.0
    assert len(mass) > 20
    assert [js.spec.friction_angle for js in mass.joint_sets] == [pytest.approx(math.radians(30))] * 3
    bad = tmp_path / "bad.txt"
    bad.write_text(SPARKROCKS_README.replace("0.0 90.0 0.0 1.0 0.0 30.0 0.0", "0.0 90.0 0.0 1.0.0 0.0 30.0 0.0"))
    with pytest.raises(ValueError, match=r"bad.txt:4"):
        rm.read_sparkrocks(bad)
    nonpersistent = tmp_path / "np.txt"
    nonpersistent.write_text(SPARKROCKS_README.replace("34.0 23.0 1.0 100.0", "34.0 23.0 1.0 70.0"))
    with pytest.raises(ValueError, match="persistence"):
        rm.read_sparkrocks(nonpersistent)


@pytest.mark.parametrize("kw, match", [
    (dict(spacing=0.0), "spacing"), (dict(spacing=-1.0), "spacing"), (dict(spacing=float("nan")), "spacing"),
    (dict(spacing=1.0, dip=float("nan")), "dip"), (dict(spacing=1.0, dip=95), "dip"),
    (dict(spacing=1.0, spacing_law="gamma"), "spacing_law"),
    (dict(spacing=1.0, spacing_law="log_normal"), "spacing_deviation"),
    (dict(spacing=1.0, fisher_kappa=-1), "fisher_kappa"),
    (dict(spacing=1.0, friction_angle=30), "friction_angle"),
])
def test_bad_joint_sets_are_refused_naming_the_parameter(kw, match):
    args = dict(dip=30, dip_direction=10)
    args.update(kw)
    with pytest.raises(ValueError, match=match):
        rm.RockMass(rm.Region.box(BOX_LO, BOX_HI), [rm.JointSet(**args)])


def test_open_region_and_too_many_blocks_are_refused():
    with pytest.raises(ValueError, match="open"):
        # a box without its lid: five planes, open upwards
        axes = np.vstack([np.eye(3)[:2], -np.eye(3)])
        rm.RockMass(rm.Region([(axes, [1.0, 1.0, 1.0, 1.0, 1.0])]), [])
    sets = [rm.JointSet(normal=np.eye(3)[a], spacing=0.01) for a in range(3)]
    with pytest.raises(ValueError, match=r"about .* blocks, more than max_blocks"):
        rm.RockMass(rm.Region.box(BOX_LO, BOX_HI), sets, max_blocks=1e6)


def test_generation_is_the_same_on_one_and_two_threads():
    import subprocess
    import sys
    code = ("import numpy as np, hashlib; from rockscour import rockmass as rm;"
            "m = rm.RockMass(rm.Region.box((0,0,0),(4,3,2)), [rm.JointSet(dip=34, dip_direction=20, spacing=0.2),"
            "rm.JointSet(dip=70, dip_direction=200, spacing=0.3, radius=0.5, fisher_kappa=30)], seed=3);"
            "h = hashlib.sha256(); [h.update(np.asarray(m.blocks.corners(i)).tobytes()) for i in range(len(m))];"
            "print(len(m), h.hexdigest())")
    out = {t: subprocess.run([sys.executable, "-c", code], env={**__import__("os").environ, "OMP_NUM_THREADS": str(t)},
                             capture_output=True, text=True, check=True).stdout for t in (1, 2)}
    assert out[1] == out[2]


# ------------------------------------------------------------ with the DEM

def _slide_distance(psi_deg, factor_of_safety, material_friction, steps=4000):
    """A box cut by one joint dipping psi: the lower part fixed, the upper
    part free on the joint whose set friction gives the factor of safety
    tan(phi) / tan(psi). Returns the upper block's displacement [m] after
    `steps` steps, and the mass."""
    phi = math.atan(factor_of_safety * math.tan(math.radians(psi_deg)))
    joint = rm.Joint(point=(1.0, 0.5, 1.0), dip=psi_deg, dip_direction=90)
    mass = rm.RockMass(rm.Region.box((0, 0, 0), (2, 1, 2)), [rm.JointSet(joints=[joint], friction_angle=phi)])
    assert len(mass) == 2
    system = _core.BlockSystem()
    material = system.add_material(normal_stiffness=1e9, shear_stiffness=1e9, friction_angle=material_friction,
                                   normal_damping=0.3)
    below = int(np.argmin(mass.centroids[:, 2]))
    ids = mass.add_to(system, material, fixed=lambda c: c[2] < mass.centroids[below, 2] + 1e-9)
    system.time_step = 0.3 * system.critical_time_step
    start = np.array(system.positions[1 - below])
    system.step(steps)
    return np.linalg.norm(np.array(system.positions[1 - below]) - start), system, ids


def mass_centroids(system):
    return np.array(system.positions)[:, 2]


@pytest.mark.parametrize("factor_of_safety, slides", [(0.9, True), (1.1, False)])
def test_planar_sliding_on_a_daylighting_joint_follows_the_set_friction(factor_of_safety, slides):
    # The material's friction is the opposite case's, so only the set's
    # friction, carried by the joint faces, can give the expected outcome.
    psi = 35.0
    other = math.atan((1.1 if slides else 0.9) * math.tan(math.radians(psi)))
    distance, system, _ = _slide_distance(psi, factor_of_safety, material_friction=other)
    t = system.time
    g = 9.81
    phi = math.atan(factor_of_safety * math.tan(math.radians(psi)))
    analytic = 0.5 * g * (math.sin(math.radians(psi)) - math.cos(math.radians(psi)) * math.tan(phi)) * t * t
    print(f"FS {factor_of_safety}: moved {distance:.3e} m in {t:.3f} s (rigid sliding {max(analytic, 0):.3e} m)")
    # The kinematic limit, not the sliding law (test_dem_motion checks that):
    # the block rocks on its elastic contact after its release, which adds
    # 5-20 % to the rigid distance (measured), so only the side of the limit is asserted.
    speed = np.linalg.norm(system.velocities[1 - int(np.argmin(mass_centroids(system)))])
    if slides:
        assert distance > 0.5 * analytic and speed > 0.5 * analytic * 2 / t
    else:
        # elastic deflection only: a few times m g / (kn A) (1.7e-5 m here)
        assert distance < 5e-4 and speed < 1e-3


def _wedge(factor_of_safety, steps=4000):
    """A symmetric wedge on two joint sets whose line of intersection plunges
    psi_i = 30 degrees out of the face x = 4 of a box; the rest fixed. The
    sets' friction gives the Hoek & Bray (1981) factor of safety from the
    wedge's equilibrium: normal reactions N_A, N_B balance the weight across
    the line of intersection, FS = (N_A + N_B) tan(phi) / (W sin psi_i)."""
    psi, theta = math.radians(30.0), math.radians(50.0)
    line = np.array([math.cos(psi), 0.0, -math.sin(psi)])    # down the line of intersection
    across = np.array([math.sin(psi), 0.0, math.cos(psi)])   # up, perpendicular to the line
    n_a = math.cos(theta) * across + math.sin(theta) * np.array([0.0, 1.0, 0.0])
    n_b = math.cos(theta) * across - math.sin(theta) * np.array([0.0, 1.0, 0.0])
    weight_across = -np.array([0.0, 0.0, 1.0]) - (-np.array([0.0, 0.0, 1.0]) @ line) * line  # per unit W
    reactions = np.linalg.lstsq(np.column_stack([n_a, n_b]), -weight_across, rcond=None)[0]
    tan_phi = factor_of_safety * math.sin(psi) / reactions.sum()
    phi = math.atan(tan_phi)
    point = np.array([2.0, 0.0, 1.2])
    sets = [rm.JointSet(joints=[rm.Joint(point=point, normal=n)], friction_angle=phi, name=name)
            for n, name in ((n_a, "A"), (n_b, "B"))]
    mass = rm.RockMass(rm.Region.box((0, -3, 0), (4, 3, 3)), sets)
    above = lambda c: (c - point) @ n_a > 0 and (c - point) @ n_b > 0  # noqa: E731
    wedge = [i for i, c in enumerate(mass.centroids) if above(c)]
    assert len(wedge) == 1
    system = _core.BlockSystem()
    # the material's own friction would hold the wedge in either case
    material = system.add_material(normal_stiffness=1e9, shear_stiffness=1e9, friction_angle=1.2, normal_damping=0.3)
    mass.add_to(system, material, fixed=lambda c: not above(c))
    system.time_step = 0.3 * system.critical_time_step
    start = np.array(system.positions[wedge[0]])
    system.step(steps)
    moved = np.array(system.positions[wedge[0]]) - start
    t = system.time
    rigid = 0.5 * 9.81 * (math.sin(psi) - reactions.sum() * tan_phi) * t * t
    return moved, line, rigid, np.linalg.norm(system.velocities[wedge[0]]), t, reactions


@pytest.mark.parametrize("factor_of_safety, slides", [(0.9, True), (1.1, False)])
def test_wedge_slides_below_and_holds_above_the_hoek_bray_factor_of_safety(factor_of_safety, slides):
    moved, line, rigid, speed, t, reactions = _wedge(factor_of_safety)
    distance = np.linalg.norm(moved)
    print(f"wedge FS {factor_of_safety}: N_A + N_B = {reactions.sum():.4f} W (wedge factor "
          f"{reactions.sum() / math.cos(math.radians(30)):.4f}); moved {distance:.3e} m in {t:.3f} s, "
          f"{moved @ line / max(distance, 1e-300):.4f} along the line (rigid {max(rigid, 0):.3e} m)")
    if slides:
        assert distance > 0.5 * rigid and moved @ line > 0.99 * distance and speed > 0.5 * rigid * 2 / t
    else:
        assert distance < 5e-4 and speed < 1e-3


def test_json_and_vtk_output_read_back(tmp_path):
    import json
    mass = oblique_mass()
    mass.write_json(tmp_path / "blocks.json")
    data = json.loads((tmp_path / "blocks.json").read_text())
    assert len(data["blocks"]) == len(mass)
    assert sum(b["volume"] for b in data["blocks"]) == pytest.approx(BOX_VOLUME, rel=1e-12)
    assert {f["joint_set"] for b in data["blocks"] for f in b["faces"]} == {-1, 0, 1, 2}
    mass.write_vtk(tmp_path / "blocks.vtu")
    from vtkmodules.vtkFiltersVerdict import vtkCellSizeFilter
    from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader
    reader = vtkXMLUnstructuredGridReader()
    reader.SetFileName(str(tmp_path / "blocks.vtu"))
    reader.Update()
    grid = reader.GetOutput()
    assert grid.GetNumberOfCells() == len(mass)
    sizes = vtkCellSizeFilter()
    sizes.SetInputData(grid)
    sizes.Update()
    from vtkmodules.util.numpy_support import vtk_to_numpy
    volume = vtk_to_numpy(sizes.GetOutput().GetCellData().GetArray("Volume"))
    assert np.allclose(volume, mass.volumes, rtol=1e-9)  # VTK's own polyhedron volumes
    assert np.array_equal(vtk_to_numpy(grid.GetCellData().GetArray("block_id")), np.arange(len(mass)))
    from vtkmodules.vtkIOXML import vtkXMLPolyDataReader
    faces = vtkXMLPolyDataReader()
    faces.SetFileName(str(tmp_path / "blocks.faces.vtp"))
    faces.Update()
    sets = vtk_to_numpy(faces.GetOutput().GetCellData().GetArray("joint_set"))
    assert len(sets) == sum(len(mass.face_kinds(i)) for i in range(len(mass)))
    assert np.array_equal(sets, [k for i in range(len(mass)) for k in mass.face_kinds(i)])

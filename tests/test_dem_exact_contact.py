"""Blocks exactly touching (face on face, a face on its mirror image, vertex
on face, edge on edge, rotated stacks): the overlap is zero or below
round-off, so no normal is defined by it. Such pairs carry no overlap force;
nothing turns non-finite, and a stack under gravity settles. A rock mass cut
from joint sets is made of exactly these contacts."""
import numpy as np
import pytest

from rockscour import blocks
from rockscour.validation import contact_fuzz

ROTATION = (0.6081197722820927, -0.6923999500576048, 0.38460302948934044, 0.05341499253415268)


def test_face_to_face_boxes_reproducer():
    """Two cubes face to face under a general rotation (the pose that turned
    every state to NaN at the first step): no overlap beyond round-off and no
    gravity, so no force, and nothing moves."""
    system = blocks.BlockSystem(gravity=(0, 0, 0))
    m = system.add_material()
    for z in (0.05, 0.15):
        blocks.add_block(system, blocks.box(.1, .1, .1, centre=(0, 0, z)), m, rotation=ROTATION)
    system.time_step = 0.5 * system.critical_time_step
    before = system.positions.copy()
    system.step(100)
    assert np.isfinite(system.positions).all()
    assert np.abs(system.positions - before).max() < 1e-12
    assert all(np.isfinite(np.asarray(v, dtype=float)).all() for k, v in system.contacts().items() if k != "blocks")


FAR = ((0.0, 0.0, 0.0), (1e6, 0.0, 0.0), (0.0, 0.0, 0.0), (7e5, -7e5, 300.0))


@pytest.mark.parametrize("solver", ["dedicated", "glpk"])
def test_exact_contact_classes_stay_finite(solver):
    """12 000 pairs (dedicated solver; 2 400 with GLPK, the reference): four
    exact-contact classes, each exactly touching, 1e-12 of the size apart and
    1e-12 into each other, random rotations, blocks of 1 mm to 100 m, half at
    the origin and half at 1e6 m, one step each: nothing refused, raised or
    non-finite, nothing moved by more than 1e-9 of its size (no gravity)."""
    r = contact_fuzz.run(12_000 if solver == "dedicated" else 2_400, seed=2026, sizes=(1e-3, 1e2), centres=FAR,
                         solver=solver)
    print(f"{r['pairs']} pairs in {r['seconds']:.1f} s: {r['classes']}")
    bad = {k: v for k, v in r["classes"].items() if v["refused"] or v["non_finite"] or v["moved"]}
    assert not bad, f"{bad}; first: {r['first']}"


@pytest.mark.parametrize("damping", [0.0, 0.3])
def test_rotated_stacks_of_three_cubes_settle(damping):
    """60 stacks of three cubes exactly face to face on a floor, each stack
    under a random rotation of the whole (the faces meet at a general angle),
    gravity along the stack: every state finite, and each cube stays where it
    was put to within the elastic settlement of the joints below it."""
    rng = np.random.default_rng(7)
    g, jkn, rho, h = 9.81, 1e10, 2600.0, 0.1
    for _ in range(60):
        q = contact_fuzz.random_rotation(rng)
        up = blocks.rotate(q, np.array([[0.0, 0.0, 1.0]]))[0]
        system = blocks.BlockSystem(gravity=tuple(-g * up), damping=damping)
        mat = system.add_material(density=rho, normal_stiffness=jkn, shear_stiffness=jkn, normal_damping=0.5)
        blocks.add_block(system, blocks.box(1, 1, 0.1, centre=(0, 0, -0.05)), mat, rotation=q, fixed=True)
        for z in (0.05, 0.15, 0.25):
            blocks.add_block(system, blocks.box(h, h, h, centre=(0, 0, z)), mat, rotation=q)
        system.time_step = 0.5 * system.critical_time_step
        before = system.positions.copy()
        system.step(400)
        assert np.isfinite(system.positions).all()
        # joint k from the top carries k cubes: static closure k rho g h / jkn,
        # the top cube sinks by the sum (6 of them); dynamic overshoot at most 2x
        settlement = 6 * rho * g * h / jkn
        assert np.abs(system.positions[1:] - before[1:]).max() < 2 * settlement + 1e-12



def _placed(pairs, rotation=(1.0, 0.0, 0.0, 0.0), stiffness=1e10):
    """A system of cubes (edge, centre z) and the error of its first step, or None."""
    system = blocks.BlockSystem(gravity=(0, 0, 0))
    m = system.add_material(normal_stiffness=stiffness, shear_stiffness=stiffness)
    for edge, z in pairs:
        blocks.add_block(system, blocks.box(edge, edge, edge, centre=(0, 0, z)), m, rotation=rotation)
    system.time_step = 0.5 * system.critical_time_step
    try:
        system.step(1)
    except blocks.BlockDivergenceError as e:
        print(e)
        return e
    return None


@pytest.mark.parametrize("rotation", [(1.0, 0.0, 0.0, 0.0), ROTATION])
def test_blocks_placed_inside_each_other_are_named(rotation):
    """Two blocks at one pose (no direction to push them apart: the overlap's
    normal is undefined) and a block inside a larger one are refused at step 0
    saying what is wrong, not as an infinite overlap of a too soft contact."""
    for pairs, share in (([(0.1, 0.05), (0.1, 0.05)], "100 %"), ([(0.1, 0.05), (0.04, 0.05)], "100 %")):
        e = _placed(pairs, rotation)
        assert e is not None and e.step == 0
        text = str(e)
        assert "blocks 0 and 1 at step 0 share " + share in text and "inside the other as placed" in text
        assert "inf" not in text and "stiffness" not in text
    # deep but not nested: the depth, as placed
    e = _placed([(0.1, 0.05), (0.1, 0.09)], rotation)
    assert e is not None and "blocks 0 and 1 are placed overlapping by 0.06 m" in str(e)
    # a small overlap as placed is a contact like any other
    assert _placed([(0.1, 0.05), (0.1, 0.1499)], rotation) is None


def test_overlap_growing_in_a_run_names_the_stiffness():
    """Past step 0 a contact deeper than half a block is a blow-up: the
    message points at the stiffness or the time step."""
    system = blocks.BlockSystem(gravity=(0, 0, 0))
    m = system.add_material(normal_stiffness=1e6, shear_stiffness=1e6)
    for z in (0.05, 0.15):
        blocks.add_block(system, blocks.box(.1, .1, .1, centre=(0, 0, z)), m)
    system.time_step = 0.2 * system.critical_time_step
    # a tenth of the bounding radius per step, into a joint far too soft to stop it
    system.set_velocity(1, (0.0, 0.0, -0.1 * 0.0866 / system.time_step))
    with pytest.raises(blocks.BlockDivergenceError) as info:
        system.step(10 ** 5)
    print(info.value)
    assert info.value.step > 0
    assert "contact of blocks 0 and 1 at step" in str(info.value) and "stiffness is too low" in str(info.value)

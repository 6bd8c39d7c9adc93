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


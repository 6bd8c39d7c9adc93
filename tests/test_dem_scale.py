"""Block geometry and contacts do not depend on where a block is (field sites
use map coordinates, 1e5-1e6 m) or on its size (1e-9 to 10 m): a block is
built about a point near it, a contact is computed in a frame at the smaller
block, and every tolerance is relative to the blocks' size."""
import numpy as np
import pytest

from rockscour import blocks

RHO, G, JKN = 2600.0, 9.81, 1e10
FAR = [(0.0, 0.0, 0.0), (1000.0, 0.0, 0.0), (1e6, 0.0, 0.0), (7e5, -7e5, 300.0)]


@pytest.mark.parametrize("centre", FAR)
def test_block_far_from_the_origin_is_the_same_block(centre):
    """A 0.1 m box and a hull of its corners at 1 km and 1e6 m: volume,
    inertia and faces as at the origin (it was refused as 'zero volume' at
    1000 m)."""
    near = blocks.box(.1, .2, .3)
    for far in (blocks.box(.1, .2, .3, centre=centre),
                blocks.ConvexBlock.from_vertices(np.asarray(near.vertices) + np.asarray(centre))):
        assert abs(far.volume - near.volume) < 1e-9 * near.volume
        assert np.abs(np.asarray(far.centroid) - centre).max() < 1e-15 * max(1.0, np.abs(centre).max()) + 1e-12
        assert np.abs(np.asarray(far.principal_moments) - near.principal_moments).max() < 1e-8 * max(
            near.principal_moments)
        assert len(far.faces) == 6


def resting_cube(size, centre, steps=3000):
    """A cube of edge ``size`` dropped from just touching onto a floor at
    ``centre`` (damped), then at rest: its sink and normal force."""
    system = blocks.BlockSystem(gravity=(0.0, 0.0, -G), damping=0.3)
    mat = system.add_material(density=RHO, normal_stiffness=JKN, shear_stiffness=JKN, normal_damping=0.7)
    c = np.asarray(centre, dtype=float)
    blocks.plane_wall(system, mat, point=tuple(c), normal=(0, 0, 1), extent=4 * size)
    cube = blocks.add_block(system, blocks.box(size, size, size, centre=tuple(c + [0, 0, size / 2])), mat)
    system.time_step = 0.5 * system.critical_time_step
    top = system.positions[cube][2]
    system.step(steps)
    forces = []
    for _ in range(20):  # sampled at rest: no chatter (Fn = 0) in between
        system.step(10)
        forces.append(float(np.sum(system.contacts()["normal_force"])))
    return top - system.positions[cube][2], np.array(forces), RHO * size ** 3 * G


@pytest.mark.parametrize("centre", FAR)
def test_cube_rests_on_a_floor_anywhere(centre):
    """0.1 m cube on a floor: it sinks rho g h / jkn = 0.255 um and the
    contact carries its weight, at the origin as at 1e6 m (there it chattered,
    Fn = 0 at sampled steps, and sank 0.91 um)."""
    sink, forces, weight = resting_cube(0.1, centre)
    expected = RHO * G * 0.1 / JKN
    print(f"at {centre}: sink {sink:.4g} m (expected {expected:.4g}); Fn/W {forces.min() / weight:.6f}.."
          f"{forces.max() / weight:.6f}")
    assert abs(sink - expected) < 0.01 * expected
    assert np.abs(forces / weight - 1).max() < 1e-3


@pytest.mark.parametrize("size", [1e-9, 1e-7, 1e-3, 10.0])
def test_cube_of_any_size_rests_on_a_floor(size):
    """Cubes from 1 nm to 10 m: the same relative sink rho g h / jkn and the
    weight carried (a 1e-7 m cube got Fn = 0 and sank 4 times too deep, a 1e-9 m
    cube bounced off)."""
    sink, forces, weight = resting_cube(size, (0.0, 0.0, 0.0))
    expected = RHO * G * size / JKN
    print(f"size {size:g} m: sink {sink:.4g} m (expected {expected:.4g}); Fn/W {forces.min() / weight:.6f}.."
          f"{forces.max() / weight:.6f}")
    assert abs(sink - expected) < 0.01 * expected
    assert np.abs(forces / weight - 1).max() < 1e-3

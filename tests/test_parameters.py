"""One declaration per parameter (pkg/common/Parameter.hpp): the core's
tables are what the Python front ends offer, document and check, and a
refusal names the parameter as the user spelled it."""
import inspect
import math

import numpy as np
import pytest

from helpers_errors import refused
from rockscour import Fluid, _core
from rockscour.blocks import BlockSystem

MODELS = ("fluid", "inlet", "block_material", "block_system", "coupling", "fluid_engine", "block_engine")


@pytest.mark.parametrize("model", MODELS)
def test_every_parameter_is_declared_whole(model):
    """Each row has a name, a doc line, a spelling per front end, and a default that passes its own check."""
    rows = _core.parameters(model)
    assert rows and len({p.name for p in rows}) == len(rows)
    for p in rows:
        assert _core.parameter_doc(model, p.name)
        assert p.spelled("python") == p.name and "_" not in p.spelled("engine")
        if not (p.required or p.optional):
            assert _core.check_parameter(model, p.name, p.default, p.name) == p.default


def test_fluid_signature_and_help_come_from_the_table():
    names = [p.name for p in _core.parameters("fluid")]
    signature = inspect.signature(Fluid.__init__)
    assert list(signature.parameters)[1:] == names
    for p in _core.parameters("fluid"):
        assert f"{p.name}(=" in Fluid.__doc__
        if p.unit:
            assert f"{p.name}(={p.default_text}) [{p.unit}]" in Fluid.__doc__
    assert "stop_mach(=0.5)" in Fluid.__doc__ and "in (max_mach, 1]" in Fluid.__doc__


def test_inlet_signature_help_and_checks_come_from_the_table():
    from rockscour import Inlet
    from rockscour.inlets import OUTSIDE_RULES, PROFILES
    rows = _core.parameters("inlet")
    assert list(inspect.signature(Inlet.__init__).parameters)[1:] == [p.name for p in rows]
    for p in rows:
        assert f"{p.name}(={p.default_text})" in Inlet.__doc__
    assert PROFILES == ("uniform", "parabolic", "power") and OUTSIDE_RULES[0] == "no_slip"
    assert "ramp_time(=0) [s]" in Inlet.__doc__ and "velocity(=required) [m/s]" in Inlet.__doc__
    for kwargs, message in (({"exponent": 0}, r"Inlet exponent = 0 must be finite and > 0"),
                            ({"ramp_time": -1.0}, r"Inlet ramp_time = -1 s must be finite and >= 0"),
                            ({"correlation_time": 0.0}, r"Inlet correlation_time = 0 s must be finite and > 0"),
                            ({"seed": 1.5}, r"Inlet seed = 1.5 must be a whole number >= 0"),
                            ({"profile": "cubic"}, r"Inlet profile.*one of 'uniform', 'parabolic', 'power'"),
                            ({"outside": ("inflow", 0.0)}, r"Inlet outside.*one of 'no_slip', 'free_slip'")):
        with pytest.raises(ValueError, match=message):
            Inlet((0.0, 0.0, 1.0), **kwargs)
    with pytest.raises(ValueError, match=r"Inlet velocity = \(1, 2\) must be three finite numbers \[m/s\]"):
        Inlet((1, 2))
    assert Inlet((0, 0, 1), seed=3).seed == 3 and Inlet((0, 0, 1)).correlation_time is None


def test_lattice_settings_default_to_the_declared_values():
    s = _core.FluidSettings()
    declared = {p.name: p.default for p in _core.parameters("fluid")}
    assert (s.c_wale, s.max_mach, s.stop_mach) == (declared["c_wale"], declared["max_mach"], declared["stop_mach"])
    units = _core.lattice_units(dx=1e-3, nu=declared["nu"], rho=declared["rho"], dt=1e-4)
    assert units.rho == declared["rho"]


def test_refusals_name_the_parameter_as_spelled():
    """The same check, once in C++, speaks the caller's spelling: snake_case for Fluid,
    camelCase for the engines; several-parameter checks name all of them."""
    good = dict(dx=1e-3, dt=1e-4)
    refused(lambda: Fluid((4, 4, 4), **good, max_mach=0.5), "max_mach = 0.5", "in (0, 0.4]")
    refused(lambda: _core.check_parameter("fluid", "max_mach", 0.5, "FluidEngine.maxMach", "engine"),
            "FluidEngine.maxMach = 0.5", "in (0, 0.4]")
    refused(lambda: Fluid.from_parameters(dict(shape=(4, 4, 4), dx=1e-3, fluidDt=1e-4, maxMach=0.3, stopMach=0.2),
                                          spelling="engine"),
            "stopMach = 0.2 must be finite and lie in (maxMach = 0.3, 1]")
    message = refused(lambda: Fluid.from_parameters(dict(shape=(4, 4, 4), dx=1e-3, uLattice=0.05), spelling="engine"),
                      "uLattice needs uRef")
    assert "u_lattice" not in message and "u_ref" not in message
    message = refused(lambda: Fluid((4, 4, 4), dx=1e-2, nu=1e-3, dt=1e-2, u_ref=10.0), "u_ref dt/dx", "max_mach")
    assert "uRef" not in message
    with pytest.raises(TypeError, match="has no parameter 'fluidDt'"):
        Fluid((4, 4, 4), dx=1e-3, fluidDt=1e-4)  # the engine's spelling is not Fluid's


def test_values_are_checked_by_kind():
    check = _core.check_parameter
    assert check("coupling", "subsamples", 4.0, "subsamples") == 4 and isinstance(check("coupling", "subsamples", 4.0, "s"), int)
    for bad, words in ((2.5, "whole number"), (0, "in [1, 64]"), (True, "whole number"), ("4", "whole number")):
        refused(lambda: check("coupling", "subsamples", bad, "subsamples"), "subsamples = ", words)
    assert check("fluid", "les", np.bool_(True), "les") is True
    refused(lambda: check("fluid", "les", "yes", "les"), "les = 'yes'", "True or False")
    refused(lambda: check("fluid", "collision", "lbgk", "collision"), "one of 'mrt', 'bgk'")
    refused(lambda: check("fluid", "gravity", (0, 0, math.inf), "gravity"), "three finite numbers [m/s^2]")
    refused(lambda: check("fluid", "shape", (4, 0, 4), "shape"), "whole numbers of cells >= 1")
    refused(lambda: check("fluid", "nu", None, "nu"), "nu = None", "a number > 0")
    assert check("fluid", "dt", None, "dt") is None  # optional: not given
    assert check("fluid", "les", 1.0, "les") is True and check("fluid", "les", 0, "les") is False
    refused(lambda: check("fluid", "stop_mach", 0.0, "stop_mach"), "stop_mach = 0", "in (max_mach, 1]")
    refused(lambda: check("coupling", "mask", 1e30, "mask"), "mask = 1e+30", "whole number")
    refused(lambda: check("fluid", "shape", (4, 2 ** 31, 4), "shape"), "whole numbers of cells")
    refused(lambda: check("fluid", "dt", 1e-3, "dt", "engin"), "spelling = 'engin'", "'python' or 'engine'")


def test_positional_parameters_follow_the_declaration_order():
    by_name = Fluid((4, 4, 4), dx=1e-3, nu=2e-6, rho=998.0, dt=1e-4)
    by_position = Fluid((4, 4, 4), 1e-3, (0.0, 0.0, 0.0), 2e-6, 998.0, 1e-4)
    assert by_position.units.tau == by_name.units.tau and by_position.units.rho == 998.0
    with pytest.raises(TypeError, match="nu twice"):
        Fluid((4, 4, 4), 1e-3, (0.0, 0.0, 0.0), 2e-6, nu=1e-6, dt=1e-4)
    system = BlockSystem()
    system.add_material(2700.0, 1e9)
    with pytest.raises(TypeError, match="density twice"):
        system.add_material(2700.0, density=2600.0)


def test_block_materials_take_the_declared_parameters():
    system = BlockSystem()
    assert system.add_material() == 0
    for p in _core.parameters("block_material"):
        assert p.name in BlockSystem.add_material.__doc__
    refused(lambda: system.add_material(friction_angle=2.0), "friction_angle = 2 rad", "[0, 1.5708)")
    refused(lambda: system.add_material(normal_damping=1.5), "normal_damping = 1.5", "in [0, 1]")
    with pytest.raises(TypeError, match="no parameter 'frictionAngle'"):
        system.add_material(frictionAngle=0.3)


def test_block_ids_name_blocks_in_messages():
    from rockscour import blocks
    system = BlockSystem(gravity=(0.0, 0.0, 0.0))
    m = system.add_material()
    a = blocks.add_block(system, blocks.box(1, 1, 1), m)
    b = blocks.add_block(system, blocks.box(1, 1, 1), m)
    system.time_step = 1e-5
    system.set_block_ids([17, 23])
    with pytest.raises(ValueError, match="shape = 99"):
        system.add_block(99, m, (0.0, 0.0, 0.0))  # refused: the blocks and their names stay
    with pytest.raises(_core.BlockDivergenceError, match="bodies 17 and 23"):
        system.step(1)  # two blocks at one pose
    refused(lambda: system.set_block_ids([1]), "1 ids for 2 blocks")
    assert (a, b) == (0, 1)

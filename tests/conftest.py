"""Shared set-up of the test suite: the package is imported from the source
tree (``<repo>/plugin``) so the tests run without installing it."""
import os
import sys

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PLUGIN = os.path.join(REPO, "plugin")
if PLUGIN not in sys.path:
    sys.path.insert(0, PLUGIN)

# Idle OpenMP threads sleep instead of spinning: on a loaded 2-core machine
# spinning makes every (short) step many times slower. Results do not depend
# on it. Must be set before rockscour._core starts Kokkos; the caller may override.
os.environ.setdefault("OMP_WAIT_POLICY", "passive")
# The prefetch plans the suite's lattices tune (prefetch='auto') go to a file of
# the run's own, not to the user's ~/.cache (subprocesses inherit it).
if "ROCKSCOUR_TUNING_FILE" not in os.environ:
    import tempfile
    os.environ["ROCKSCOUR_TUNING_FILE"] = os.path.join(tempfile.mkdtemp(prefix="rockscour-tests-"), "prefetch.txt")

import pytest  # noqa: E402

# Long validation runs (minutes to tens of minutes each: resolutions the suite's
# budget cannot hold) are marked ``long`` and run only with ROCKSCOUR_LONG_TESTS=1;
# docs/validation.md quotes their last output.
LONG_TESTS = os.environ.get("ROCKSCOUR_LONG_TESTS") == "1"


def pytest_configure(config):
    config.addinivalue_line("markers", "long: long validation run, needs ROCKSCOUR_LONG_TESTS=1")


def pytest_collection_modifyitems(config, items):
    if LONG_TESTS:
        return
    skip = pytest.mark.skip(reason="long validation run: set ROCKSCOUR_LONG_TESTS=1")
    for item in items:
        if "long" in item.keywords:
            item.add_marker(skip)

FACE_INDEX = {"x-": 0, "x+": 1, "y-": 2, "y+": 3, "z-": 4, "z+": 5}


def _make_settings(shape, tau=0.6, collision="mrt", les=False, c_wale=0.5,
                   gravity=(0.0, 0.0, 0.0), faces=None, max_mach=0.1):
    """Lattice-unit FluidSettings; ``faces`` maps 'x-'.. to (type name, velocity)."""
    from rockscour import _core

    s = _core.FluidSettings()
    s.shape = list(shape)
    s.tau = tau
    s.collision = getattr(_core.CollisionModel, collision)
    s.les = les
    s.c_wale = c_wale
    s.gravity = list(gravity)
    s.max_mach = max_mach
    for face, rule in (faces or {}).items():
        name, velocity = (rule, (0.0, 0.0, 0.0)) if isinstance(rule, str) else rule
        s.set_face(FACE_INDEX[face], _core.FaceRule(getattr(_core.FaceType, name), velocity))
    return s


@pytest.fixture
def make_settings():
    """Factory of lattice-unit FluidSettings (see _make_settings)."""
    return _make_settings


@pytest.fixture
def make_lattice():
    """Factory of FluidLattice objects from the same arguments as make_settings."""
    from rockscour import _core

    def factory(*args, **kwargs):
        return _core.FluidLattice(_make_settings(*args, **kwargs))

    return factory

"""The fluid kernel's software prefetch plan (the `prefetch` parameter,
pkg/lbm/PrefetchTuning.hpp): a hint that must never change a result, tuned
on first use of a grid too large for the caches and remembered per CPU model.
Speed itself is measured in bench/throughput.py, not here."""
import hashlib

import numpy as np
import pytest

from rockscour import _core
from rockscour.fluid import Fluid

PLANS = ["off", "nta_512", "t0_256", "t0_512", "nta_512_nt", "t0_256_nt", "t0_512_nt"]
TUNING_STEPS = 2 + 3 * len(PLANS)  # warm-up steps, then 3 rounds of every candidate
INFO = _core.kokkos_info()
# Two population arrays of 54^3 cells hold 68 MB in double (68^3 in float):
# above the 64 MB from which 'auto' tunes.
TUNED_SHAPE = (54,) * 3 if INFO["real_bytes"] == 8 else (68,) * 3
pytestmark = pytest.mark.skipif(not INFO.get("prefetch_compiled", False),
                                reason="software prefetch compiled out (ROCKSCOUR_PREFETCH=OFF or a device build)")


def lattice(shape, prefetch, walls=False, seed=0):
    s = _core.FluidSettings()
    s.shape = list(shape)
    s.tau = 0.56
    s.collision = _core.CollisionModel.mrt
    s.gravity = [2e-6, 0.0, 0.0]
    s.prefetch = prefetch
    if walls:  # walled lines take the vectorised path only where their cells are interior
        s.set_face(4, _core.FaceRule(_core.FaceType.no_slip))
        s.set_face(5, _core.FaceRule(_core.FaceType.no_slip))
    lat = _core.FluidLattice(s)
    rng = np.random.default_rng(seed)
    u = rng.uniform(-0.02, 0.02, (3,) + tuple(reversed(shape)))
    lat.initialise(np.ones(tuple(reversed(shape))), u)
    return lat


def digest(lat):
    return hashlib.sha256(np.ascontiguousarray(lat.populations(True)).tobytes()).hexdigest()


@pytest.mark.parametrize("walls", [False, True])
def test_every_prefetch_plan_gives_the_same_flow_bitwise(walls, tmp_path, monkeypatch):
    # 'auto' with an empty tuning file switches plans step by step while it
    # tunes (steps 3 to TUNING_STEPS), so it also checks a plan changed within a run.
    monkeypatch.setenv("ROCKSCOUR_TUNING_FILE", str(tmp_path / "prefetch.txt"))
    digests = {}
    for plan in PLANS + ["auto"]:
        lat = lattice(TUNED_SHAPE, plan, walls)
        start = digest(lat)
        lat.step(TUNING_STEPS + 2)
        record = lat.prefetch
        digests[plan] = digest(lat)
        assert digests[plan] != start  # the flow did evolve
        assert np.isfinite(lat.velocity()).all()
        if plan == "auto":
            assert record["origin"] == "tuned", record
        else:
            assert record["plan"] == plan and record["origin"] == "set", record
    print({k: v[:12] for k, v in digests.items()})
    assert len(set(digests.values())) == 1, digests


def test_auto_prefetch_tunes_once_and_is_remembered(tmp_path, monkeypatch):
    path = tmp_path / "cache" / "prefetch.txt"  # the folder is made on the first write
    monkeypatch.setenv("ROCKSCOUR_TUNING_FILE", str(path))
    lat = lattice(TUNED_SHAPE, "auto")
    lat.step(5)
    assert lat.prefetch["origin"] == "tuning"
    lat.step(TUNING_STEPS - 5)
    record = lat.prefetch
    print(record)
    assert record["origin"] == "tuned"
    assert set(record["trials_s"]) == set(PLANS)
    assert all(0 < t < 60 for t in record["trials_s"].values())
    assert record["plan"] == min(record["trials_s"], key=record["trials_s"].get)
    assert "threads" in record["key"] and "mrt" in record["key"] and "pack" in record["key"]
    assert f"of {len(PLANS)} plans" in record["key"]  # a choice among fewer candidates is not reused
    lines = [l for l in path.read_text().splitlines() if not l.startswith("#")]
    assert lines == [record["key"] + "\t" + record["plan"]]

    again = lattice(TUNED_SHAPE, "auto", seed=1)
    assert again.prefetch["origin"] == "remembered"
    assert again.prefetch["plan"] == record["plan"] and again.prefetch["trials_s"] == {}


def test_small_grids_and_unreadable_entries_are_not_tuned(tmp_path, monkeypatch):
    path = tmp_path / "prefetch.txt"
    monkeypatch.setenv("ROCKSCOUR_TUNING_FILE", str(path))
    small = lattice((16, 16, 16), "auto")
    small.step(20)
    assert small.prefetch["origin"] == "untuned" and small.prefetch["plan"] == "nta_512"
    assert not path.exists()
    # A line naming no known plan is ignored (and the grid tunes), never half-used.
    key = lattice(TUNED_SHAPE, "auto").prefetch["key"]
    path.write_text(key + "\tprefetch_everything\n")
    assert lattice(TUNED_SHAPE, "auto").prefetch["origin"] == "tuning"
    # A plan given by name is run as given, whatever the file says.
    path.write_text(key + "\toff\n")
    assert lattice(TUNED_SHAPE, "t0_512").prefetch == {"plan": "t0_512", "origin": "set", "key": "", "trials_s": {}}
    assert lattice(TUNED_SHAPE, "auto").prefetch["plan"] == "off"


def test_an_unwritable_tuning_file_still_tunes_and_remembers_nothing(tmp_path, monkeypatch):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    monkeypatch.setenv("ROCKSCOUR_TUNING_FILE", str(blocker / "prefetch.txt"))  # under a file: no folder can be made
    lat = lattice(TUNED_SHAPE, "auto")
    lat.step(TUNING_STEPS)
    assert lat.prefetch["origin"] == "tuned"
    assert lattice(TUNED_SHAPE, "auto").prefetch["origin"] == "tuning"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]  # no temporary file left behind


def test_streaming_stores_leave_a_coupled_flow_bitwise_the_same():
    """The coupled kernel blends a pack's covered cells before its store: with
    streaming stores (the '_nt' plans) the populations and the body's loads are
    bitwise those of the plain stores, a block moving and spinning across
    aligned and unaligned packs."""
    normals = np.vstack([np.eye(3), -np.eye(3)]) + 0.1 * np.array([[0, 1, 0], [0, 0, 1], [1, 0, 0]] * 2)
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    results = {}
    for plan in ("off", "t0_256", "t0_256_nt", "nta_512_nt"):
        f = Fluid((40, 24, 24), dx=1.0, nu=0.1 / 3, rho=1.0, dt=1.0, prefetch=plan)
        c = f.couple()
        c.add_polyhedron(normals, [3.1, 2.7, 3.4, 2.9, 3.3, 2.6])
        loads = []
        for step in range(12):
            c.set_states([[9.3 + 0.4 * step, 11.6, 12.2]], [[0.98, 0.1, 0.15, 0.08]], [[0.02, 0.0, 0.0]],
                         [[0.0, 0.004, 0.002]])
            c.advance(1)
            loads.append(np.concatenate([c.forces[0], c.torques[0]]))
        assert f.lattice.prefetch["plan"] == plan
        results[plan] = (np.ascontiguousarray(f.lattice.populations(True)).tobytes(), np.array(loads))
    reference = results["off"]
    assert np.abs(reference[1]).max() > 0  # the block did feel the fluid
    for plan, (populations, loads) in results.items():
        assert populations == reference[0], plan
        assert np.array_equal(loads, reference[1]), plan


def test_unknown_prefetch_plan_is_refused_naming_the_choices():
    with pytest.raises(ValueError, match=r"prefetch = 'fast' must be one of 'auto', 'off', 'nta_512'"):
        Fluid((8, 8, 8), dx=1.0, nu=0.1 / 3, rho=1.0, dt=1.0, prefetch="fast")
    s = _core.FluidSettings()
    s.shape = [8, 8, 8]
    s.prefetch = "t1_64"
    with pytest.raises(ValueError, match="prefetch"):
        _core.FluidLattice(s)

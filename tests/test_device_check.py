"""The GPU check's runner (bench/device_check/driver.cpp) and its analysis
(bench/device_check.py), run here with the CPU build: what the runner computes
from a plan must be what the Python module computes from the same settings, so
that the numbers it brings back from a GPU machine mean what they say."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BUILD = os.environ.get("ROCKSCOUR_BUILD_DIR", os.path.join(REPO, "build"))
RUNNER = os.path.join(BUILD, "rockscour_device_check")
SCRIPT = os.path.join(REPO, "bench", "device_check.py")


@pytest.fixture(scope="module")
def cpu_run(tmp_path_factory):
    if not os.path.exists(RUNNER):
        pytest.fail(f"{RUNNER} missing: scripts/setup.sh builds it")
    folder = tmp_path_factory.mktemp("device_check")
    subprocess.run([sys.executable, SCRIPT, "plan", str(folder / "plan"), "--sizes", "24"], check=True)
    (folder / "cpu").mkdir()
    done = subprocess.run([RUNNER, str(folder / "plan" / "plan.txt"), str(folder / "cpu")],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    analysed = subprocess.run([sys.executable, SCRIPT, "analyse", str(folder / "cpu"), "--out", str(folder / "r.json")],
                              capture_output=True, text=True, timeout=300)
    assert analysed.returncode == 0, analysed.stderr[-3000:]
    return json.loads((folder / "r.json").read_text())["runs"][0]


def test_runner_reproduces_the_validation_cases_of_the_module(cpu_run):
    sys.path.insert(0, os.path.join(REPO, "plugin"))
    from rockscour.validation import lbm_cases as C
    print(json.dumps({k: cpu_run[k] for k in ("build", "failed")}))
    assert cpu_run["failed"] == [] and cpu_run["build"]["execution_space"] in ("OpenMP", "Serial")
    for collision in ("mrt", "bgk"):
        rows = cpu_run[f"poiseuille_{collision}"]["rows"]
        module = [C.poiseuille_startup(r["n"], collision)["error"] for r in rows]
        print(collision, [r["error"] for r in rows], "order", cpu_run[f"poiseuille_{collision}"]["order"])
        # the same lattice in the same build: the same numbers, bit for bit
        assert [r["error"] for r in rows] == module
        assert cpu_run[f"poiseuille_{collision}"]["order"] == pytest.approx(2.0, abs=0.05)
    # the runner's Taylor-Green field against the module's: the same build, so 0
    assert cpu_run["taylor_green_against_cpu"]["max_relative_difference"] == 0.0


def test_runner_times_throughput_and_the_coupled_step(cpu_run):
    rows = cpu_run["throughput"]
    print([(r["collision"], r["divergence_check_every"], round(r["mlups"], 1)) for r in rows])
    assert [(r["n"], r["collision"]) for r in rows] == [(24, "mrt"), (24, "bgk"), (24, "mrt")]
    assert rows[2]["divergence_check_every"] == 1
    assert all(len(r["step_s"]) == 5 and min(r["step_s"]) > 0 for r in rows)
    coupled = cpu_run["coupled"]
    print("coupled: covered cells", coupled["covered_cells"], "share", coupled["share"])
    assert coupled["bodies"] == 100 and coupled["covered_cells"] > 10_000
    assert len(coupled["coupled_step_s"]) == 10


def test_runner_records_a_failed_command_and_goes_on(tmp_path):
    if not os.path.exists(RUNNER):
        pytest.fail(f"{RUNNER} missing: scripts/setup.sh builds it")
    (tmp_path / "plan.txt").write_text("throughput 8 nonsense 0.8 default 2 1\nthroughput 8 bgk 0.8 0 2 1\n"
                                       "throughput 8 bgk 0.8 3 2 1\n")
    done = subprocess.run([RUNNER, str(tmp_path / "plan.txt"), str(tmp_path)], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    records = [json.loads(line) for line in (tmp_path / "results.jsonl").read_text().splitlines()]
    print(records)
    assert [r.get("ok") for r in records[1:]] == [False, False, True]
    assert "collision" in records[1]["error"] or "nonsense" in records[1]["error"]
    assert "divergence_check_every" in records[2]["error"] and ">= 1" in records[2]["error"]
    assert records[3]["divergence_check_every"] == 3

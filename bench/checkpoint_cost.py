#!/usr/bin/env python3
"""Checkpoint size and write/read time (issue 21) for a 128^3 D3Q27 MRT fluid
and the settled 1 000-block pile of bench/dem_pile.py, as a share of one step
of each (and of both together). Write = rockscour.checkpoint.save (HDF5,
SHA-256 of every array, fsync, rename); read = checkpoint.load (digests
checked, Fluid rebuilt, block state restored). Repeats alternate write, read
and steps so that this VM's drift hits all alike; medians.

    /usr/bin/python3 bench/checkpoint_cost.py [--quick] [--threads 1] [--dir /tmp]
"""
import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common as C  # noqa: E402

NAME = "checkpoint_cost"


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--n", type=int, default=None, help="cells per direction (default 128, quick 32)")
    p.add_argument("--blocks", type=int, default=None, help="blocks in the pile (default 1000, quick 100)")
    p.add_argument("--repeats", type=int, default=None, help="write/read/step rounds (default 5, quick 2)")
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--dir", default=None, help="where the checkpoint goes (default the system's temporary folder)")
    p.add_argument("--quick", action="store_true")
    p.add_argument("--out", default=None)
    a = p.parse_args()
    json_path, _, threads = C.start_run(NAME, a)
    n = a.n or (32 if a.quick else 128)
    count = a.blocks or (100 if a.quick else 1000)
    repeats = a.repeats or (2 if a.quick else 5)

    import numpy as np
    from rockscour import Fluid, checkpoint
    import dem_pile

    rng = np.random.default_rng(1)
    fluid = Fluid((n, n, n), 1.0, nu=0.02, dt=1.0, rho=1.0, collision="mrt")
    fluid.initialise(velocity=0.02 * rng.uniform(-1, 1, (3, n, n, n)))
    system, info = dem_pile.settled_pile(count, 0.8)
    fluid.run(2)
    system.step(2)
    contacts, pairs = system.contact_count, system.candidate_pairs  # (a restored system reports none until it steps)
    folder = tempfile.mkdtemp(dir=a.dir)
    path = os.path.join(folder, "run.h5")
    times = {"fluid_step": [], "blocks_step": [], "write": [], "read": []}
    for _ in range(repeats):
        t = time.perf_counter(); fluid.run(3); times["fluid_step"].append((time.perf_counter() - t) / 3)
        t = time.perf_counter(); system.step(20); times["blocks_step"].append((time.perf_counter() - t) / 20)
        t = time.perf_counter(); checkpoint.save(path, fluid=fluid, blocks=system); times["write"].append(time.perf_counter() - t)
        t = time.perf_counter(); loaded = checkpoint.load(path, blocks=system); times["read"].append(time.perf_counter() - t)
        del loaded
    size = os.path.getsize(path)
    os.remove(path)
    os.rmdir(folder)
    med = {k: statistics.median(v) for k, v in times.items()}
    step = med["fluid_step"] + med["blocks_step"]
    result = {"machine": C.machine_info(), "threads": threads, "cells": n ** 3, "blocks": len(system),
              "contacts": contacts, "candidate_pairs": pairs,
              "bytes": size, "bytes_fluid_populations": 27 * 8 * n ** 3, "times_s": times, "median_s": med,
              "write_over_fluid_step": med["write"] / med["fluid_step"],
              "read_over_fluid_step": med["read"] / med["fluid_step"],
              "write_over_coupled_step": med["write"] / step, "read_over_coupled_step": med["read"] / step,
              "write_GBps": size / med["write"] / 1e9, "pile": {k: info[k] for k in ("base", "settled_by")}}
    Path(json_path).write_text(json.dumps(result, indent=1))
    print(f"{n}^3 cells + {len(system)} blocks ({contacts} contacts), {threads} thread(s): "
          f"{size / 1e6:.1f} MB; write {med['write']:.3f} s, read {med['read']:.3f} s; "
          f"fluid step {med['fluid_step']:.3f} s, block step {med['blocks_step'] * 1e3:.2f} ms; "
          f"write = {result['write_over_coupled_step']:.1f} steps, read = {result['read_over_coupled_step']:.1f} "
          f"steps of both; -> {json_path}")


if __name__ == "__main__":
    main()

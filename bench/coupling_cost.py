"""Cost of the fluid-solid coupling as a share of the fluid step.

One fluid grid (default 128 x 128 x 64 cells, MRT), N moving rock blocks
(irregular convex hexahedra about 6 cells across, each at its own velocity
and spin, so every body is re-covered at every step), N = 1, 100, 1000.
Per fluid step the coupling costs

    coverage  SolidCoverage update of the moved bodies + upload to the lattice
    psm       the partially saturated hook of the fluid kernel on the covered cells, forces and torques

timed as: t(set_states) and t(advance(1)) - t(fluid step alone), on one
lattice stepping alternately without its bodies (suspend_solids) and with
them, one step each, so both runs see the same memory and the same machine
load (two separate lattices differed by 18-36 % in plain step time:
page placement); the pairs alternate plain-coupled and coupled-plain, so each
kind reads each of the two population buffers equally often; medians over
the step pairs. Share = coupling / fluid.
Targets: <= 20 % at 100 blocks (issue 5), <= 15 % (issue 17).

    /usr/bin/python3 bench/coupling_cost.py [--threads 2] [--quick] [--layout bed]
"""
import argparse
import time

import numpy as np

import common

LAYOUTS = {"spread": "centres uniform over the grid",
           "bed": "centres uniform over the lowest quarter of the grid (along z), as a bed of blocks under water"}


def run(threads, shape, counts, windows, steps, layout="spread"):
    _core = common.core()
    from rockscour.fluid import Fluid
    from rockscour.validation.coupling_cases import random_hexahedron
    rng = np.random.RandomState(3)
    rows = []
    for n in counts:
        coupled = Fluid(shape, dx=1.0, nu=0.1 / 3, rho=1.0, dt=1.0)
        c = coupled.couple()
        volumes = 0.0
        for _ in range(n):
            normals, offsets = random_hexahedron(rng, 6.0)
            block = _core.ConvexBlock.from_planes(normals, list(offsets))
            c.add_polyhedron(block.normals, block.distances_from_centroid)
            volumes += block.volume
        x = rng.uniform(0, 1, (n, 3)) * np.array(shape)
        if layout == "bed":
            x[:, 2] *= 0.25
        q = rng.normal(size=(n, 4))
        q /= np.linalg.norm(q, axis=1)[:, None]
        v = rng.uniform(-0.01, 0.01, (n, 3))
        w = rng.uniform(-0.002, 0.002, (n, 3))
        c.set_states(x, q, v, w)
        c.advance(2)
        lattice = coupled.lattice
        prefetch = common.finish_prefetch_tuning(lattice, step=lambda: c.advance(1))
        # Step pairs, plain then coupled, timed one by one; medians over the
        # pairs: a burst of machine load (CPU steal on a shared VM reached
        # 50 %) spoils a few pairs, not the whole comparison.
        wall = {"fluid": [], "cover": [], "step": []}
        cpu = {"fluid": [], "cover": [], "step": []}
        clocks = (time.perf_counter, time.process_time)
        def plain_step():
            lattice.suspend_solids(True)
            t0 = [clock() for clock in clocks]
            lattice.step(1)
            t1 = [clock() for clock in clocks]
            lattice.suspend_solids(False)
            return t0, t1

        def coupled_step():
            nonlocal x
            t1 = [clock() for clock in clocks]
            x = (x + v) % np.array(shape)
            c.set_states(x, q, v, w)  # every body moved: all re-covered
            t2 = [clock() for clock in clocks]
            c.advance(1)
            return t1, t2, [clock() for clock in clocks]

        with common.LoadMonitor(threads) as load:
            for pair in range(windows * steps):
                # Plain-coupled, then coupled-plain: each kind of step reads
                # either population buffer equally often (the two buffers'
                # pages can differ by 10 % in speed; a fixed order had charged
                # that to the coupling).
                if pair % 2 == 0:
                    t0, t1 = plain_step()
                    s1, t2, t3 = coupled_step()
                else:
                    s1, t2, t3 = coupled_step()
                    t0, t1 = plain_step()
                for k, record in enumerate((wall, cpu)):
                    record["fluid"].append(t1[k] - t0[k])
                    record["cover"].append(t2[k] - s1[k])
                    record["step"].append(t3[k] - t2[k])

        def medians(record):
            f, cov, st = (np.array(record[k]) for k in ("fluid", "cover", "step"))
            paired = (cov + st - f) / f  # each pair's own share: its spread shows the noise
            return float(np.median(f)), float(np.median(cov)), float(np.median(st - f)), paired

        fluid, cover, psm, paired = medians(wall)
        # Process CPU time leaves out the time the VM's cores were taken away
        # (steal); with one thread it is the robust measure (with two, barrier
        # spinning is counted).
        cpu_fluid, cpu_cover, cpu_psm, _ = medians(cpu)
        rows.append({"blocks": n, "layout": layout, "solid_volume_fraction": volumes / np.prod(shape),
                     "covered_cells": int(c.covered_cells), "fluid_ms": 1e3 * fluid, "coverage_ms": 1e3 * cover,
                     "prefetch": prefetch, "psm_ms": 1e3 * psm, "share_coverage": cover / fluid, "share_psm": psm / fluid,
                     "share": (cover + psm) / fluid,
                     "share_pair_quartiles": [float(v) for v in np.percentile(paired, [25, 50, 75])],
                     "pairs": len(paired), "cpu_fluid_ms": 1e3 * cpu_fluid, "cpu_coverage_ms": 1e3 * cpu_cover,
                     "cpu_psm_ms": 1e3 * cpu_psm, "cpu_share": (cpu_cover + cpu_psm) / cpu_fluid,
                     "load": load.result()})
        print(f"{n:5d} blocks: fluid {1e3 * fluid:.2f} ms/step, coverage {1e3 * cover:.2f} ms, "
              f"PSM {1e3 * psm:.2f} ms -> coupling share {100 * (cover + psm) / fluid:.1f} % "
              f"({c.covered_cells} covered cells; pair shares, quartiles "
              f"{' / '.join(f'{v:.3f}' for v in np.percentile(paired, [25, 50, 75]))}; "
              f"CPU-time share {(cpu_cover + cpu_psm) / cpu_fluid:.3f})", flush=True)
    return rows


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    common.add_common_args(p, threads_default=2)
    p.add_argument("--layout", choices=sorted(LAYOUTS), default="spread",
                   help="where the blocks are: " + "; ".join(f"{k}: {v}" for k, v in LAYOUTS.items()))
    args = p.parse_args()
    common.ensure_threads(args.threads)
    shape = (64, 64, 32) if args.quick else (128, 128, 64)
    counts = (1, 10, 100) if args.quick else (1, 100, 1000)
    rows = run(args.threads, shape, counts, windows=3 if args.quick else 8, steps=5 if args.quick else 10,
               layout=args.layout)
    common.print_table(rows, [("blocks", "blocks", "d"), ("solid_volume_fraction", "solid fraction", ".3f"),
                              ("covered_cells", "covered cells", "d"), ("fluid_ms", "fluid [ms]", ".2f"),
                              ("coverage_ms", "coverage [ms]", ".2f"), ("psm_ms", "PSM [ms]", ".2f"),
                              ("share", "share", ".3f"), ("cpu_share", "CPU-time share", ".3f")],
                       title="coupling cost per fluid step")
    suffix = "" if args.layout == "spread" else f"_{args.layout}"
    json_path, _ = common.out_paths(f"coupling_cost_{args.threads}t{suffix}", args.out, args.quick)
    common.write_json(json_path.stem, {"threads": args.threads, "shape": shape, "block_size_cells": 6, "rows": rows,
                                       "layout": LAYOUTS[args.layout],
                                       "target": "share <= 0.15 at 100 blocks (issue 17; 0.20 in issue 5)"},
                      json_path)


if __name__ == "__main__":
    main()

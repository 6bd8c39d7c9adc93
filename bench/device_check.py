#!/usr/bin/env python3
"""One GPU check (issue 20), run by scripts/device_check.sh on a lent machine;
each part is recorded in the JSON even when another fails.

  --part correctness   Poiseuille start-up observed order (MRT, BGK; n = 8, 16, 32) and
                       a Taylor-Green field written to --field (.npy) for the CPU comparison
  --part compare       the CPU build's Taylor-Green field against --field: max relative difference
  --part throughput    MLUPS of D3Q27 MRT and BGK, periodic, at each --sizes cube, against the
                       HBM roofline (--bandwidth GB/s; 2 x 27 populations read+written per cell)
  --part coupled       one coupled fluid step with 100 moving blocks (bench/coupling_cost.py's scene)

    python3 bench/device_check.py --part correctness --out result.json [--field tg.npy]
"""
import argparse
import json
import math
import sys
import time
import traceback
from pathlib import Path

import numpy as np


def correctness(args):
    from rockscour import kokkos_info
    from rockscour.validation import lbm_cases as C
    out = {"kokkos": dict(kokkos_info())}
    for coll in ("mrt", "bgk"):
        rs = [C.CASES["poiseuille"](n, coll) for n in (8, 16, 32)]
        out[f"poiseuille_{coll}"] = {"errors": [r["error"] for r in rs], "order": C.observed_order(rs)}
    u = taylor_green_field()
    np.save(args.field, u)
    out["taylor_green_field"] = args.field
    return out


def taylor_green_field(n=32, steps=200):
    from rockscour import _core
    from rockscour.validation import lbm_cases as C
    s = C._settings((n, n, n), "mrt", 0.8)
    lattice = _core.FluidLattice(s)
    lattice.initialise(np.ones((n, n, n)), C.taylor_green_fields(n, 0.02))
    lattice.step(steps)
    return np.asarray(lattice.velocity())


def compare(args):
    ref = np.load(args.field)
    mine = taylor_green_field()
    scale = np.abs(ref).max()
    return {"max_relative_difference": float(np.abs(mine - ref).max() / scale), "target": 1e-12}


def throughput(args):
    from rockscour import _core, kokkos_info
    roofline = args.bandwidth * 1e9 / (2 * 27 * _core.kokkos_info()["real_bytes"]) / 1e6  # MLUPS
    out = {"kokkos": dict(kokkos_info()), "roofline_mlups": roofline, "runs": []}
    for n in args.sizes:
        for coll in ("mrt", "bgk"):
            s = _core.FluidSettings()
            s.shape = [n, n, n]
            s.collision = getattr(_core.CollisionModel, coll)
            s.tau = 0.8
            lattice = _core.FluidLattice(s)
            rng = np.random.default_rng(0)
            lattice.initialise(np.ones((n, n, n)), 0.01 * rng.uniform(-1, 1, (3, n, n, n)))
            lattice.step(5)  # warm-up
            times = []
            for _ in range(5):
                t = time.perf_counter()
                lattice.step(20)
                lattice.total_mass()  # a reduction: the device has finished the steps
                times.append((time.perf_counter() - t) / 20)
            mlups = n ** 3 / min(times) / 1e6
            out["runs"].append({"n": n, "collision": coll, "step_s": times, "mlups": mlups,
                                "share_of_roofline": mlups / roofline})
            del lattice
    return out


def coupled(args):
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import coupling_cost
    rows = coupling_cost.run(1, (128, 128, 64), [100], 2, 10)  # (threads: only for its load monitor)
    return {"rows": rows}


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--part", required=True, choices=["correctness", "compare", "throughput", "coupled"])
    p.add_argument("--out", required=True)
    p.add_argument("--field", default="taylor_green.npy")
    p.add_argument("--sizes", type=lambda t: [int(v) for v in t.split(",")], default=[256, 384])
    p.add_argument("--bandwidth", type=float, default=3350.0, help="HBM bandwidth [GB/s] (H100 SXM: 3350)")
    a = p.parse_args()
    t = time.perf_counter()
    try:
        result = {"ok": True, **globals()[a.part](a)}
    except Exception:
        result = {"ok": False, "error": traceback.format_exc()}
    result["wall_s"] = time.perf_counter() - t
    Path(a.out).write_text(json.dumps(result, indent=1, default=str))
    print(a.part, "ok" if result["ok"] else "FAILED", f"{result['wall_s']:.1f} s")


if __name__ == "__main__":
    main()

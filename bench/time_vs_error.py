#!/usr/bin/env python3
"""Accuracy against cost: relative L2 velocity error vs wall time of the time loop
for flows with analytic solutions (rockscour.validation.lbm_cases), BGK and MRT,
at several resolutions, with the observed order of convergence.

  poiseuille    gravity-driven plane Poiseuille start-up (1 x 1 x n, no-slip z walls)
  taylor_green  3-D Taylor-Green vortex decay (n^3 periodic, Re = 1e-3)
  (couette, inclined_film also available via --cases)

Diffusive scaling at fixed tau (see lbm_cases), so a second-order scheme shows
order 2. wall_time is the case's own timing of its time loop (set-up and
analysis excluded); MLUPS = cells * steps / wall_time.

    /usr/bin/python3 bench/time_vs_error.py [--quick] [--threads 2]
"""
import argparse
import math
import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common as C  # noqa: E402

NAME = "time_vs_error"
DEFAULT_SIZES = {
    "poiseuille": ([8, 16, 32, 64, 128], [8, 16, 32, 64]),
    "taylor_green": ([16, 24, 32, 48, 64], [16, 24, 32, 48]),
    "couette": ([8, 16, 32, 64, 128], [8, 16, 32, 64]),
    "inclined_film": ([8, 16, 32, 64, 128], [8, 16, 32, 64]),
}


def parse_args():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--cases", default="poiseuille,taylor_green",
                   help="comma list of " + ",".join(DEFAULT_SIZES))
    p.add_argument("--collisions", default="bgk,mrt")
    for case in DEFAULT_SIZES:
        full, quick = DEFAULT_SIZES[case]
        p.add_argument(f"--{case.replace('_', '-')}-sizes", default=None,
                       help=f"comma list of n (default {','.join(map(str, full))}; "
                            f"quick {','.join(map(str, quick))})")
    C.add_common_args(p, threads_default=os.cpu_count())
    a = p.parse_args()
    a.cases = [c.strip() for c in a.cases.split(",") if c.strip()]
    a.collisions = [c.strip() for c in a.collisions.split(",") if c.strip()]
    a.sizes = {}
    for case in a.cases:
        if case not in DEFAULT_SIZES:
            p.error(f"unknown case {case!r}")
        given = getattr(a, f"{case}_sizes")
        a.sizes[case] = ([int(x) for x in given.split(",")] if given
                         else DEFAULT_SIZES[case][1 if a.quick else 0])
        if len(a.sizes[case]) < 2:
            p.error(f"{case}: need at least 2 sizes for an observed order")
    return a


def main():
    a = parse_args()
    json_path, png_path, threads = C.start_run(NAME, a)
    cases = C.lbm_cases()
    print(f"time_vs_error: {threads} thread(s), cases {a.cases}, collisions {a.collisions}", flush=True)
    rows, orders = [], []
    for case in a.cases:
        fn = cases.CASES[case]
        for coll in a.collisions:
            series = []
            for n in a.sizes[case]:
                try:
                    with C.LoadMonitor(threads) as mon:
                        r = dict(fn(n, coll))
                except (RuntimeError, ValueError) as e:  # DivergenceError is a RuntimeError
                    r = {"case": case, "collision": coll, "n": n, "steps": None, "error": None,
                         "wall_time": None, "cells": None, "mlups": None, "load": None,
                         "caveat": f"FAILED: {type(e).__name__}: {str(e)[:120]}"}
                    rows.append(r)
                    print(f"  {case:<13} {coll:<4} n={n:<4} {r['caveat']}", flush=True)
                    continue
                r["mlups"] = r["cells"] * r["steps"] / r["wall_time"] / 1e6 if r["wall_time"] > 0 else None
                r["load"] = mon.result()
                r["caveat"] = C.load_caveat(r["load"])
                if series:
                    prev = series[-1]
                    r["local_order"] = -math.log(r["error"] / prev["error"]) / math.log(n / prev["n"])
                series.append(r)
                rows.append(r)
                print(f"  {case:<13} {coll:<4} n={n:<4} steps={r['steps']:<6} error={r['error']:.3e} "
                      f"wall={r['wall_time']:.3f} s", flush=True)
            order = cases.observed_order(series) if len(series) >= 2 else None
            # order of the error in wall time: error ~ wall^-p (cost exponent)
            ws = [s for s in series if s["wall_time"] > 0]
            if len(ws) >= 2:
                import numpy as np
                slope = float(np.polyfit(np.log([s["wall_time"] for s in ws]),
                                         np.log([s["error"] for s in ws]), 1)[0])
            else:
                slope = None
            orders.append({"case": case, "collision": coll, "sizes": [r["n"] for r in series],
                           "observed_order": order, "error_vs_time_slope": slope,
                           "finest_error": series[-1]["error"] if series else None,
                           "finest_wall_time": series[-1]["wall_time"] if series else None})

    print()
    C.print_table(rows, [
        ("case", "case", ""), ("collision", "coll", ""), ("n", "n", "d"), ("cells", "cells", "d"),
        ("steps", "steps", "d"), ("error", "rel_L2_error", ".3e"), ("wall_time", "wall_s", ".3f"),
        ("mlups", "MLUPS", ".2f"), ("local_order", "order", ".2f"), ("caveat", "caveat", ""),
    ], title="Error vs wall time (order = local order against the previous n)")
    print()
    C.print_table(orders, [
        ("case", "case", ""), ("collision", "coll", ""),
        (lambda o: ",".join(map(str, o["sizes"])), "n", ""),
        ("observed_order", "observed_order", ".2f"),
        ("error_vs_time_slope", "d(log err)/d(log wall)", ".2f"),
        ("finest_error", "finest_error", ".3e"), ("finest_wall_time", "finest_wall_s", ".2f"),
    ], title="Observed orders (least-squares slope of -log error vs log n; "
             "lbm_cases.observed_order)")
    if any(r["caveat"] and not r["caveat"].startswith("FAILED") for r in rows):
        print("\nCAVEAT: other processes competed for the CPUs during some runs; wall times are noisy.")
    if any(r["caveat"].startswith("FAILED") for r in rows):
        print("\nSOME RUNS FAILED (see caveat column); they are left out of the orders and the plot.")
    C.write_json(NAME, {"args": {k: v for k, v in vars(a).items() if k != "worker_json"},
                        "threads": threads, "rows": rows, "orders": orders}, json_path)
    plot(a, rows, orders, png_path)


def plot(a, rows, orders, png_path):
    plt = C.pyplot()
    fig, axes = plt.subplots(2, len(a.cases), figsize=(5.2 * len(a.cases), 8), squeeze=False)
    markers = {"bgk": "o", "mrt": "s"}
    for j, case in enumerate(a.cases):
        ax_n, ax_t = axes[0][j], axes[1][j]
        for coll in a.collisions:
            rs = [r for r in rows if r["case"] == case and r["collision"] == coll and r["error"]]
            o = next(o for o in orders if o["case"] == case and o["collision"] == coll)
            ns = [r["n"] for r in rs]
            es = [r["error"] for r in rs]
            ws = [r["wall_time"] for r in rs]
            ax_n.loglog(ns, es, marker=markers.get(coll, "^"),
                        label=f"{coll} (order {C.fmt(o['observed_order'], '.2f')})")
            ax_t.loglog(ws, es, marker=markers.get(coll, "^"), label=coll)
            for n, w, e in zip(ns, ws, es):
                ax_t.annotate(str(n), (w, e), textcoords="offset points", xytext=(4, 3), fontsize=7)
        rs = [r for r in rows if r["case"] == case and r["error"]]
        if rs:
            n0 = min(r["n"] for r in rs)
            e0 = max(r["error"] for r in rs if r["n"] == n0)
            nn = sorted({r["n"] for r in rs})
            ax_n.loglog(nn, [e0 * (n0 / n) ** 2 for n in nn], "k--", lw=0.8, label="order 2")
        ax_n.set_xlabel("n (cells across)")
        ax_n.set_ylabel("relative L2 velocity error")
        ax_n.set_title(case)
        ax_t.set_xlabel("wall time of the time loop [s]")
        ax_t.set_ylabel("relative L2 velocity error")
        for ax in (ax_n, ax_t):
            ax.grid(True, which="both", alpha=0.3)
            ax.legend(fontsize=8)
    fig.suptitle("D3Q27: error vs resolution and vs wall time")
    fig.tight_layout()
    C.save_figure(fig, NAME, png_path)


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Accuracy against cost of the fluid-solid coupling (partially saturated cells):
drag of a fixed sphere against run time, at several resolutions (cells per
sphere diameter D).

  array   (default) Stokes drag factor K of a simple cubic array of spheres,
          solid fraction c = 0.0335 (R/L = 0.2), body-force driven periodic box,
          Re = 0.1 at every D, tau 0.7, against Sangani & Acrivos 1982's fit to
          Zick & Homsy's solution (rockscour.validation.coupling_cases.
          sphere_array_drag): no confinement to separate, the error is the
          coupling's (and the fit's).
  stream  drag coefficient of a sphere in a uniform stream at Re (default 10),
          quarter duct with free-slip walls, against Schiller & Naumann
          (coupling_cases.sphere_drag), in the duct the tests use at that Re
          (coupling_cases.SPHERE_DRAG_DUCTS; sizes in D, so only the resolution
          changes): the error includes the duct's confinement.

Each resolution runs to a steady state (relative change of K or Cd per chunk
below --rel-tol twice in a row); wall time is the time loop only.

    /usr/bin/python3 bench/coupling_drag.py [--quick] [--threads 2] [--case array|stream]
"""
import argparse
import math
import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common as C  # noqa: E402

NAME = "coupling_drag"
SIZES = {"array": ([8, 12, 16, 24], [8, 12]), "stream": ([8, 12, 16], [8, 12])}


def parse_args():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--case", choices=sorted(SIZES), default="array")
    p.add_argument("--diameters", default=None, help="comma list of cells per sphere diameter "
                   "(default array 8,12,16,24; stream 8,12,16; quick 8,12)")
    p.add_argument("--tau", type=float, default=0.7, help="array: relaxation time (default 0.7)")
    p.add_argument("--re", type=float, default=10.0, help="stream: Reynolds number (default 10)")
    p.add_argument("--rel-tol", type=float, default=None,
                   help="steady-state tolerance per chunk (default array 1e-4, stream 5e-4)")
    C.add_common_args(p, threads_default=os.cpu_count())
    a = p.parse_args()
    a.diameters = ([float(x) for x in a.diameters.split(",")] if a.diameters
                   else [float(d) for d in SIZES[a.case][1 if a.quick else 0]])
    if len(a.diameters) < 2:
        p.error("need at least 2 diameters")
    return a


def run_case(a, d, cases):
    if a.case == "array":
        cells = int(round(d / 0.4))  # R/L = 0.2
        r = cases.sphere_array_drag(cells=cells, radius_ratio=0.5 * d / cells, tau=a.tau,
                                    rel_tol=a.rel_tol or 1e-4, max_steps=60000)
        r["value"], r["reference"] = r["k"], r["k_ref"]
    else:
        r = cases.sphere_drag(a.re, diameter=d, rel_tol=a.rel_tol or 5e-4, **cases.SPHERE_DRAG_DUCTS.get(a.re, {}))
        r["value"], r["reference"] = r["cd"], r["cd_ref"]
    return r


def main():
    a = parse_args()
    name = NAME if a.case == "array" else f"{NAME}_{a.case}_re{a.re:g}"
    json_path, png_path, threads = C.start_run(name, a)
    C.core()
    from rockscour.validation import coupling_cases as cases
    print(f"coupling_drag: {threads} thread(s), case {a.case}, D = {a.diameters}", flush=True)
    rows = []
    for d in a.diameters:
        with C.LoadMonitor(threads) as mon:
            r = run_case(a, d, cases)
        r.pop("history", None)
        cells = r.get("cells") if a.case == "stream" else r["cells"] ** 3
        r["cell_count"] = cells
        r["mlups"] = r["cell_updates"] / r["seconds"] / 1e6 if r["seconds"] > 0 else None
        r["load"] = mon.result()
        r["caveat"] = C.load_caveat(r["load"])
        if not r["converged"]:
            r["caveat"] = ("NOT STEADY; " + r["caveat"]).rstrip("; ")
        if rows:
            prev = rows[-1]
            r["local_order"] = (-math.log(abs(r["error"]) / abs(prev["error"])) / math.log(d / prev["diameter_cells"])
                                if r["error"] and prev["error"] else None)
        rows.append(r)
        print(f"  D={d:5.1f} cells={cells:8d} tau={r['tau']:.3f} steps={r['steps']:6d} "
              f"value={r['value']:.4f} ref={r['reference']:.4f} error={r['error']:+.3%} "
              f"wall={r['seconds']:.1f} s", flush=True)
    import numpy as np
    ds = np.log([r["diameter_cells"] for r in rows])
    es = np.log([abs(r["error"]) for r in rows])
    ws = np.log([r["seconds"] for r in rows])
    order = float(-np.polyfit(ds, es, 1)[0])
    cost_slope = float(np.polyfit(ws, es, 1)[0])
    # Richardson on the values themselves (the error can change sign, its log cannot be fitted then)
    last = rows[-3:]
    rich_order, extrapolated = (cases.observed_order([r["value"] for r in last], [r["diameter_cells"] for r in last])
                                if len(rows) >= 3 else (None, None))
    print()
    C.print_table(rows, [
        ("diameter_cells", "D", ".1f"), ("cell_count", "cells", "d"), ("tau", "tau", ".3f"),
        ("steps", "steps", "d"), ("value", "K" if a.case == "array" else "Cd", ".4f"),
        ("reference", "ref", ".4f"), (lambda r: 100 * r["error"], "error_%", "+.2f"),
        (lambda r: 100 * (r["tail"] or 0.0), "tail_%", ".3f"), ("seconds", "wall_s", ".1f"),
        ("mlups", "MLUPS", ".2f"), ("local_order", "order", ".2f"), ("caveat", "caveat", ""),
    ], title=f"Coupling drag ({a.case}): error vs resolution and wall time "
             f"(order = local order of |error| against the previous D)")
    print(f"\nobserved order (least squares, |error| vs D): {order:.2f}; "
          f"d(log |error|)/d(log wall): {cost_slope:.2f}")
    if rich_order is not None:
        print(f"Richardson from the finest three values: order {rich_order:.2f}, extrapolated "
              f"{extrapolated:.4f} ({extrapolated / rows[-1]['reference'] - 1:+.2%} against the reference)")
    else:
        print("Richardson from the finest three values: differences not monotone, no order")
    if any(r["caveat"] for r in rows):
        print("CAVEAT: see the caveat column (machine load or a run that did not reach steady state).")
    C.write_json(name, {"args": {k: v for k, v in vars(a).items() if k != "worker_json"},
                                  "threads": threads, "rows": rows, "observed_order": order,
                                  "error_vs_time_slope": cost_slope, "richardson_order": rich_order,
                                  "richardson_extrapolated": extrapolated,
                                  "richardson_error": (extrapolated / rows[-1]["reference"] - 1
                                                       if extrapolated is not None else None)}, json_path)
    plot(a, rows, order, name, png_path)


def plot(a, rows, order, name, png_path):
    plt = C.pyplot()
    fig, (ax_d, ax_t) = plt.subplots(1, 2, figsize=(10.5, 4.2))
    ds = [r["diameter_cells"] for r in rows]
    es = [abs(r["error"]) for r in rows]
    ws = [r["seconds"] for r in rows]
    ax_d.loglog(ds, es, "s-", label=f"|error| (order {order:.2f})")
    ax_d.loglog(ds, [es[0] * ds[0] / d for d in ds], "k--", lw=0.8, label="order 1")
    ax_d.loglog(ds, [es[0] * (ds[0] / d) ** 2 for d in ds], "k:", lw=0.8, label="order 2")
    ax_d.set_xlabel("cells per sphere diameter D")
    ax_t.loglog(ws, es, "s-")
    for d, w, e in zip(ds, ws, es):
        ax_t.annotate(f"D={d:g}", (w, e), textcoords="offset points", xytext=(4, 3), fontsize=7)
    ax_t.set_xlabel("wall time of the time loop to steady state [s]")
    what = ("|K / K_Sangani-Acrivos - 1|, simple cubic array c = 0.0335" if a.case == "array"
            else f"|Cd / Cd_Schiller-Naumann - 1|, Re = {a.re:g}")
    for ax in (ax_d, ax_t):
        ax.set_ylabel("relative drag error")
        ax.grid(True, which="both", alpha=0.3)
    ax_d.legend(fontsize=8)
    fig.suptitle(f"Partially saturated cells, fixed sphere: {what}", fontsize=10)
    fig.tight_layout()
    C.save_figure(fig, name, png_path)


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""How the partially saturated sphere's drag depends on the relaxation time tau
(viscosity in lattice units) and on the solid weighting.

Stokes drag factor K of a simple cubic array of spheres, solid fraction
c = 0.0335 (R/L = 0.2), Re = 0.1, against Sangani & Acrivos 1982
(rockscour.validation.coupling_cases.sphere_array_drag): no confinement to
separate, so the error is the coupling's. For each tau, D = 8 and 12 cells per
diameter, Holdych's weighting (the default) and B = eps (linear), MRT and BGK.

Why it matters: with Holdych's weighting the sphere acts smaller as tau grows
(B < 1 bounds the friction the solid exerts, so the fluid slips further into
it when the viscosity is larger); a scene's tau sets how many cells a body
needs. docs/validation.md quotes the table.

    /usr/bin/python3 bench/coupling_tau.py [--quick] [--threads 1]
"""
import argparse

import common

TAUS = (0.6, 0.7, 0.8, 1.0)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    common.add_common_args(p, threads_default=1)
    args = p.parse_args()
    json_path, _, threads = common.start_run("coupling_tau", args)
    common.core()
    from rockscour.validation import coupling_cases as cases
    taus, diameters = ((0.6, 1.0), (8.0,)) if args.quick else (TAUS, (8.0, 12.0))
    variants = [("mrt", "holdych")] if args.quick else [("mrt", "holdych"), ("mrt", "linear"),
                                                        ("bgk", "holdych")]
    rows = []
    for collision, weighting in variants:
        for d in diameters:
            for tau in taus:
                cells = int(round(d / 0.4))
                r = cases.sphere_array_drag(cells=cells, radius_ratio=0.5 * d / cells, tau=tau, collision=collision,
                                            weighting=weighting, rel_tol=1e-4, max_steps=60000)
                row = {k: r[k] for k in ("collision", "weighting", "diameter_cells", "cells", "tau", "k", "k_ref",
                                         "error", "reynolds", "steps", "seconds", "converged")}
                rows.append(row)
                print(f"{collision} {weighting:8} D={d:4.1f} tau={tau:.2f} K={r['k']:.4f} error={r['error']:+.2%}"
                      f"{'' if r['converged'] else ' NOT STEADY'}", flush=True)
    common.print_table(rows, [("collision", "collision", ""), ("weighting", "weighting", ""),
                              ("diameter_cells", "D", ".0f"), ("tau", "tau", ".2f"), ("k", "K", ".4f"),
                              (lambda r: 100 * r["error"], "error_%", "+.2f"), ("steps", "steps", "d")],
                       title="sphere array, Stokes drag against Sangani & Acrivos, c = 0.0335")
    common.write_json("coupling_tau", {"threads": threads, "rows": rows}, json_path)


if __name__ == "__main__":
    main()

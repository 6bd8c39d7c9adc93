#!/usr/bin/env python3
"""Exact-contact fuzz: block pairs that touch with no overlap beyond round-off
(face-face boxes, mirrored faces, vertex on face, edge on edge; each
exactly touching, 1e-12 of the size apart and 1e-12 into each other;
rockscour.validation.contact_fuzz), one step each, no gravity. Counted per
class and placement: pairs refused at set-up, pairs that raised or turned
non-finite, pairs that moved (a touching pair has no reason to), and the time
per pair (set-up of a BlockSystem included). One thread.

Placements: 0.1 m blocks at the origin; 1 mm to 100 m blocks at the origin;
0.1 m blocks at 1e6 m (map coordinates). The dedicated LP solver everywhere,
GLPK (the reference) on the first placement.

    /usr/bin/python3 bench/dem_contact_fuzz.py             # 100 000 pairs per row
    /usr/bin/python3 bench/dem_contact_fuzz.py --quick     # 4 000 pairs per row
"""
import argparse
import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common as C  # noqa: E402

NAME = "dem_contact_fuzz"
PLACEMENTS = [
    ("origin, 0.1 m", (0.1, 0.1), ((0.0, 0.0, 0.0),)),
    ("origin, 1 mm-100 m", (1e-3, 1e2), ((0.0, 0.0, 0.0),)),
    ("at 1e6 m, 0.1 m", (0.1, 0.1), ((1e6, 0.0, 0.0), (0.0, 1e6, 0.0), (7e5, 7e5, 100.0))),
]


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--pairs", type=int, default=None, help="pairs per row (default 100 000, quick 4 000)")
    p.add_argument("--seed", type=int, default=14)
    C.add_common_args(p, threads_default=False)
    a = p.parse_args()
    a.pairs = a.pairs or (4_000 if a.quick else 100_000)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    json_path, _ = C.out_paths(NAME, a.out, a.quick)
    C.core()
    from rockscour.validation import contact_fuzz

    rows = []
    for solver in ("dedicated", "glpk"):
        for label, sizes, centres in PLACEMENTS if solver == "dedicated" else PLACEMENTS[:1]:
            r = contact_fuzz.run(a.pairs, seed=a.seed, sizes=sizes, centres=centres, solver=solver)
            for kind, t in r["classes"].items():
                rows.append({"solver": solver, "placement": label, "class": kind, **t,
                             "us_per_pair": 1e6 * r["seconds"] / r["pairs"]})
            print(f"{solver:9s} {label:20s} {r['pairs']} pairs, {r['seconds']:.1f} s; first problem: {r['first']}",
                  flush=True)
    C.print_table(rows, [("solver", "solver", ""), ("placement", "placement", ""), ("class", "class", ""),
                         ("pairs", "pairs", "d"), ("refused", "refused", "d"), ("non_finite", "non-finite", "d"),
                         ("moved", "moved", "d"), ("us_per_pair", "us/pair", ".0f")],
                  title="\nexactly touching pairs, one step each (no gravity)")
    C.write_json(NAME, {"args": vars(a), "rows": rows}, json_path)


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Contact checks per second per thread: GLPK against the dedicated solver of
the block-overlap linear programme (pkg/dem/OverlapLp, Boon et al. 2012), and
the cost of the analytic centre (the contact point) per overlapping contact.

Pair types (random rotations; unit-size blocks):
  cubes    two unit cubes                       (6 + 6 planes)
  hull20   convex hulls of 12 points: 20 faces   (20 + 20 planes)
  mixed    boxes, random plane sets and hulls    (6..56 planes each)
States: overlap (s* < 0) and apart (s* > 0): candidate poses are sorted by the
sign of their clearance. Starts of the dedicated solver:
  cold      no basis
  warm      trajectories of --steps poses, each moved by 1e-3 size and turned
            by 1e-3 rad from the previous one; every pose starts from the
            previous pose's basis (the DEM case: one contact over time steps)
  unmoved   every pose starts from its own optimal basis (the best case)
GLPK always builds a fresh problem (its cold time is the reference of every
row). Everything is solved and timed in C++ (_bench.overlap_lp_batch,
std::chrono over whole batches, fastest of --repeats passes), one thread.
Speed-up = GLPK ns / dedicated ns, measured in the same process and run.

    /usr/bin/python3 bench/dem_contact_solvers.py           # 2000 pairs per row, 5 passes
    /usr/bin/python3 bench/dem_contact_solvers.py --quick   # 300 pairs, 2 passes
"""
import argparse
import math
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common as C  # noqa: E402

NAME = "dem_contact_solvers"
AXES = [[1, 0, 0], [0, 1, 0], [0, 0, 1], [-1, 0, 0], [0, -1, 0], [0, 0, -1]]
TYPES = ["cubes", "hull20", "mixed"]


def parse_args():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--pairs", type=int, default=None, help="pairs per row (default 2000, quick 300)")
    p.add_argument("--repeats", type=int, default=None, help="timed passes per row (default 5, quick 2)")
    p.add_argument("--steps", type=int, default=20, help="poses per warm trajectory")
    p.add_argument("--seed", type=int, default=2012)
    C.add_common_args(p, threads_default=False)
    a = p.parse_args()
    a.pairs = a.pairs or (300 if a.quick else 2000)
    a.repeats = a.repeats or (2 if a.quick else 5)
    return a


# --------------------------------------------------------------------------- geometry

def rotation(np, rng):
    q, r = np.linalg.qr(rng.standard_normal((3, 3)))
    q *= np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def small_rotation(np, rng, angle):
    k = rng.standard_normal(3)
    k /= np.linalg.norm(k)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


class Shape:
    """Body-frame planes about the centroid and the circumradius."""

    def __init__(self, np, block):
        self.normals = np.asarray(block.normals)
        self.offsets = np.asarray(block.distances_from_centroid)
        self.radius = float(np.linalg.norm(block.vertices - block.centroid, axis=1).max())

    def placed(self, R, c):
        n = self.normals @ R.T
        return n, self.offsets + n @ c


def make_shapes(np, core, rng, kind, count=30):
    Block = core.ConvexBlock
    shapes = []
    while len(shapes) < count:
        try:
            if kind == "cubes":
                blk = Block.from_planes(np.array(AXES, float), [0.5] * 6)
            elif kind == "hull20":
                p = rng.standard_normal((12, 3))
                blk = Block.from_vertices(0.5 * p / np.linalg.norm(p, axis=1)[:, None])
            else:
                pick = len(shapes) % 3
                if pick == 0:
                    blk = Block.from_planes(np.array(AXES, float), list(rng.uniform(0.2, 0.6, 3)) * 2)
                elif pick == 1:
                    n = np.vstack([AXES, rng.standard_normal((int(rng.integers(2, 30)), 3))])
                    n /= np.linalg.norm(n, axis=1)[:, None]
                    blk = Block.from_planes(n, rng.uniform(0.35, 0.65, len(n)), drop_redundant=True)
                else:
                    p = rng.standard_normal((int(rng.integers(5, 31)), 3))
                    blk = Block.from_vertices(0.5 * p / np.linalg.norm(p, axis=1)[:, None])
        except ValueError:
            continue
        if kind != "hull20" or len(blk.normals) == 20:
            shapes.append(Shape(np, blk))
    return shapes


def candidates(np, rng, shapes, count):
    """(shape A, shape B, pose A, pose B) with centre distances 0..1.1 (r_A + r_B)."""
    out = []
    for _ in range(count):
        a, b = shapes[rng.integers(len(shapes))], shapes[rng.integers(len(shapes))]
        u = rng.standard_normal(3)
        u /= np.linalg.norm(u)
        ca = rng.uniform(-2, 2, 3)
        cb = ca + u * rng.uniform(0, 1.1) * (a.radius + b.radius)
        out.append((a, b, (rotation(np, rng), ca), (rotation(np, rng), cb)))
    return out


def stack(np, poses):
    normals, offsets, counts = [], [], []
    for a, b, pa, pb in poses:
        (na, ba), (nb, bb) = a.placed(*pa), b.placed(*pb)
        normals += [na, nb]
        offsets += [ba, bb]
        counts.append((len(ba), len(bb)))
    return np.vstack(normals), np.concatenate(offsets), np.array(counts, dtype=np.int64)


def trajectories(np, rng, poses, steps):
    """Each pose followed by steps-1 slightly moved and turned poses of the same pair."""
    out = []
    for a, b, pa, (R, c) in poses:
        for _ in range(steps):
            out.append((a, b, pa, (R, c)))
            c = c + 1e-3 * rng.standard_normal(3) / math.sqrt(3)
            R = small_rotation(np, rng, 1e-3) @ R
    return out


# --------------------------------------------------------------------------- timing

def time_rows(np, core, a):
    drivers = C.bench_drivers()
    rng = np.random.default_rng(a.seed)
    rows = []
    for kind in TYPES:
        shapes = make_shapes(np, core, rng, kind)
        pool = candidates(np, rng, shapes, 3 * a.pairs)
        s = drivers.overlap_lp_batch(*stack(np, pool), solvers=["dedicated"])["clearance_dedicated"]
        for state in ("overlap", "apart"):
            chosen = [p for p, v in zip(pool, s) if (v < -1e-6 if state == "overlap" else v > 1e-6)][:a.pairs]
            n_traj = max(1, len(chosen) // a.steps)
            for start in ("cold", "warm", "unmoved"):
                poses = trajectories(np, rng, chosen[:n_traj], a.steps) if start == "warm" else chosen
                normals, offsets, counts = stack(np, poses)
                warm = {"cold": "cold", "warm": "previous", "unmoved": "own"}[start]
                with C.LoadMonitor(1) as mon:
                    cpu0 = time.process_time()
                    r = drivers.overlap_lp_batch(normals, offsets, counts, solvers=["dedicated", "glpk"], warm=warm,
                                              repeats=a.repeats, analytic_centre=(state == "overlap"))
                    cpu = time.process_time() - cpu0
                size = np.ones(len(counts))
                disc = float(np.max(np.abs(r["clearance_dedicated"] - r["clearance_glpk"]) / size))
                overlap = r["clearance_dedicated"] < 0
                row = {
                    "type": kind, "state": state, "start": start, "pairs": len(counts),
                    "planes_mean": float(counts.sum(axis=1).mean()),
                    "ns_glpk": r["ns_glpk"], "ns_dedicated": r["ns_dedicated"],
                    "ns_glpk_runs": r["ns_per_pair_glpk"], "ns_dedicated_runs": r["ns_per_pair_dedicated"],
                    "speedup": r["ns_glpk"] / r["ns_dedicated"],
                    "checks_per_s_glpk": 1e9 / r["ns_glpk"], "checks_per_s_dedicated": 1e9 / r["ns_dedicated"],
                    "pivots_mean": float(r["iterations_dedicated"].mean()),
                    "glpk_iterations_mean": float(r["iterations_glpk"].mean()),
                    "fraction_overlapping": float(overlap.mean()),
                    "max_discrepancy_m": disc, "fallbacks": int(r["fallbacks"]),
                    "ns_centre": r.get("ns_per_centre"),
                    "centre_iterations_mean": (float(r["centre_iterations"][overlap].mean())
                                               if state == "overlap" and overlap.any() else None),
                    "centre_converged": (bool(r["centre_converged"][overlap].all())
                                         if state == "overlap" and overlap.any() else None),
                    "cpu_seconds_whole_call": cpu, "load": mon.result(),
                }
                row["caveat"] = C.load_caveat(row["load"])
                rows.append(row)
                print(f"{kind:<7} {state:<8} {start:<8} {row['pairs']:>5} pairs: GLPK {row['ns_glpk']:8.0f} ns, "
                      f"dedicated {row['ns_dedicated']:7.0f} ns ({row['speedup']:5.1f}x), pivots "
                      f"{row['pivots_mean']:.2f}" + (f", centre {row['ns_centre']:.0f} ns" if row["ns_centre"] else "")
                      + (f"  [load: {row['caveat']}]" if row["caveat"] else ""), flush=True)
    return rows


def plot(rows, png_path):
    try:
        plt = C.pyplot()
    except Exception as e:  # matplotlib missing or broken: the table and JSON remain
        print(f"no figure: {type(e).__name__}: {e}")
        return None
    import numpy as np
    labels = [f"{r['type']}\n{r['state']}\n{r['start']}" for r in rows]
    x = np.arange(len(rows))
    fig, ax = plt.subplots(figsize=(max(8, 0.7 * len(rows)), 4.5))
    ax.bar(x - 0.2, [r["checks_per_s_glpk"] / 1e6 for r in rows], 0.4, label="GLPK (fresh problem)")
    ax.bar(x + 0.2, [r["checks_per_s_dedicated"] / 1e6 for r in rows], 0.4, label="dedicated")
    for i, r in enumerate(rows):
        ax.text(x[i] + 0.2, r["checks_per_s_dedicated"] / 1e6, f"{r['speedup']:.0f}x", ha="center",
                va="bottom", fontsize=7)
    ax.set_xticks(x)
    ax.set_xticklabels(labels, fontsize=7)
    ax.set_yscale("log")
    ax.set_ylabel("million contact checks per second per thread")
    ax.set_title("Block-overlap LP: GLPK vs dedicated solver (one thread)")
    ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8)
    return C.save_figure(fig, NAME, png_path)


def main():
    a = parse_args()
    json_path, png_path = C.out_paths(NAME, a.out, a.quick)
    import numpy as np
    core = C.core()
    print(f"{NAME}: {a.pairs} pairs per row, {a.repeats} timed passes (fastest reported), warm trajectories of "
          f"{a.steps} poses", flush=True)
    rows = time_rows(np, core, a)
    C.print_table(rows, [
        ("type", "pairs", ""), ("state", "state", ""), ("start", "start", ""), ("pairs", "n", "d"),
        ("planes_mean", "planes", ".1f"), ("ns_glpk", "GLPK_ns", ".0f"), ("ns_dedicated", "dedic_ns", ".0f"),
        ("speedup", "speedup", ".1f"), (lambda r: r["checks_per_s_glpk"] / 1e6, "GLPK_M/s", ".3f"),
        (lambda r: r["checks_per_s_dedicated"] / 1e6, "dedic_M/s", ".2f"), ("pivots_mean", "pivots", ".2f"),
        ("ns_centre", "centre_ns", ".0f"), ("centre_iterations_mean", "centre_it", ".2f"),
        ("max_discrepancy_m", "max|ds|_m", ".1e"), ("fallbacks", "fallb", "d"), ("caveat", "caveat", ""),
    ], title="\nns per contact check (fastest pass), one thread; speed-up = GLPK / dedicated in the same run; "
             "centre = analytic centre per overlapping contact")
    C.write_json(NAME, {"args": vars(a), "rows": rows,
                        "notes": "GLPK: fresh glp_prob per check (tol_bnd = tol_dj = 1e-12, offsets scaled to "
                                 "|b| <= 1). Times: std::chrono over whole batches in C++, fastest pass."},
                 json_path)
    plot(rows, png_path)


if __name__ == "__main__":
    main()

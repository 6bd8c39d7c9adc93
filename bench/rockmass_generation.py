"""Rock mass generation time (rockscour.rockmass, pkg/dem/RockMass.hpp)
against the block count, 10^3 to 10^5 blocks, on 1 and 2 threads, beside
SparkRocks' published single-node time per block.

Scene: a 20 x 20 x 10 m box cut by three persistent oblique sets (dip /
dip direction 34/020, 70/200, 62/300, spacings s, 1.3 s, 0.9 s), s chosen
per target count; 'stochastic' adds Fisher scatter (kappa 40), exponential
spacings and a non-persistent third set (discs of radius 2 s, about 850 of
them) at s = 1.2 m: its fictitious cuts make about 1.7 10^4 blocks. Timed: the generator call (RockMass(...)), median of
--repeat, each thread count in its own process. The sum of the block
volumes is checked against the box's (relative error printed).

Peer: SparkRocks (Gardner et al. 2017), experiment/64kWeakScaling.txt in its
repository: 64 000 blocks (unit cubes, three orthogonal sets) on one AWS
c3.xlarge node (4 vCPUs) in 211 489 to 1 265 080 (milliseconds, as its
RockSlicer prints) depending on the partition count: 3.3 to 19.8 ms per block.
Not the same machine nor the same joint geometry: the ratio says how far
apart the two are, not which algorithm is faster.
"""
import argparse
import math
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common as C  # noqa: E402

NAME = "rockmass_generation"
SPARKROCKS_MS_PER_BLOCK = (211489 / 64000, 1265080 / 64000)  # best and worst partition count, 1 c3.xlarge


def parse_args():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--spacings", default=None, help="comma list of the base spacing s [m] "
                   "(default 1.2,0.55,0.26 = about 10^3, 10^4, 10^5 blocks)")
    p.add_argument("--threads-list", default=None, help="comma list (default 1 and all CPUs)")
    p.add_argument("--repeat", type=int, default=3)
    C.add_common_args(p, threads_default=False)
    a = p.parse_args()
    a.spacings = [float(s) for s in (a.spacings or ("1.2,0.55" if a.quick else "1.2,0.55,0.26")).split(",")]
    return a


def make(s, stochastic):
    from rockscour import rockmass as rm
    region = rm.Region.box((0, 0, 0), (20, 20, 10))
    if stochastic:
        sets = [rm.JointSet(dip=34, dip_direction=20, spacing=s, fisher_kappa=40, spacing_law="exponential"),
                rm.JointSet(dip=70, dip_direction=200, spacing=1.3 * s, fisher_kappa=40),
                rm.JointSet(dip=62, dip_direction=300, spacing=0.9 * s, radius=2 * s)]
    else:
        sets = [rm.JointSet(dip=34, dip_direction=20, spacing=s), rm.JointSet(dip=70, dip_direction=200, spacing=1.3 * s),
                rm.JointSet(dip=62, dip_direction=300, spacing=0.9 * s)]
    t0 = time.perf_counter()
    mass = rm.RockMass(region, sets, max_blocks=1e7, seed=1)
    return mass, time.perf_counter() - t0


def worker(a):
    C.core()
    rows = []
    cases = [(s, False) for s in a.spacings] + [(1.2, True)]
    for s, stochastic in cases:
        times = []
        for _ in range(a.repeat):
            mass, t = make(s, stochastic)
            times.append(t)
        error = abs(mass.volumes.sum() - 4000.0) / 4000.0
        t = statistics.median(times)
        rows.append({"case": "stochastic" if stochastic else "persistent", "spacing": s, "blocks": len(mass),
                     "seconds": t, "seconds_runs": times, "us_per_block": 1e6 * t / len(mass),
                     "planes": mass.blocks.planes, "cuts": mass.blocks.cuts, "volume_error": error})
        print(f"  [{C.os.environ.get('OMP_NUM_THREADS')} thr] {rows[-1]['case']:10s} s={s:<5} {len(mass):7d} blocks "
              f"{t:8.3f} s  {rows[-1]['us_per_block']:7.1f} us/block  volume error {error:.1e}", flush=True)
    return rows


def main():
    a = parse_args()
    if a.worker_json:
        for r in (rows := worker(a)):
            r["threads"] = int(C.os.environ.get("OMP_NUM_THREADS", "0"))
        C.write_worker_json(a.worker_json, rows)
        return
    json_path, png_path = C.out_paths(NAME, a.out, a.quick)
    rows = []
    for t in C.thread_counts(a.threads_list):
        rows += C.run_worker(__file__, ["--spacings", ",".join(map(str, a.spacings)), "--repeat", a.repeat], t)
    base = {(r["case"], r["spacing"]): r["seconds"] for r in rows if r["threads"] == 1}
    for r in rows:
        r["speedup"] = base[(r["case"], r["spacing"])] / r["seconds"]
        r["sparkrocks_ratio_best"] = SPARKROCKS_MS_PER_BLOCK[0] * 1e3 / r["us_per_block"]
        r["sparkrocks_ratio_worst"] = SPARKROCKS_MS_PER_BLOCK[1] * 1e3 / r["us_per_block"]
    C.print_table(rows, [("case", "case", ""), ("threads", "thr", "d"), ("spacing", "s_m", ".3g"),
                         ("blocks", "blocks", "d"), ("seconds", "time_s", ".3f"), ("us_per_block", "us/block", ".1f"),
                         ("speedup", "x1thr", ".2f"), ("sparkrocks_ratio_best", "vs_SparkRocks", ".0f"),
                         ("volume_error", "vol_err", ".1e")],
                  title="\nRock mass generation (vs_SparkRocks: its best published ms/block over ours; "
                        "other machine, other joints)")
    C.write_json(NAME, {"machine": C.machine_info(), "args": vars(a), "rows": rows,
                        "sparkrocks_ms_per_block": SPARKROCKS_MS_PER_BLOCK}, json_path)
    plt = C.pyplot()
    fig, ax = plt.subplots(figsize=(6, 4))
    for t in sorted({r["threads"] for r in rows}):
        sel = [r for r in rows if r["threads"] == t and r["case"] == "persistent"]
        ax.loglog([r["blocks"] for r in sel], [r["seconds"] for r in sel], "o-", label=f"rockscour, {t} thread(s)")
    n = [1e3, 1e5]
    for ms, style in zip(SPARKROCKS_MS_PER_BLOCK, ("--", ":")):
        ax.loglog(n, [ms * 1e-3 * x for x in n], "k" + style, label=f"SparkRocks, {ms:.1f} ms/block (4 vCPU)")
    ax.axhline(10, color="r", lw=0.8, label="target: 10^5 blocks in 10 s")
    ax.set_xlabel("blocks")
    ax.set_ylabel("generation time [s]")
    ax.legend(fontsize=7)
    C.save_figure(fig, NAME, png_path)


if __name__ == "__main__":
    main()

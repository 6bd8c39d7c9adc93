"""Block DEM steps per second on piles of random blocks, 1 and 2 threads, and
side by side with YADE's Polyhedra on the very same pile.

Piles (bench/dem_scenes.pile, base 1.8 m x sqrt(n / 1000), so every pile is
about as tall): the lattice falls into its box with soft joints (jkn / 30,
dt = half the critical one, Cundall damping 0.3) for `settle` simulated seconds,
then the stiffness is raised in steps of sqrt(10) (60 steps each) to its real value, and
`timed` steps are timed at the real stiffness.

YADE pile: the pile bench/peer_yade_polyhedra.py settled in YADE
(bench/results/peer_yade_pile_settled.npz: global corners, velocities, walls),
loaded as it is by both codes in this run: ours, and YADE Polyhedra
(`yade -n -j1 -x bench/peer_yade_polyhedra.py --cases pile --from-npz ...`,
one thread), same stiffness (YADE's volumetric kn_Y = young/2 = kn/A_REF N/m^3
equals our jkn: both give F = jkn * V), same dt, damping and friction. Rows
are labelled with the pile's block count as read from the file.

usage: bench/dem_pile.py [--quick] [--sizes 100 1000 10000] [--thread-counts 1 2]
                         [--yade-steps 30] [--no-yade-pile]
"""
import argparse
import json
import math
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common  # noqa: E402
import dem_scenes  # noqa: E402

MAT = dem_scenes.MATERIAL
JKN = MAT["kn"] / dem_scenes.A_REF  # Pa/m: same face-face stiffness as kn [N/m] on A_REF
PEER_NPZ = common.RESULTS / "peer_yade_pile_settled.npz"
PEER_SCRIPT = Path(__file__).resolve().parent / "peer_yade_polyhedra.py"


def material_args(jkn):
    return dict(density=MAT["density"], normal_stiffness=jkn, shear_stiffness=jkn * MAT["ks_over_kn"],
                friction_angle=math.radians(MAT["friction_deg"]))


def new_system(walls, damping):
    common.core()
    from rockscour import blocks
    system = blocks.BlockSystem(gravity=MAT["gravity"], damping=damping)
    mat = system.add_material(**material_args(JKN))
    for lo, hi in walls:
        lo, hi = np.asarray(lo), np.asarray(hi)
        blocks.add_block(system, blocks.box(*(hi - lo), centre=(lo + hi) / 2), mat, fixed=True)
    return system, mat, blocks


def dt_for(system, jkn):
    masses = [system.mass(i) for i in range(len(system)) if not system.is_fixed(i)]
    return dem_scenes.critical_dt(min(masses), jkn * dem_scenes.A_REF)


CACHE = common.REPO / "build" / "bench-cache"


def settled_pile(n, settle):
    """The settled pile of n blocks; the first worker settles it and leaves the
    state in build/bench-cache, later workers (other thread counts) start
    from there."""
    base = 1.8 * max(0.5, math.sqrt(n / 1000))
    scene = dem_scenes.pile(n, seed=0, base=base)
    system, mat, blocks = new_system(scene["container"]["walls"], damping=0.3)
    for vertices, centre in scene["blocks"]:
        blocks.add_block(system, blocks.ConvexBlock.from_vertices(vertices), mat, offset=centre)
    cache = CACHE / f"pile_{n}_settle{settle:g}.npz"
    if cache.exists():
        state = np.load(cache)
        for i in range(len(system)):
            if not system.is_fixed(i):
                system.set_pose(i, state["positions"][i], state["orientations"][i])
                system.set_velocity(i, state["velocities"][i])
                system.set_angular_velocity(i, state["angular_velocities"][i])
        system.time_step = min(float(state["dt"]), system.critical_time_step)
        return system, {"settle_wall_s": None, "stages": json.loads(str(state["stages"])), "base": base,
                        "settled_by": "cache"}
    t0 = time.perf_counter()
    stages = []
    jkn = JKN / 30
    while True:
        system.set_material(mat, **material_args(jkn))
        system.time_step = (0.5 * system.critical_time_step if not stages
                            else min(dt_for(system, jkn), system.critical_time_step))
        steps = int(settle / system.time_step) if not stages else 60
        system.step(steps)
        stages.append({"jkn": jkn, "dt": system.time_step, "steps": steps, "contacts": system.contact_count,
                       "kinetic_energy": system.kinetic_energy})
        if jkn >= JKN * 0.999:
            break
        jkn = min(JKN, jkn * math.sqrt(10))
    CACHE.mkdir(parents=True, exist_ok=True)
    np.savez(cache, positions=system.positions, orientations=system.orientations, velocities=system.velocities,
             angular_velocities=system.angular_velocities, dt=system.time_step, stages=json.dumps(stages))
    return system, {"settle_wall_s": time.perf_counter() - t0, "stages": stages, "base": base,
                    "settled_by": "this run"}


def yade_pile():
    d = np.load(PEER_NPZ)
    walls = list(zip(d["walls_lo"], d["walls_hi"]))
    system, mat, blocks = new_system(walls, damping=0.3)
    off = d["offsets"]
    for i in range(int(d["n"])):
        blocks.add_block(system, blocks.ConvexBlock.from_vertices(d["vertices"][off[i]:off[i + 1]]), mat,
                         velocity=d["vel"][i])
    system.time_step = dt_for(system, JKN)
    return system, {"source": str(PEER_NPZ.name), "yade_time": float(d["time"]), "blocks": int(d["n"])}


def yade_peer_pile(steps):
    """YADE Polyhedra on the same pile file, one thread, in this run: its 'pile' record, or
    {'error': why}."""
    yade = shutil.which("yade")
    if yade is None:
        return {"error": "yade not on PATH"}
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "peer.json"
        res, err = common.run_json_command([yade, "-n", "-j1", "-x", PEER_SCRIPT, "--cases", "pile", "--from-npz",
                                            PEER_NPZ, "--timed-steps", steps, "--out", out], 1, out, timeout=3600)
    return {"error": err} if res is None else {**res["pile"], "yade_version": res.get("yade_version")}


def time_steps(system, timed, warmup=1):
    system.step(warmup)  # the first step after set-up builds the pair list
    t0 = time.perf_counter()
    system.step(timed)
    wall = time.perf_counter() - t0
    contacts = system.contact_count
    return {"dt": system.time_step, "timed_steps": timed, "wall_s": wall, "steps_per_s": timed / wall,
            "contacts": contacts, "contacts_per_block": contacts / max(1, sum(not system.is_fixed(i) for i in range(len(system)))),
            "candidate_pairs": system.candidate_pairs, "us_per_contact_step": 1e6 * wall / timed / max(contacts, 1),
            "kinetic_energy": system.kinetic_energy}


def worker(args):
    threads = int(common.os.environ.get("OMP_NUM_THREADS", "0"))
    rows = []
    for n in args.sizes:
        system, info = settled_pile(n, args.settle)
        timed = max(20, int(args.timed * 1000 / max(n, 1000)))
        rows.append({"pile": f"own, {n} blocks", "blocks": n, "threads": threads, **info, **time_steps(system, timed)})
        print(f"  {rows[-1]['pile']}, {threads} thr: {rows[-1]['steps_per_s']:.1f} steps/s, {rows[-1]['contacts']} "
              f"contacts, {rows[-1]['us_per_contact_step']:.2f} us/contact/step (settled in "
              f"{info['settle_wall_s'] or 0:.0f} s, {info['settled_by']})", flush=True)
    if PEER_NPZ.exists() and not args.no_yade_pile:
        # The very steps YADE times (3 warm-up, then --yade-steps): the pile
        # loosens as it steps (contacts 3 845 -> 2 959 in 200 steps), so a
        # longer window would favour ours. Short windows: the median of 3 fresh loads.
        runs = []
        for _ in range(3):
            system, info = yade_pile()
            runs.append(time_steps(system, args.yade_steps, warmup=3))
        median = sorted(runs, key=lambda r: r["steps_per_s"])[1]
        rows.append({"pile": f"YADE's settled pile, {info['blocks']} blocks", "threads": threads, **info, **median,
                     "steps_per_s_of_3": [r["steps_per_s"] for r in runs]})
        print(f"  YADE's pile, {threads} thr: {rows[-1]['steps_per_s']:.1f} steps/s, {rows[-1]['contacts']} contacts",
              flush=True)
    common.write_worker_json(args.worker_json, {"rows": rows})


def plot(rows, versus, png_path):
    plt = common.pyplot()
    if plt is None:
        return
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    for threads in sorted({r["threads"] for r in rows}):
        own = sorted((r for r in rows if r["threads"] == threads and r["pile"].startswith("own")),
                     key=lambda r: r["blocks"])
        ax[0].loglog([r["blocks"] for r in own], [r["steps_per_s"] for r in own], "o-", label=f"rockscour, {threads} thr")
        ax[1].semilogx([r["blocks"] for r in own], [r["us_per_contact_step"] for r in own], "o-",
                       label=f"rockscour, {threads} thr")
    if versus:
        n = versus["blocks"]
        ax[0].loglog([n], [versus["yade_steps_per_s"]], "s", label="YADE Polyhedra, 1 thr (its pile)")
        ax[1].semilogx([n], [versus["yade_us_per_contact_step"]], "s", label="YADE Polyhedra, 1 thr")
        ax[1].set_yscale("log")
    ax[0].set_xlabel("blocks")
    ax[0].set_ylabel("steps / s")
    ax[1].set_xlabel("blocks")
    ax[1].set_ylabel("µs per contact per step")
    for a in ax:
        a.grid(True, which="both", alpha=0.3)
        a.legend(fontsize=8)
    fig.suptitle("Settled piles of random blocks (bench/dem_pile.py)")
    fig.tight_layout()
    common.save_figure(fig, "dem_pile", png_path)


def main():
    p = common.add_common_args(argparse.ArgumentParser(description=__doc__), threads_default=False)
    p.add_argument("--sizes", type=int, nargs="+", default=[100, 1000, 10000])
    p.add_argument("--settle", type=float, default=0.8, help="simulated time with soft joints [s]")
    p.add_argument("--timed", type=int, default=200, help="steps timed (scaled down above 1000 blocks)")
    p.add_argument("--thread-counts", type=int, nargs="+", default=[2, 1],
                   help="the first settles the piles (so 2 first: faster)")
    p.add_argument("--no-yade-pile", action="store_true")
    p.add_argument("--yade-steps", type=int, default=30, help="steps YADE Polyhedra times on its pile")
    args = p.parse_args()
    if args.worker_json:
        return worker(args)
    if args.quick:
        args.sizes, args.settle, args.timed, args.no_yade_pile = [100], 0.2, 50, True
    json_path, png_path = common.out_paths("dem_pile", args.out, args.quick)
    rows = []
    with common.LoadMonitor(max(args.thread_counts), children=True) as load:
        for threads in args.thread_counts:
            extra = ["--no-yade-pile"] if args.no_yade_pile else []
            rows += common.run_worker(__file__, ["--sizes", *args.sizes, "--settle", args.settle,
                                                 "--timed", args.timed, "--yade-steps", args.yade_steps, *extra],
                                                threads)["rows"]
    columns = [("pile", "pile", ""), ("threads", "threads", "d"), ("contacts", "contacts", "d"),
               ("contacts_per_block", "per block", ".2f"), ("steps_per_s", "steps/s", ".1f"),
               ("us_per_contact_step", "us/contact/step", ".2f")]
    common.print_table(rows, columns, title="rockscour block DEM, settled piles")
    payload = {"rows": rows, "load": load.result(), "caveat": common.load_caveat(load.result())}
    versus = None
    same = {r["threads"]: r for r in rows if r["pile"].startswith("YADE")}
    if 1 in same:
        print(f"YADE Polyhedra, 1 thread, {args.yade_steps} steps on the same pile file ...", flush=True)
        yade = yade_peer_pile(args.yade_steps)
        payload["yade_polyhedra"] = yade
        if "error" in yade:
            print(f"  YADE Polyhedra did not run: {yade['error']}")
        else:
            ours = same[1]
            versus = {"blocks": ours["blocks"], "yade_blocks": yade["n_blocks"],
                      "yade_steps_per_s": yade["steps_per_s"], "yade_contacts": yade["touching_contacts"],
                      "yade_us_per_contact_step": yade["us_per_contact_step"],
                      "ours_steps_per_s": ours["steps_per_s"], "ours_contacts": ours["contacts"],
                      "ours_us_per_contact_step": ours["us_per_contact_step"],
                      "speedup_steps": ours["steps_per_s"] / yade["steps_per_s"],
                      "speedup_per_contact": yade["us_per_contact_step"] / ours["us_per_contact_step"]}
            if 2 in same:
                versus["speedup_steps_2_threads"] = same[2]["steps_per_s"] / yade["steps_per_s"]
            print(f"versus YADE Polyhedra on the same {ours['blocks']}-block pile, this run, 1 thread each:")
            for k, v in versus.items():
                print(f"  {k}: {v:.4g}")
    payload["versus_yade"] = versus
    common.write_json("dem_pile", payload, json_path)
    plot(rows, versus, png_path)


if __name__ == "__main__":
    main()

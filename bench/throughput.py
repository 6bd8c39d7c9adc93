#!/usr/bin/env python3
"""Throughput of the D3Q27 stream-collide kernel in MLUPS (million lattice-cell
updates per second = cells * steps / s / 1e6), against the memory roofline.

Scenes (n^3 cells, lattice units, tau = 0.6):
  periodic  fully periodic box
  channel   no-slip walls at z- and z+, periodic in x and y; the +force
            variants drive it with gravity along x
Variants:
  bgk         BGK collision
  mrt         MRT (Suga) collision
  mrt+force   MRT + Guo forcing (gravity --gravity along x)
  mrt+wale    MRT + WALE LES (les=True)
  mrt+force+wale  (only with --variants all) everything a scour scene uses
Each scene starts from rho = 1 and a small random velocity (|u| ~ 1e-3); the
kernel the scene selects (FluidLattice.variant) is recorded.

Every thread count runs in its own process (OMP_NUM_THREADS=T,
OMP_PROC_BIND=spread, OMP_PLACES=cores), which also measures the STREAM-like
copy bandwidth B (_core.copy_bandwidth, read + write counted) before and after
the kernels. Roofline: MLUPS_max = B / (2 * 27 * sizeof(real)) = B / 432 bytes
for doubles (each cell reads 27 and writes 27 populations, nothing else; the
WALE variant also moves the velocity fields, so its true bound is lower).

If build/bench-venv exists (scripts/bench_env.sh) or with --peer, the lbmpy peer
(bench/peer_lbmpy.py, periodic box, SRT and MRT) runs at the same n and thread
counts, taking turns with ours (never concurrently): both processes hold their
lattice and run alternate bursts of about --burst-time s, --turns times, the order
flipping each turn (bench/common.py take_turns). The ratio printed is the median of
the turns' ratios, with quartiles: on a shared VM whose speed drifts by 2x within
seconds, whole runs one after the other compared the moments, not the codes.

    /usr/bin/python3 bench/throughput.py            # 128^3, 1 and 2 threads, >= 2 s per variant
    /usr/bin/python3 bench/throughput.py --quick    # 48^3 smoke run (fits in cache: not a roofline test)
    /usr/bin/python3 bench/throughput.py --builds pack64,float   # also variant builds, as ratios
"""
import argparse
import json
import math
import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common as C  # noqa: E402
import turn_protocol  # noqa: E402

NAME = "throughput"
VARIANTS = ["bgk", "mrt", "mrt+force", "mrt+wale"]
ALL_VARIANTS = VARIANTS + ["mrt+force+wale"]
SCENES = ["periodic", "channel"]


def parse_args():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--n", type=int, default=None, help="cells per direction (default 128, quick 48)")
    p.add_argument("--threads-list", default=None,
                   help="comma list of thread counts (default 1,<ncpu>)")
    p.add_argument("--scenes", default=",".join(SCENES), help="comma list of periodic,channel")
    p.add_argument("--variants", default=",".join(VARIANTS),
                   help=f"comma list of {','.join(ALL_VARIANTS)}, or 'all'")
    p.add_argument("--min-time", type=float, default=None,
                   help="seconds per timed run (default 2, quick 0.4)")
    p.add_argument("--repeat", type=int, default=None,
                   help="timed runs per variant, median reported (default 3, quick 1)")
    p.add_argument("--tau", type=float, default=0.6)
    p.add_argument("--gravity", type=float, default=1e-6, help="lattice gravity of the +force variants")
    p.add_argument("--bw-bytes", type=float, default=None,
                   help="copy_bandwidth array size in bytes (default 512e6, quick 128e6)")
    p.add_argument("--builds", default="",
                   help="comma list of variant builds (scripts/build_variant.sh NAME -D...; e.g. pack64, float) "
                        "timed in the same run after the main build, each as a ratio to it")
    peer = p.add_mutually_exclusive_group()
    peer.add_argument("--peer", dest="peer", action="store_true", default=None,
                      help="run the lbmpy peer (needs build/bench-venv: bash scripts/bench_env.sh)")
    peer.add_argument("--no-peer", dest="peer", action="store_false", help="skip the lbmpy peer")
    p.add_argument("--turns", type=int, default=None,
                   help="bursts per code in the peer comparison (default 16, quick 4)")
    p.add_argument("--burst-time", type=float, default=None,
                   help="seconds per burst in the peer comparison (default 0.6, quick 0.2)")
    p.add_argument("--serve-variant", default=None, help=C.argparse_suppress())
    C.add_common_args(p, threads_default=False)
    a = p.parse_args()
    a.n = a.n or (48 if a.quick else 128)
    a.min_time = a.min_time or (0.4 if a.quick else 2.0)
    a.repeat = a.repeat or (1 if a.quick else 3)
    a.turns = a.turns or (4 if a.quick else 16)
    a.burst_time = a.burst_time or (0.2 if a.quick else 0.6)
    if a.turns < 2 or a.burst_time <= 0:
        p.error(f"--turns must be >= 2 (got {a.turns}) and --burst-time > 0 (got {a.burst_time})")
    a.bw_bytes = a.bw_bytes or (128e6 if a.quick else 512e6)
    a.threads_list = C.thread_counts(a.threads_list)
    a.builds = [b.strip() for b in a.builds.split(",") if b.strip()]
    a.scenes = [s.strip() for s in a.scenes.split(",") if s.strip()]
    a.variants = ALL_VARIANTS if a.variants == "all" else [v.strip() for v in a.variants.split(",") if v.strip()]
    for s in a.scenes:
        if s not in SCENES:
            p.error(f"unknown scene {s!r}")
    for v in a.variants:
        if v not in ALL_VARIANTS:
            p.error(f"unknown variant {v!r}")
    return a


# --------------------------------------------------------------------------- worker (one thread count)

def make_lattice(core, scene, variant, n, tau, gravity):
    import numpy as np
    s = core.FluidSettings()
    s.shape = [n, n, n]
    s.tau = tau
    s.collision = core.CollisionModel.bgk if variant == "bgk" else core.CollisionModel.mrt
    s.les = "wale" in variant
    s.gravity = [gravity if "force" in variant else 0.0, 0.0, 0.0]
    if scene == "channel":
        s.set_face(4, core.FaceRule(core.FaceType.no_slip))
        s.set_face(5, core.FaceRule(core.FaceType.no_slip))
    lat = core.FluidLattice(s)
    rng = np.random.default_rng(0)
    lat.initialise(np.ones((n, n, n)), 1e-3 * rng.standard_normal((3, n, n, n)))
    return lat


def worker(a):
    import numpy as np
    core = C.core()
    threads = int(os.environ.get("OMP_NUM_THREADS", "0"))
    info = dict(core.kokkos_info())
    real_bytes = int(info.get("real_bytes", 8))
    bytes_per_cell = 2 * 27 * real_bytes
    print(f"[{threads} thr] Kokkos {info['execution_space']} concurrency {info['concurrency']}, "
          f"real {real_bytes} B; copy bandwidth ...", flush=True)
    if int(info.get("concurrency", threads)) != threads:
        print(f"[{threads} thr] WARNING: Kokkos concurrency {info['concurrency']} != OMP_NUM_THREADS "
              f"{threads}", flush=True)
    bw0 = core.copy_bandwidth(array_bytes=a.bw_bytes, repeats=10)
    rows = []
    for scene in a.scenes:
        for variant in a.variants:
            lat = make_lattice(core, scene, variant, a.n, a.tau, a.gravity)
            cells = a.n ** 3
            with C.LoadMonitor(threads) as mon:
                t = C.time_lattice(lat, cells, min_time=a.min_time, warmup=2, repeat=a.repeat)
            u = lat.velocity()
            finite = bool(np.isfinite(u).all())
            row = {"scene": scene, "variant": variant, "threads": threads, "n": a.n, "cells": cells,
                   "kernel": C.variant_str(lat.variant), **t, "finite": finite, "load": mon.result(),
                   "prefetch": getattr(lat, "prefetch", None)}
            rows.append(row)
            plan = row["prefetch"]
            print(f"[{threads} thr] {scene:<8} {variant:<14} kernel {row['kernel']:<20} "
                  f"{t['mlups']:7.2f} MLUPS ({t['steps']} steps, {t['seconds']:.2f} s)"
                  + (f"  prefetch {plan['plan']} ({plan['origin']}"
                     + (", trials " + ", ".join(f"{k} {1e3 * v:.0f} ms" for k, v in plan["trials_s"].items())
                        if plan["trials_s"] else "") + ")" if plan else "")
                  + (f"  [load: {C.load_caveat(row['load'])}]" if C.load_caveat(row["load"]) else ""),
                  flush=True)
            del lat, u
    bw1 = core.copy_bandwidth(array_bytes=a.bw_bytes, repeats=10)
    bw = max(bw0, bw1)
    return {"threads": threads, "kokkos": info, "core_module": C.core_module_info(), "bandwidth_Bps": bw, "bandwidth_runs_Bps": [bw0, bw1],
            "bytes_per_cell": bytes_per_cell, "roofline_mlups": bw / bytes_per_cell / 1e6, "rows": rows}


# --------------------------------------------------------------------------- peer, in turns

def serve(a):
    """Ours as a TurnServer (bench/common.py): the periodic box of --serve-variant."""
    import numpy as np
    core = C.core()
    lat = make_lattice(core, "periodic", a.serve_variant, a.n, a.tau, a.gravity)
    lat.step(2)
    while (getattr(lat, "prefetch", None) or {}).get("origin") in ("untuned", "tuning"):
        lat.step(1)  # 'auto' finishes its trials before any burst is timed
    turn_protocol.serve(lat.step, {"variant": a.serve_variant, "kernel": C.variant_str(lat.variant),
                                   "prefetch": getattr(lat, "prefetch", None), "kokkos": dict(core.kokkos_info())},
                        lambda: {"finite": bool(np.isfinite(lat.velocity()).all())})


def compare_in_turns(a, threads):
    """ours (bgk, mrt) against lbmpy (srt, mrt), each pair taking turns; returns
    ({lbmpy method: its result}, [comparison rows], error or None)."""
    peers, rows = {}, []
    for ours_v, theirs_m in (("bgk", "srt"), ("mrt", "mrt")):
        if ours_v not in a.variants:
            continue
        print(f"[{threads} thr] ours {ours_v} and lbmpy {theirs_m} in turns: {a.turns} bursts of "
              f"~{a.burst_time} s each", flush=True)
        servers = []
        try:
            with C.LoadMonitor(threads, children=True) as mon:
                servers.append(C.TurnServer([C.PYTHON, __file__, "--n", a.n, "--tau", a.tau,
                                             "--gravity", a.gravity, "--serve-variant", ours_v],
                                            threads, "ours"))
                peer_cmd = [C.PEER_PYTHON, C.BENCH / "peer_lbmpy.py", "--n", a.n, "--serve", theirs_m]
                if a.quick:
                    peer_cmd += ["--sanity-n", "16"]
                servers.append(C.TurnServer(peer_cmd, threads, "lbmpy"))
                turns = C.take_turns(servers, a.n ** 3, a.turns, a.burst_time)
                ours_done, theirs_done = (sv.close() for sv in servers)
        except (OSError, RuntimeError, ValueError) as e:
            return peers, rows, f"{type(e).__name__}: {e}"
        finally:
            for sv in servers:
                sv.kill()
        mine, theirs, pair = turns["ours"], turns["lbmpy"], turns["ours/lbmpy"]
        info = servers[1].ready
        theirs_secs = sum(theirs["steps_per_burst"] * a.n ** 3 / m / 1e6 for m in theirs["mlups_runs"])
        peers[theirs_m] = {**info, "mlups": theirs["mlups_median"], "mlups_runs": theirs["mlups_runs"],
                           "steps_per_burst": theirs["steps_per_burst"], **theirs_done,
                           "periodicity_time_fraction": theirs_done["ghost_copy_s"] / theirs_secs}
        caveats = []
        load = mon.result()
        load["own_cpu_per_thread"] = None  # not meaningful: each server idles while the other runs
        if C.load_caveat(load):
            caveats.append(C.load_caveat(load))
        if info.get("threads") not in (None, threads):
            caveats.append(f"lbmpy ran {info['threads']} threads")
        if info.get("sanity") and not info["sanity"].get("ok"):
            caveats.append("lbmpy sanity FAIL")
        if not (ours_done["finite"] and theirs_done["finite_after_bench"]):
            caveats.append("NOT FINITE")
        rows.append({"threads": threads, "ours": ours_v, "lbmpy": theirs_m,
                     "ours_mlups": mine["mlups_median"], "lbmpy_mlups": theirs["mlups_median"],
                     "ours_mlups_runs": mine["mlups_runs"], "ours_prefetch": servers[0].ready.get("prefetch"),
                     "ratio": pair["ratio_median"], "ratio_quartiles": pair["ratio_quartiles"],
                     "ratios": pair["ratios"], "lbmpy_target": info.get("target"),
                     "lbmpy_vectorised": info.get("vectorised"),
                     "lbmpy_ghost_fraction": peers[theirs_m]["periodicity_time_fraction"],
                     "lbmpy_threads_reported": info.get("threads"), "load": load,
                     "caveat": "; ".join(caveats)})
        print(f"[{threads} thr] ours {ours_v} {mine['mlups_median']:.2f} MLUPS, lbmpy {theirs_m} "
              f"{theirs['mlups_median']:.2f} MLUPS; ours/lbmpy per turn: median {pair['ratio_median']:.2f}, "
              f"quartiles {pair['ratio_quartiles'][0]:.2f}-{pair['ratio_quartiles'][1]:.2f}", flush=True)
    return peers, rows, None


# --------------------------------------------------------------------------- main

def main():
    a = parse_args()
    if a.worker_json:
        C.write_worker_json(a.worker_json, worker(a))
        return
    if a.serve_variant:
        serve(a)
        return
    json_path, png_path = C.out_paths(NAME, a.out, a.quick)
    peer = a.peer if a.peer is not None else C.PEER_PYTHON.exists()
    if peer and not C.PEER_PYTHON.exists():
        sys.exit(f"--peer: {C.PEER_PYTHON} missing; run: bash scripts/bench_env.sh")
    fwd = ["--n", a.n, "--scenes", ",".join(a.scenes), "--variants", ",".join(a.variants),
           "--min-time", a.min_time, "--repeat", a.repeat, "--tau", a.tau, "--gravity", a.gravity,
           "--bw-bytes", a.bw_bytes]
    lattice_bytes = 2 * 27 * 8 * a.n ** 3
    l3 = C.l3_bytes()
    print(f"throughput: n={a.n} ({a.n ** 3} cells, {lattice_bytes / 1e6:.0f} MB of populations), "
          f"threads {a.threads_list}, >= {a.min_time} s x {a.repeat} per variant, "
          f"peer {'on' if peer else 'off'}", flush=True)
    workers, peers, peer_errors, variant_workers, comparisons = [], {}, {}, [], []
    for t in a.threads_list:
        workers.append(C.run_worker(__file__, fwd, t))
        for b in a.builds:
            print(f"[{t} thr] variant build {b}:", flush=True)
            variant_workers.append({**C.run_worker(__file__, fwd, t, build=b), "build": b})
        if peer:
            peers[t], rows_t, err = compare_in_turns(a, t)
            comparisons += rows_t
            if err:
                peer_errors[t] = err
                print(f"[{t} thr] lbmpy peer FAILED: {err}", flush=True)

    rows = [r for w in workers for r in w["rows"]]
    builds = {json.dumps(w.get("core_module"), sort_keys=True) for w in workers}
    if len(builds) > 1:
        print("WARNING: the compiled module changed between thread counts (rebuilt during the run): "
              + "; ".join(sorted(builds)), flush=True)
    roof = {w["threads"]: w["roofline_mlups"] for w in workers}
    base = {(r["scene"], r["variant"]): r["mlups"] for r in rows if r["threads"] == min(a.threads_list)}
    for r in rows:
        r["roofline_mlups"] = roof[r["threads"]]
        r["roofline_fraction"] = r["mlups"] / roof[r["threads"]]
        r["speedup"] = r["mlups"] / base[(r["scene"], r["variant"])]
        r["caveat"] = C.load_caveat(r["load"])

    print()
    for w in workers:
        print(f"{w['threads']} thread(s): copy bandwidth {w['bandwidth_Bps'] / 1e9:.2f} GB/s "
              f"(runs {', '.join(f'{b / 1e9:.2f}' for b in w['bandwidth_runs_Bps'])}) -> roofline "
              f"{w['roofline_mlups']:.2f} MLUPS at {w['bytes_per_cell']} B/cell")
    if l3 and lattice_bytes < l3:
        print(f"NOTE: the populations ({lattice_bytes / 1e6:.0f} MB) fit in L3 ({l3 / 1e6:.0f} MB): "
              f"cache numbers, the roofline fraction is not a DRAM roofline test")
    elif l3 and lattice_bytes < 2 * l3:
        print(f"NOTE: the populations ({lattice_bytes / 1e6:.0f} MB) are only {lattice_bytes / l3:.1f}x "
              f"the L3 ({l3 / 1e6:.0f} MB, as reported by the (virtual) CPU)")
    C.print_table(rows, [
        ("scene", "scene", ""), ("variant", "variant", ""), ("threads", "thr", "d"),
        ("kernel", "kernel(forcing/les/walls)", ""), ("steps", "steps", "d"), ("seconds", "time_s", ".2f"),
        ("mlups", "MLUPS", ".2f"), ("mlups_best", "best", ".2f"), ("roofline_mlups", "roof", ".1f"),
        (lambda r: 100 * r["roofline_fraction"], "%roof", ".1f"), ("speedup", "xthr1", ".2f"),
        (lambda r: r["load"]["other_cores"], "other_cores", ".2f"),
        (lambda r: (r.get("prefetch") or {}).get("plan", ""), "prefetch", ""),
        (lambda r: r["caveat"] or ("" if r["finite"] else "NOT FINITE"), "caveat", ""),
    ], title="\nOurs (MLUPS = median run; roof = copy bandwidth / bytes per cell; "
             "other_cores = CPU used by other processes during timing)")

    variant_rows = []
    for w in variant_workers:
        for r in w["rows"]:
            main_row = next(m for m in rows if (m["scene"], m["variant"], m["threads"]) ==
                            (r["scene"], r["variant"], r["threads"]))
            pack = w["kokkos"].get("pack_bytes")
            variant_rows.append({**r, "build": w["build"],
                                 "pack_bytes": pack.get(r["variant"].split("+")[0]) if isinstance(pack, dict) else pack,
                                 "real_bytes": w["kokkos"].get("real_bytes"),
                                 "prefetch_plan": (r.get("prefetch") or {}).get(
                                     "plan", "compiled out" if not w["kokkos"].get("prefetch_bytes", 0) else f"{w['kokkos']['prefetch_bytes']} B nta"),
                                 "ratio_to_main": r["mlups"] / main_row["mlups"],
                                 "roofline_fraction": r["mlups"] * 1e6 * w["bytes_per_cell"] / w["bandwidth_Bps"],
                                 "caveat": C.load_caveat(r["load"])})
    if variant_rows:
        main_info = workers[0]["kokkos"]
        C.print_table(variant_rows, [
            ("build", "build", ""), ("pack_bytes", "pack_B", "d"), ("real_bytes", "real_B", "d"),
            ("prefetch_plan", "prefetch", ""), ("scene", "scene", ""), ("variant", "variant", ""), ("threads", "thr", "d"),
            ("mlups", "MLUPS", ".2f"), ("ratio_to_main", "x_main", ".2f"),
            (lambda r: 100 * r["roofline_fraction"], "%roof", ".1f"), ("caveat", "caveat", ""),
        ], title=f"\nVariant builds against the main build (pack {main_info.get('pack_bytes')} B, "
                 f"real {main_info.get('real_bytes')} B, prefetch compiled {main_info.get('prefetch_compiled')}), same run; %roof at the variant's bytes per cell")

    if peer:
        C.print_table(comparisons, [
            ("threads", "thr", "d"), ("ours", "ours", ""), ("lbmpy", "lbmpy", ""),
            ("ours_mlups", "ours_MLUPS", ".2f"), ("lbmpy_mlups", "lbmpy_MLUPS", ".2f"),
            ("ratio", "ours/lbmpy", ".2f"),
            (lambda r: f"{r['ratio_quartiles'][0]:.2f}-{r['ratio_quartiles'][1]:.2f}", "quartiles", ""),
            ("lbmpy_target", "lbmpy_target", ""),
            (lambda r: None if r["lbmpy_ghost_fraction"] is None else 100 * r["lbmpy_ghost_fraction"],
             "lbmpy_ghost%", ".0f"), ("caveat", "caveat", ""),
        ], title=f"\nPeer: lbmpy, periodic {a.n}^3 box, same thread count, in turns ({a.turns} bursts "
                 f"of ~{a.burst_time} s each; MLUPS = median burst, ratio = median of the turns' ratios) "
                 "(lbmpy MRT = its orthogonal moment set with non-shear rates 1; ours = Suga MRT; "
                 "lbmpy times its periodic ghost-layer copy too)")
    if any(r["caveat"] for r in rows) or any(c["caveat"] for c in comparisons):
        print("\nCAVEAT: other processes competed for the CPUs during some timings (see caveat "
              "column); rerun on an idle machine for reportable numbers.")

    C.write_json(NAME, {"args": {k: v for k, v in vars(a).items() if k != "worker_json"},
                        "workers": [{k: v for k, v in w.items() if k != "rows"} for w in workers],
                        "rows": rows, "variant_rows": variant_rows,
                        "variant_workers": [{k: v for k, v in w.items() if k != "rows"} for w in variant_workers],
                        "peer": {str(t): v for t, v in peers.items()},
                        "peer_errors": {str(t): v for t, v in peer_errors.items()},
                        "comparisons": comparisons}, json_path)
    plot(a, rows, roof, peers, png_path)


def plot(a, rows, roof, peers, png_path):
    plt = C.pyplot()
    fig, axes = plt.subplots(1, len(a.scenes), figsize=(5.5 * len(a.scenes), 4.2), squeeze=False)
    width = 0.8 / len(a.threads_list)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for ax, scene in zip(axes[0], a.scenes):
        for k, t in enumerate(a.threads_list):
            xs = [i + (k - (len(a.threads_list) - 1) / 2) * width for i in range(len(a.variants))]
            ys = [next((r["mlups"] for r in rows if r["scene"] == scene and r["variant"] == v
                        and r["threads"] == t), math.nan) for v in a.variants]
            ax.bar(xs, ys, width, color=colors[k % len(colors)], label=f"{t} thread(s)")
            ax.axhline(roof[t], color=colors[k % len(colors)], ls="--", lw=1,
                       label=f"roofline {t} thr ({roof[t]:.0f})")
            if scene == "periodic" and peers.get(t):
                for v, m in (("bgk", "srt"), ("mrt", "mrt")):
                    if v in a.variants and m in peers[t]:
                        i = a.variants.index(v)
                        ax.plot(xs[i], peers[t][m]["mlups"], marker="D", color="k", ms=6,
                                ls="none", label="lbmpy" if (k == 0 and v == "bgk") else None)
        ax.set_xticks(range(len(a.variants)))
        ax.set_xticklabels(a.variants, rotation=15)
        ax.set_ylabel("MLUPS")
        ax.set_title(f"{scene} {a.n}^3")
        ax.grid(axis="y", alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("D3Q27 stream-collide throughput")
    C.save_figure(fig, NAME, png_path)


if __name__ == "__main__":
    main()

"""Steps per second of the same settled pile in YADE mode (BlockEngine +
NewtonIntegrator inside ``yade -n -jT -x``) and in the standalone core
(BlockSystem.step), with a break-down of the YADE step: body sync (state
read, force write), core compute (``_core.exchange_body_loads``: frame
conversion, impose states, contact forces) and the rest (NewtonIntegrator,
ForceResetter, PyRunner call, YADE's loop).

Piles: bench/dem_pile.settled_pile(n, 0.8) (cached in build/bench-cache),
n = 100, 1000, 10000 moving blocks in a box of 5 fixed wall blocks; jkn =
dem_pile.JKN, Cundall damping 0.3, gravity (0, 0, -9.81), dt = the pile's
time step (dem_pile). Per thread count T and size n, back to back:

1. standalone worker (/usr/bin/python3, OMP_NUM_THREADS=T): the settled
   BlockSystem; writes the scene (world corners of every block, fixed
   flags, velocities, angular velocities, dt) to a temp .npz; one warm-up
   step, then ``--repeat`` runs of K steps (median reported);
2. YADE worker (``yade -n -jT -x bench/yade_mode.py --yade-worker ...``,
   OMP_NUM_THREADS=T): every block as ``block(vertices=..., material=
   BlockMat(same parameters), fixed=...)``, vel/angVel copied, engines
   [ForceResetter(), BlockEngine(label='blocks'), NewtonIntegrator(gravity,
   damping=0.3)], O.dt = dt; warm-up O.run(1, True) (takes the bodies in),
   ``--repeat`` runs of O.run(K, True) (median reported); then one
   instrumented run of K steps: O.timingEnabled and time stamps around the
   phases of BlockEngine._run (methods wrapped on the instance and the
   engine module's view of _core replaced by a timing proxy; the engine's
   code is unchanged).

K = clip(timed x 1000 / n, 20, 2000) (default timed 200: 2000, 200, 20 steps).
YADE's state.vel is a half-step (leapfrog) velocity and the core's an
at-step one; copying them as they are changes nothing measurable in a
settled pile (the final centroid difference is reported).

usage: bench/yade_mode.py [--quick] [--sizes 100 1000 10000] [--thread-counts 1 2]
"""
import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

# Under ``yade -x`` the script runs with yade's globals (__file__ is /usr/bin/yade).
_ME = globals().get("__file__", "")
if not _ME.endswith("yade_mode.py"):
    _ME = sys.argv[0]
HERE = Path(_ME).resolve().parent
sys.path.insert(0, str(HERE))
import common  # noqa: E402

IN_YADE = "yade" in sys.modules
NAME = "yade_mode"


def steps_for(n, timed):
    return int(min(2000, max(20, round(timed * 1000 / max(n, 1)))))


def median_run(runs):
    order = sorted(range(len(runs)), key=lambda i: runs[i]["steps_per_s"])
    return runs[order[len(order) // 2]]


# --------------------------------------------------------------------------- standalone worker

def standalone_worker(args):
    import dem_pile
    threads = int(os.environ.get("OMP_NUM_THREADS", "0"))
    system, info = dem_pile.settled_pile(args.n, 0.8)
    nb = len(system)
    fixed = np.array([system.is_fixed(i) for i in range(nb)])
    corners = [np.asarray(system.world_vertices(i)) for i in range(nb)]
    moving = np.flatnonzero(~fixed)
    np.savez(args.scene, vertices=np.concatenate(corners), offsets=np.cumsum([0] + [len(c) for c in corners]),
             fixed=fixed, velocities=system.velocities, angular_velocities=system.angular_velocities,
             positions=system.positions, dt=system.time_step, gravity=np.array(dem_pile.MAT["gravity"]),
             damping=0.3, material=json.dumps(dem_pile.material_args(dem_pile.JKN)))
    t0 = time.perf_counter()
    system.step(1)  # first step after set-up builds the pair list
    warm = time.perf_counter() - t0
    runs = []
    for r in range(args.repeat):
        with common.LoadMonitor(threads) as load:
            t0 = time.perf_counter()
            system.step(args.steps)
            wall = time.perf_counter() - t0
        runs.append({"wall_s": wall, "steps_per_s": args.steps / wall, "load": load.result(),
                     "caveat": common.load_caveat(load.result())})
        if r == 0:  # state after 1 + K steps, for the comparison with YADE's
            after = system.positions[moving].copy()
            contacts = system.contact_count
    # contact forces alone (no integration) on the final state: the core's share of a standalone step
    reps = max(3, args.steps // 4)
    t0 = time.perf_counter()
    for _ in range(reps):
        system.compute_contact_forces(system.time_step)
    forces_s = (time.perf_counter() - t0) / reps
    best = median_run(runs)
    result = {"threads": threads, "blocks": args.n, "bodies": nb, "dt": system.time_step, "steps": args.steps,
              "repeat": args.repeat, "warmup_s": warm, "runs": runs, "steps_per_s": best["steps_per_s"],
              "step_ms": 1e3 / best["steps_per_s"], "caveat": best["caveat"], "contacts": contacts,
              "contact_forces_ms": 1e3 * forces_s, "settled_by": info["settled_by"],
              "kokkos": dict(common.core().kokkos_info()), "core_module": common.core_module_info()}
    np.save(args.scene.replace(".npz", "_standalone_after.npy"), after)
    common.write_worker_json(args.worker_json, result)


# --------------------------------------------------------------------------- YADE worker

class _Clock:
    """Accumulated seconds per phase of BlockEngine runs."""

    def __init__(self):
        self.t = {}
        self.loaded_rows = 0
        self.runs = 0

    def add(self, key, seconds):
        self.t[key] = self.t.get(key, 0.0) + seconds


def _instrument(engine, clock):
    """Time stamps around the phases of engine._run without changing its code:
    wrapped instance methods, a proxy for the engine module's _core and a
    wrapped rockscour.yade_engine.dispatch (the PyRunner command looks it up
    at every run)."""
    import types

    import rockscour.block_engine as be
    import rockscour.yade_engine as ye

    perf = time.perf_counter
    stamps = {}

    def timed_method(name):
        inner = getattr(engine, name)

        def wrapper(*a, **kw):
            t0 = perf()
            try:
                return inner(*a, **kw)
            finally:
                clock.add(name, perf() - t0)
        setattr(engine, name, wrapper)

    for name in ("_syncBodies", "_syncMaterials", "_syncTimeStep"):
        timed_method(name)

    run = engine._run

    def timed_run():
        stamps["run0"] = perf()
        run()
        t1 = perf()
        clock.add("_run", t1 - stamps["run0"])
        clock.add("write", t1 - stamps["exchange1"])
        clock.add("before_exchange", stamps["exchange0"] - stamps["run0"])
        clock.runs += 1
    engine._run = timed_run

    real_core = be._core
    exchange = real_core.exchange_body_loads

    def timed_exchange(*a, **kw):
        stamps["exchange0"] = perf()
        out = exchange(*a, **kw)
        stamps["exchange1"] = perf()
        clock.add("exchange", stamps["exchange1"] - stamps["exchange0"])
        clock.loaded_rows += len(out[0])
        return out

    proxy = types.SimpleNamespace(**{k: getattr(real_core, k) for k in dir(real_core) if not k.startswith("__")})
    proxy.exchange_body_loads = timed_exchange
    be._core = proxy

    dispatch = ye.dispatch

    def timed_dispatch(key):
        t0 = perf()
        try:
            return dispatch(key)
        finally:
            clock.add("dispatch", perf() - t0)
    ye.dispatch = timed_dispatch

    def undo():
        be._core = real_core
        ye.dispatch = dispatch
        for name in ("_syncBodies", "_syncMaterials", "_syncTimeStep", "_run"):
            del engine.__dict__[name]
    return undo


def yade_worker(args):
    sys.path.insert(0, str(common.REPO / "plugin"))
    from yade.minieigenHP import Vector3
    from yade.wrapper import ForceResetter, NewtonIntegrator, Omega

    from rockscour import _core
    from rockscour.block_engine import BlockEngine
    from rockscour.validation.yade_cases import _camel
    from rockscour.yade_blocks import BlockMat, block

    O = Omega()
    threads = int(args.yade_threads)
    d = np.load(args.scene)
    material = json.loads(str(d["material"]))
    off, fixed = d["offsets"], d["fixed"]
    t0 = time.perf_counter()
    mat = BlockMat(label="rock", **_camel(material))
    O.materials.append(mat)
    bodies = [block(vertices=d["vertices"][off[i]:off[i + 1]], material=mat, fixed=bool(fixed[i]))
              for i in range(len(fixed))]
    ids = O.bodies.append(bodies)
    moving = [ids[i] for i in np.flatnonzero(~fixed)]
    for i in np.flatnonzero(~fixed):
        s = O.bodies[ids[i]].state
        s.vel, s.angVel = Vector3(*d["velocities"][i]), Vector3(*d["angular_velocities"][i])
    build_s = time.perf_counter() - t0
    engine = BlockEngine(label="blocks")
    newton = NewtonIntegrator(gravity=tuple(d["gravity"]), damping=float(d["damping"]), label="newton")
    resetter = ForceResetter()
    O.engines = [resetter, engine, newton]
    dt = float(d["dt"])
    critical = engine.criticalDt()
    O.dt = min(dt, critical)
    t0 = time.perf_counter()
    O.run(1, True)  # takes the bodies in, builds the pair list
    warm = time.perf_counter() - t0

    runs = []
    for r in range(args.repeat):
        with common.LoadMonitor(threads) as load:
            t0 = time.perf_counter()
            O.run(args.steps, True)
            wall = time.perf_counter() - t0
        runs.append({"wall_s": wall, "steps_per_s": args.steps / wall, "load": load.result(),
                     "caveat": common.load_caveat(load.result())})
        if r == 0:
            after = np.array([O.bodies[i].state.pos.__getinitargs__() for i in moving])
            contacts = engine.contactCount

    # instrumented run
    clock = _Clock()
    undo = _instrument(engine, clock)
    engines = O.engines
    O.timingEnabled = True
    for e in engines:
        e.execTime, e.execCount = 0, 0
    with common.LoadMonitor(threads) as load:
        t0 = time.perf_counter()
        O.run(args.steps, True)
        wall = time.perf_counter() - t0
    O.timingEnabled = False
    undo()
    k = args.steps
    per = {key: 1e3 * v / k for key, v in clock.t.items()}           # ms per step
    exec_ms = {e.label or type(e).__name__: 1e-6 * e.execTime / max(1, e.execCount) for e in engines}
    counts = {e.label or type(e).__name__: e.execCount for e in engines}
    step_ms = 1e3 * wall / k
    syncs = per["_syncBodies"] + per.get("_syncMaterials", 0.0) + per.get("_syncTimeStep", 0.0)
    read = per["before_exchange"] - syncs
    phases = {  # ms per step; they add up to step_ms
        "read": read,                                   # the state list comprehension (+ O.time)
        "sync_bodies": syncs,                           # _syncBodies/_syncMaterials/_syncTimeStep: set/flag checks
        "exchange": per["exchange"],                    # _core.exchange_body_loads
        "write": per["write"],                          # O.forces.addF/addT loop
        "dispatch": per["dispatch"] - per["_run"],      # use_kokkos_in_this_thread + _checkPlace
        "pyrunner": exec_ms["blocks"] - per["dispatch"],  # PyRunner: GIL, exec of the command string
        "newton": exec_ms["newton"],
        "force_resetter": exec_ms["ForceResetter"],
    }
    phases["yade_loop"] = step_ms - sum(phases.values())  # O.run's loop, scene bookkeeping, timing itself
    nb = len(engine.blockIds)
    best = median_run(runs)
    result = {
        "threads": threads, "omp_num_threads": os.environ.get("OMP_NUM_THREADS"), "bodies": nb,
        "blocks": int((~fixed).sum()), "dt": O.dt, "dt_requested": dt, "critical_dt": critical,
        "steps": k, "repeat": args.repeat, "build_s": build_s, "warmup_s": warm, "runs": runs,
        "steps_per_s": best["steps_per_s"], "step_ms": 1e3 / best["steps_per_s"], "caveat": best["caveat"],
        "contacts": contacts,
        "instrumented": {"step_ms": step_ms, "steps_per_s": k / wall, "load": load.result(),
                         "caveat": common.load_caveat(load.result()), "phases_ms": phases,
                         "engine_exec_ms": exec_ms, "engine_exec_count": counts, "engine_runs": clock.runs,
                         "loaded_rows_per_run": clock.loaded_rows / max(1, clock.runs),
                         "raw_ms": per},
        "kokkos": dict(_core.kokkos_info()),
    }
    np.save(args.scene.replace(".npz", "_yade_after.npy"), after)
    with open(args.result, "w") as f:
        json.dump(result, f, default=common._json_default)
    print(f"    yade worker: {nb} bodies built in {build_s:.1f} s, warm-up {warm:.1f} s", flush=True)


# --------------------------------------------------------------------------- driver

def run_yade(scene, steps, repeat, threads, result, timeout):
    cmd = ["yade", "-n", f"-j{threads}", "-x", str(Path(__file__).resolve()), "--yade-worker",
           "--scene", scene, "--steps", str(steps), "--repeat", str(repeat), "--result", result,
           "--yade-threads", str(threads)]
    sys.stdout.flush()
    proc = subprocess.run(cmd, env=common.thread_env(threads), timeout=timeout, capture_output=True, text=True)
    if proc.returncode != 0 or not os.path.exists(result):
        raise RuntimeError(f"YADE worker failed (exit {proc.returncode}): {' '.join(cmd)}\n"
                           f"{proc.stdout[-4000:]}\n{proc.stderr[-4000:]}")
    for line in proc.stdout.splitlines():
        if line.startswith("    yade worker"):
            print(line, flush=True)
    with open(result) as f:
        return json.load(f)


def one_size(n, threads, args, tmp):
    steps = steps_for(n, args.timed)
    scene = os.path.join(tmp, f"scene_{n}_{threads}.npz")
    print(f"== {n} blocks, {threads} thread(s), {steps} timed steps x {args.repeat}", flush=True)
    sa = common.run_worker(__file__, ["--standalone", "--n", n, "--scene", scene, "--steps", steps,
                                      "--repeat", args.repeat], threads)
    print(f"    standalone: {sa['steps_per_s']:.1f} steps/s ({sa['contacts']} contacts)", flush=True)
    ya = run_yade(scene, steps, args.repeat, threads, os.path.join(tmp, f"yade_{n}_{threads}.json"),
                  args.yade_timeout)
    print(f"    YADE mode:  {ya['steps_per_s']:.1f} steps/s ({ya['contacts']} contacts)", flush=True)
    a = np.load(scene.replace(".npz", "_standalone_after.npy"))
    b = np.load(scene.replace(".npz", "_yade_after.npy"))
    ph = ya["instrumented"]["phases_ms"]
    step = ya["instrumented"]["step_ms"]
    nb = ya["bodies"]
    sync = ph["read"] + ph["sync_bodies"] + ph["write"]
    rest = step - sync - ph["exchange"]
    return {
        "blocks": n, "bodies": nb, "threads": threads, "steps": steps, "dt": sa["dt"],
        "standalone_steps_per_s": sa["steps_per_s"], "yade_steps_per_s": ya["steps_per_s"],
        "ratio": sa["steps_per_s"] / ya["steps_per_s"],
        "standalone_contacts": sa["contacts"], "yade_contacts": ya["contacts"],
        "max_centroid_diff_m": float(np.abs(a - b).max()),
        "standalone_step_ms": sa["step_ms"], "standalone_contact_forces_ms": sa["contact_forces_ms"],
        "yade_step_ms": ya["step_ms"], "instrumented_step_ms": step,
        "read_us_per_body": 1e3 * ph["read"] / nb, "sync_bodies_us_per_body": 1e3 * ph["sync_bodies"] / nb,
        "write_us_per_body": 1e3 * ph["write"] / nb,
        "sync_us_per_body": 1e3 * sync / nb,
        "sync_share": sync / step, "core_share": ph["exchange"] / step, "rest_share": rest / step,
        "newton_share": ph["newton"] / step,
        "python_overhead_share": (ph["dispatch"] + ph["pyrunner"]) / step,
        "phases_ms": ph,
        "caveat": "; ".join(x for x in (sa["caveat"] and f"standalone: {sa['caveat']}",
                                        ya["caveat"] and f"YADE: {ya['caveat']}") if x),
        "standalone": sa, "yade": ya,
    }


def print_rows(rows):
    columns = [("blocks", "blocks", "d"), ("threads", "thr", "d"),
               ("standalone_steps_per_s", "standalone/s", ".1f"), ("yade_steps_per_s", "YADE/s", ".1f"),
               ("ratio", "ratio", ".2f"),
               ("read_us_per_body", "read us/b", ".2f"), ("sync_bodies_us_per_body", "check us/b", ".2f"),
               ("write_us_per_body", "write us/b", ".2f"),
               (lambda r: 100 * r["sync_share"], "sync %", ".1f"), (lambda r: 100 * r["core_share"], "core %", ".1f"),
               (lambda r: 100 * r["newton_share"], "Newton %", ".1f"),
               (lambda r: 100 * (r["rest_share"] - r["newton_share"]), "other %", ".1f"),
               (lambda r: "!" if r["caveat"] else "", "caveat", "")]
    common.print_table(rows, columns, title="YADE mode vs standalone core, settled piles (ratio = standalone/YADE)")
    columns = [("blocks", "blocks", "d"), ("threads", "thr", "d"), ("instrumented_step_ms", "step ms", ".3f")] + [
        (lambda r, k=k: r["phases_ms"][k], k, ".3f")
        for k in ("read", "sync_bodies", "exchange", "write", "dispatch", "pyrunner", "newton", "force_resetter",
                  "yade_loop")] + [("standalone_step_ms", "standalone ms", ".3f"),
                                   ("standalone_contact_forces_ms", "sa forces ms", ".3f")]
    common.print_table(rows, columns, title="YADE step break-down [ms per step] (instrumented run)")


def main():
    p = common.add_common_args(argparse.ArgumentParser(description=__doc__), threads_default=False)
    p.add_argument("--sizes", type=int, nargs="+", default=[100, 1000, 10000])
    p.add_argument("--thread-counts", type=int, nargs="+", default=[1, 2])
    p.add_argument("--timed", type=int, default=200, help="K = clip(timed x 1000 / n, 20, 2000) timed steps")
    p.add_argument("--repeat", type=int, default=3, help="timed runs per side (median reported)")
    p.add_argument("--yade-timeout", type=float, default=900)
    # workers
    p.add_argument("--standalone", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("--yade-worker", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("--n", type=int, help=argparse.SUPPRESS)
    p.add_argument("--scene", help=argparse.SUPPRESS)
    p.add_argument("--steps", type=int, help=argparse.SUPPRESS)
    p.add_argument("--result", help=argparse.SUPPRESS)
    p.add_argument("--yade-threads", type=int, default=1, help=argparse.SUPPRESS)
    args = p.parse_args(sys.argv[1:])
    if args.yade_worker:
        return yade_worker(args)
    if args.standalone:
        return standalone_worker(args)
    if args.quick:
        args.sizes, args.thread_counts, args.timed, args.repeat = [100, 1000], [1], 20, 1
    json_path, _ = common.out_paths(NAME, args.out, args.quick)
    rows = []
    with tempfile.TemporaryDirectory(prefix="bench_yade_mode_") as tmp, \
            common.LoadMonitor(max(args.thread_counts), children=True) as load:
        for threads in args.thread_counts:
            for n in args.sizes:
                rows.append(one_size(n, threads, args, tmp))
    print_rows(rows)
    at1000 = [r for r in rows if r["blocks"] == 1000]
    target = {f"{r['threads']}_threads": {"ratio": r["ratio"], "within_1.5x": r["ratio"] <= 1.5} for r in at1000}
    for k, v in target.items():
        print(f"target at 1000 blocks, {k.replace('_', ' ')}: standalone/YADE = {v['ratio']:.2f} "
              f"({'met' if v['within_1.5x'] else 'NOT met'}: <= 1.5)")
    payload = {"inputs": {"sizes": args.sizes, "thread_counts": args.thread_counts, "timed": args.timed,
                          "repeat": args.repeat, "steps": {n: steps_for(n, args.timed) for n in args.sizes},
                          "damping": 0.3, "settle": 0.8, "yade": "yade -n -jT -x (Debian 2023.02a)"},
               "rows": rows, "target_1000": target, "load": load.result(),
               "caveat": common.load_caveat(load.result())}
    common.write_json(NAME, payload, json_path)


if __name__ == "__main__" or IN_YADE:
    main()

"""Steps per second of the same settled pile in YADE mode (BlockEngine +
NewtonIntegrator inside ``yade -n -jT -x``) and in the standalone core
(BlockSystem.step), with a break-down of the YADE step: body sync (state
read, force write), core compute (``_core.exchange_body_loads``: frame
conversion, impose states, contact forces) and the rest (NewtonIntegrator,
ForceResetter, PyRunner call, YADE's loop).

Piles: bench/dem_pile.settled_pile(n, 0.8) (cached in build/bench-cache),
n = 100, 1000, 10000 moving blocks in a box of 5 fixed wall blocks; jkn =
dem_pile.JKN, Cundall damping 0.3, gravity (0, 0, -9.81), dt = the pile's
time step (as dem_pile). Per thread count T and size n two worker processes
live side by side, with the same environment (OMP_NUM_THREADS=T,
OMP_PROC_BIND=spread, OMP_PLACES=cores):

* standalone (/usr/bin/python3): the settled BlockSystem; writes the scene
  (world corners of every block, fixed flags, velocities, angular
  velocities, dt) to a temp .npz, one warm-up step;
* YADE (``yade -n -jT -x bench/yade_mode.py --yade-worker ...``): every block
  as ``block(vertices=..., material=BlockMat(same parameters), fixed=...)``,
  vel/angVel copied, engines [ForceResetter(), BlockEngine(label='blocks'),
  NewtonIntegrator(gravity, damping=0.3)], O.dt = dt; warm-up O.run(1, True)
  (takes the bodies in, builds the pair list).

Then the driver makes them take turns (the idle one blocks on a pipe): window
w = K steps (``system.step(K)`` / ``O.run(K, True)``) on one side, then the
same window on the other (order alternated), w = 1..W. Both sides step the
same pile through the same step windows, back to back, so machine noise and
the pile's own drift (the cached piles are still relaxing: the 1000-block
pile loses half its contacts in 600 steps and its step gets ~30 % cheaper)
hit both alike. The first ``--windows`` windows are plain (steps/s: W x K /
their summed time; ratio = standalone/YADE, also per window); the last
``--instrumented`` windows time the phases of the YADE step: O.timingEnabled
(engines' execTime) and time stamps around the phases of BlockEngine._run
(methods wrapped on the instance, the engine module's view of _core replaced
by a timing proxy, rockscour.yade_engine.dispatch wrapped; the engine's code
is unchanged), beside the standalone's time for the same windows.

K x (plain + instrumented windows) per size (default): 100: 200 x (12 + 4);
1000: 20 x (15 + 5); 10000: 5 x (8 + 3). Short windows taken in turns pair
the two sides' noise on a busy machine; the ratio is that of the summed
times, its spread over the windows is printed too. A YADE window is timed
from before O.run(K, True) to the end of the K-th BlockEngine run: O.run's
wait polls every 40 ms, which would add up to 40 ms per window (its own
wall clock is kept as orun_wall_s). YADE's state.vel is a half-step (leapfrog) velocity and the
core's an at-step one; they are copied as they are, so the two runs drift
apart slowly (the centroid difference after window 1 is reported: 2 mm at
100 blocks, 0.1 mm at 1 000), which matters for timing only through the
contact count (reported for both).

usage: bench/yade_mode.py [--quick] [--sizes 100 1000 10000] [--thread-counts 1 2]
"""
import argparse
import json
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
MARK = "YADE-MODE-BENCH "
# (steps per window, plain windows, instrumented windows) by size; others: interpolated below
PLAN = {100: (200, 12, 4), 1000: (20, 15, 5), 10000: (5, 8, 3)}
QUICK_PLAN = {100: (100, 2, 1), 1000: (10, 2, 1)}


def plan_for(n, quick=False):
    table = QUICK_PLAN if quick else PLAN
    if n in table:
        return table[n]
    steps = int(min(2000, max(10, round(table[min(table)][0] * min(table) / n))))
    return steps, (2 if quick else 4), (1 if quick else 2)


def say(payload):
    print(MARK + json.dumps(payload, default=common._json_default), flush=True)


def commands():
    """Lines from the driver: 'go plain', 'go instrumented', 'end'."""
    for line in sys.stdin:
        line = line.strip()
        if line:
            yield line
            if line == "end":
                return


def window(threads, advance, steps):
    with common.LoadMonitor(threads) as load:
        t0 = time.perf_counter()
        advance(steps)
        wall = time.perf_counter() - t0
    return {"wall_s": wall, "steps_per_s": steps / wall, "load": load.result(),
            "caveat": common.load_caveat(load.result())}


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
             dt=system.time_step, gravity=np.array(dem_pile.MAT["gravity"]), damping=0.3,
             material=json.dumps(dem_pile.material_args(dem_pile.JKN)))
    t0 = time.perf_counter()
    system.step(1)  # first step after set-up builds the pair list
    contacts0 = system.contact_count
    say({"ready": True, "warmup_s": time.perf_counter() - t0, "bodies": nb, "settled_by": info["settled_by"]})
    done = 0
    for line in commands():
        if line == "end":
            break
        w = window(threads, system.step, args.steps)
        w.update(contacts=system.contact_count, kinetic_energy=system.kinetic_energy)
        if done == 0:
            np.save(args.scene.replace(".npz", "_standalone_after.npy"), system.positions[moving])
        done += 1
        say(w)
    # contact forces alone (no integration) on the final state: the core's share of a standalone step
    reps = max(3, min(50, args.steps))
    t0 = time.perf_counter()
    for _ in range(reps):
        system.compute_contact_forces(system.time_step)
    forces_s = (time.perf_counter() - t0) / reps
    say({"threads": threads, "blocks": args.n, "bodies": nb, "dt": system.time_step, "contacts_start": contacts0,
         "contact_forces_ms": 1e3 * forces_s, "kokkos": dict(common.core().kokkos_info()),
         "core_module": common.core_module_info()})


# --------------------------------------------------------------------------- YADE worker

class _Clock:
    """Accumulated seconds per phase of BlockEngine runs."""

    def __init__(self):
        self.reset()

    def reset(self):
        self.t, self.loaded_rows, self.runs = {}, 0, 0

    def add(self, key, seconds):
        self.t[key] = self.t.get(key, 0.0) + seconds


def _instrument(engine, clock):
    """Time stamps around the phases of engine._run without changing its code:
    wrapped instance methods, a proxy for the engine module's _core and a
    wrapped rockscour.yade_engine.dispatch (the PyRunner command looks it up
    at every run). Adds ~10 perf_counter calls per step."""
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

    exchange = be._core.exchange_body_loads

    def timed_exchange(*a, **kw):
        stamps["exchange0"] = perf()
        out = exchange(*a, **kw)
        stamps["exchange1"] = perf()
        clock.add("exchange", stamps["exchange1"] - stamps["exchange0"])
        clock.loaded_rows += len(out[0])
        return out

    proxy = types.SimpleNamespace(**{k: getattr(be._core, k) for k in dir(be._core) if not k.startswith("__")})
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


def _phases(clock, engines, steps, wall):
    """ms per step of each phase; they add up to the step (yade_loop: what is left)."""
    per = {key: 1e3 * v / steps for key, v in clock.t.items()}
    exec_ms = {e.label or type(e).__name__: 1e-6 * e.execTime / steps for e in engines}
    step_ms = 1e3 * wall / steps
    checks = per["_syncBodies"] + per.get("_syncMaterials", 0.0) + per.get("_syncTimeStep", 0.0)
    phases = {
        "read": per["before_exchange"] - checks,        # Python before the exchange (O.time); the state read itself is inside exchange
        "sync_bodies": checks,                          # _syncBodies/_syncMaterials/_syncTimeStep
        "exchange": per["exchange"],                    # _core.exchange_body_loads
        "write": per["write"],                          # the O.forces.addF/addT loop
        "dispatch": per["dispatch"] - per["_run"],      # use_kokkos_in_this_thread + _checkPlace
        "pyrunner": exec_ms["blocks"] - per["dispatch"],  # PyRunner: GIL, exec of its command string
        "newton": exec_ms["newton"],
        "force_resetter": exec_ms["ForceResetter"],
    }
    phases["yade_loop"] = step_ms - sum(phases.values())  # O.run's loop, scene bookkeeping, timing itself
    return step_ms, phases, exec_ms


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
    ids = O.bodies.append([block(vertices=d["vertices"][off[i]:off[i + 1]], material=mat, fixed=bool(fixed[i]))
                           for i in range(len(fixed))])
    moving = [ids[i] for i in np.flatnonzero(~fixed)]
    for i in np.flatnonzero(~fixed):
        s = O.bodies[ids[i]].state
        s.vel, s.angVel = Vector3(*d["velocities"][i]), Vector3(*d["angular_velocities"][i])
    build_s = time.perf_counter() - t0
    engine = BlockEngine(label="blocks")
    O.engines = [ForceResetter(), engine,
                 NewtonIntegrator(gravity=tuple(d["gravity"]), damping=float(d["damping"]), label="newton")]
    dt = float(d["dt"])
    critical = engine.criticalDt()
    O.dt = min(dt, critical)
    t0 = time.perf_counter()
    O.run(1, True)  # takes the bodies in, builds the pair list
    say({"ready": True, "build_s": build_s, "warmup_s": time.perf_counter() - t0, "bodies": len(engine.blockIds),
         "contacts": engine.contactCount})

    # O.run(K, True) waits for the run in 40 ms sleeps, so its wall clock ends up to 40 ms after the
    # last step: a window is timed from before O.run to the end of the last BlockEngine run
    # (one perf_counter call per step; NewtonIntegrator of the last step is left out)
    run, last = engine._run, [0.0]

    def stamped_run():
        run()
        last[0] = time.perf_counter()
    engine._run = stamped_run

    def advance(k):
        t0 = time.perf_counter()
        O.run(k, True)
        orun[0] = time.perf_counter() - t0
        return t0

    orun = [0.0]
    clock, instrumented, done = _Clock(), False, 0
    for line in commands():
        if line == "end":
            break
        if line == "go instrumented" and not instrumented:
            _instrument(engine, clock)
            O.timingEnabled = instrumented = True
        if instrumented:
            clock.reset()
            for e in O.engines:
                e.execTime, e.execCount = 0, 0
        with common.LoadMonitor(threads) as load:
            t0 = advance(args.steps)
        wall = last[0] - t0
        w = {"wall_s": wall, "steps_per_s": args.steps / wall, "orun_wall_s": orun[0],
             "orun_steps_per_s": args.steps / orun[0], "load": load.result(),
             "caveat": common.load_caveat(load.result()), "contacts": engine.contactCount}
        if instrumented:
            step_ms, phases, exec_ms = _phases(clock, O.engines, args.steps, w["wall_s"])
            w.update(instrumented=True, step_ms=step_ms, phases_ms=phases, engine_exec_ms=exec_ms,
                     raw_ms={k: 1e3 * v / args.steps for k, v in clock.t.items()},
                     engine_runs=clock.runs, loaded_rows_per_run=clock.loaded_rows / max(1, clock.runs))
        if done == 0:
            np.save(args.scene.replace(".npz", "_yade_after.npy"),
                    np.array([O.bodies[i].state.pos.__getinitargs__() for i in moving]))
        done += 1
        say(w)
    # frame conversion and Python crossing of exchange_body_loads: it against compute_contact_forces
    # alone, on the same system and state, alternated, fastest of 10 each (called here, in the main thread)
    system = engine.system
    frames = engine._frames  # exchange reads pos, ori, vel, angVel from YADE's State objects itself
    t_ex, t_cf = [], []
    for _ in range(10):
        t0 = time.perf_counter()
        _core.exchange_body_loads(system, frames, O.dt, O.iter)
        t1 = time.perf_counter()
        system.compute_contact_forces(O.dt)
        t_ex.append(t1 - t0)
        t_cf.append(time.perf_counter() - t1)
    # the engine's Python phases called directly (main thread, no O.run), fastest of 10 each
    rows, forces, torques = _core.exchange_body_loads(system, frames, O.dt, O.iter)
    ids, addF, addT = engine._ids, O.forces.addF, O.forces.addT

    def write():
        for row, f, t in zip(rows, forces, torques):
            addF(ids[row], f)
            addT(ids[row], t)

    def fastest(f):
        out = []
        for _ in range(10):
            t0 = time.perf_counter()
            f()
            out.append(time.perf_counter() - t0)
        return 1e3 * min(out)
    # the state read is inside exchange_body_loads: read + frame conversion = exchange - contact forces
    direct = {"read_ms": 1e3 * (min(t_ex) - min(t_cf)), "sync_bodies_ms": fastest(engine._syncBodies), "write_ms": fastest(write),
              "loaded_rows": len(rows)}
    say({"threads": threads, "omp_num_threads": os.environ.get("OMP_NUM_THREADS"), "bodies": len(engine.blockIds),
         "exchange_direct_ms": 1e3 * min(t_ex), "contact_forces_direct_ms": 1e3 * min(t_cf), "direct": direct,
         "blocks": len(moving), "dt": O.dt, "dt_requested": dt, "critical_dt": critical,
         "kokkos": dict(_core.kokkos_info())})


# --------------------------------------------------------------------------- driver

class Worker:
    """A worker process that answers the driver's lines with MARK lines on stdout."""

    def __init__(self, cmd, threads, label, extra_env=()):
        self.label, self.cmd = label, cmd
        env = common.thread_env(threads)
        for item in extra_env:  # KEY=VALUE; KEY= removes KEY
            key, _, value = item.partition("=")
            if value:
                env[key] = value
            else:
                env.pop(key, None)
        sys.stdout.flush()
        self.proc = subprocess.Popen(cmd, env=env, stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, text=True, bufsize=1)
        self.noise = []

    def reply(self):
        for line in self.proc.stdout:
            if line.startswith(MARK):
                return json.loads(line[len(MARK):])
            self.noise.append(line)
        self.proc.wait()
        raise RuntimeError(f"{self.label} worker ended (exit {self.proc.returncode}) without answering: "
                           f"{' '.join(map(str, self.cmd))}\n{''.join(self.noise[-40:])}")

    def ask(self, line):
        self.proc.stdin.write(line + "\n")
        self.proc.stdin.flush()
        return self.reply()

    def close(self, timeout=120):
        final = self.ask("end")
        self.proc.stdin.close()
        self.proc.wait(timeout=timeout)
        return final

    def kill(self):
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()


def one_size(n, threads, args, tmp):
    steps, plain, instr = plan_for(n, args.quick)
    if args.windows:
        plain = args.windows
    if args.instrumented is not None:
        instr = args.instrumented
    scene = os.path.join(tmp, f"scene_{n}_{threads}.npz")
    print(f"== {n} blocks, {threads} thread(s): windows of {steps} steps, {plain} plain + {instr} instrumented "
          f"per side, taking turns", flush=True)
    workers = []
    try:
        sa = Worker([common.PYTHON, str(Path(__file__).resolve()), "--standalone", "--n", str(n), "--scene", scene,
                     "--steps", str(steps)], threads, "standalone", args.env)
        workers.append(sa)
        sa_ready = sa.reply()
        ya = Worker(["yade", "-n", f"-j{threads}", "-x", str(Path(__file__).resolve()), "--yade-worker",
                     "--scene", scene, "--steps", str(steps), "--yade-threads", str(threads)],
                    threads, "YADE", args.env)
        workers.append(ya)
        ya_ready = ya.reply()
        print(f"    YADE: {ya_ready['bodies']} bodies built in {ya_ready['build_s']:.1f} s, first step "
              f"{ya_ready['warmup_s']:.1f} s", flush=True)
        sw, yw = [], []
        for w in range(plain + instr):
            go = "go plain" if w < plain else "go instrumented"
            if w % 2 == 0:
                sw.append(sa.ask(go))
                yw.append(ya.ask(go))
            else:
                yw.append(ya.ask(go))
                sw.append(sa.ask(go))
            print(f"    window {w + 1} ({go[3:]}): standalone {sw[-1]['steps_per_s']:.1f}, YADE "
                  f"{yw[-1]['steps_per_s']:.1f} steps/s", flush=True)
        sa_final, ya_final = sa.close(), ya.close()
    finally:
        for wk in workers:
            wk.kill()
    a = np.load(scene.replace(".npz", "_standalone_after.npy"))
    b = np.load(scene.replace(".npz", "_yade_after.npy"))
    nb = ya_ready["bodies"]
    s_wall = sum(x["wall_s"] for x in sw[:plain])
    y_wall = sum(x["wall_s"] for x in yw[:plain])
    s_instr_ms = 1e3 * sum(x["wall_s"] for x in sw[plain:]) / (steps * instr)
    y_instr = yw[plain:]
    step = 1e3 * sum(x["wall_s"] for x in y_instr) / (steps * instr)
    ph = {k: sum(x["phases_ms"][k] for x in y_instr) / instr for k in y_instr[0]["phases_ms"]}
    # the state read and frame conversion run inside exchange_body_loads: their share of it, measured
    # directly (exchange minus compute_contact_forces on the same state), counts as sync, not core
    in_exchange = max(0.0, 1 - ya_final["contact_forces_direct_ms"] / ya_final["exchange_direct_ms"]) * ph["exchange"]
    ph["read"] += in_exchange
    ph["exchange"] -= in_exchange
    sync = ph["read"] + ph["sync_bodies"] + ph["write"]
    rest = step - sync - ph["exchange"]
    caveats = sorted({f"{side}: {x['caveat']}" for side, ws in (("standalone", sw), ("YADE", yw))
                      for x in ws if x["caveat"]})
    ratios = [x["steps_per_s"] / y["steps_per_s"] for x, y in zip(sw, yw)]
    return {
        "blocks": n, "bodies": nb, "threads": threads, "steps_per_window": steps, "plain_windows": plain,
        "instrumented_windows": instr, "dt": sa_final["dt"],
        "standalone_steps_per_s": steps * plain / s_wall, "yade_steps_per_s": steps * plain / y_wall,
        "ratio": (steps * plain / s_wall) / (steps * plain / y_wall),
        "yade_orun_steps_per_s": steps * plain / sum(x["orun_wall_s"] for x in yw[:plain]),
        "ratio_per_window": ratios[:plain], "ratio_median": float(np.median(ratios[:plain])),
        "instrumented_window_ratio": step / s_instr_ms,
        "contacts_after_warmup": [sa_final["contacts_start"], ya_ready["contacts"]],
        "standalone_contacts": [x["contacts"] for x in sw], "yade_contacts": [x["contacts"] for x in yw],
        "max_centroid_diff_after_window_1_m": float(np.abs(a - b).max()),
        "standalone_step_ms": 1e3 * s_wall / (steps * plain), "yade_step_ms": 1e3 * y_wall / (steps * plain),
        "standalone_instrumented_windows_step_ms": s_instr_ms, "instrumented_step_ms": step,
        "standalone_contact_forces_ms": sa_final["contact_forces_ms"],
        "read_us_per_body": 1e3 * ph["read"] / nb, "sync_bodies_us_per_body": 1e3 * ph["sync_bodies"] / nb,
        "write_us_per_body": 1e3 * ph["write"] / nb, "sync_us_per_body": 1e3 * sync / nb,
        "sync_share": sync / step, "core_share": ph["exchange"] / step, "rest_share": rest / step,
        "newton_share": ph["newton"] / step,
        "python_call_share": (ph["dispatch"] + ph["pyrunner"]) / step,
        "exchange_over_standalone_step": ph["exchange"] / s_instr_ms,
        "exchange_direct_ms": ya_final["exchange_direct_ms"],
        "contact_forces_direct_ms": ya_final["contact_forces_direct_ms"],
        "conversion_share_of_exchange": 1 - ya_final["contact_forces_direct_ms"] / ya_final["exchange_direct_ms"],
        "direct_us_per_body": {k[:-3]: 1e3 * v / nb for k, v in ya_final["direct"].items() if k.endswith("_ms")},
        "conversion_us_per_body": 1e3 * (ya_final["exchange_direct_ms"] - ya_final["contact_forces_direct_ms"]) / nb,
        "phases_ms": ph, "loaded_rows_per_run": y_instr[0]["loaded_rows_per_run"],
        "caveat": "; ".join(caveats),
        "standalone": {"ready": sa_ready, "windows": sw, "final": sa_final},
        "yade": {"ready": ya_ready, "windows": yw, "final": ya_final},
    }


def print_rows(rows):
    columns = [("blocks", "blocks", "d"), ("threads", "thr", "d"),
               ("standalone_steps_per_s", "standalone/s", ".1f"), ("yade_steps_per_s", "YADE/s", ".1f"),
               ("ratio", "ratio", ".2f"),
               (lambda r: f"{min(r['ratio_per_window']):.2f}-{max(r['ratio_per_window']):.2f}", "windows", ""),
               ("read_us_per_body", "read us/b", ".2f"), ("sync_bodies_us_per_body", "check us/b", ".2f"),
               ("write_us_per_body", "write us/b", ".2f"),
               (lambda r: 100 * r["sync_share"], "sync %", ".1f"), (lambda r: 100 * r["core_share"], "core %", ".1f"),
               (lambda r: 100 * r["newton_share"], "Newton %", ".1f"),
               (lambda r: 100 * (r["rest_share"] - r["newton_share"]), "other %", ".1f"),
               (lambda r: "!" if r["caveat"] else "", "caveat", "")]
    common.print_table(rows, columns, title="YADE mode vs standalone core, settled piles (ratio = standalone/YADE "
                       "steps/s over the plain windows; windows: its range per window)")
    columns = [("blocks", "blocks", "d"), ("threads", "thr", "d"), ("instrumented_step_ms", "step ms", ".3f")] + [
        (lambda r, k=k: r["phases_ms"][k], k, ".3f")
        for k in ("read", "sync_bodies", "exchange", "write", "dispatch", "pyrunner", "newton", "force_resetter",
                  "yade_loop")] + [("standalone_instrumented_windows_step_ms", "standalone ms", ".3f"),
                                   ("conversion_us_per_body", "conv us/b", ".2f")]
    common.print_table(rows, columns, title="YADE step break-down [ms per step] (instrumented windows; standalone: "
                       "the same windows; conv: exchange_body_loads minus compute_contact_forces per body, "
                       "both called directly at the end, fastest of 10)")
    columns = [("blocks", "blocks", "d"), ("threads", "thr", "d")] + [
        (lambda r, k=k: r["direct_us_per_body"][k], f"{k} us/b", ".3f") for k in ("read", "sync_bodies", "write")] + [
        ("conversion_us_per_body", "conversion us/b", ".3f")]
    common.print_table(rows, columns, title="the same phases called directly (main thread, no O.run, fastest of 10): "
                       "cost per body without the run's noise")


def main():
    p = common.add_common_args(argparse.ArgumentParser(description=__doc__), threads_default=False)
    p.add_argument("--sizes", type=int, nargs="+", default=[100, 1000, 10000])
    p.add_argument("--thread-counts", type=int, nargs="+", default=[1, 2])
    p.add_argument("--windows", type=int, default=None, help="plain windows per side (default by size)")
    p.add_argument("--instrumented", type=int, default=None, help="instrumented windows (default by size)")
    p.add_argument("--env", nargs="*", default=[], metavar="KEY=VALUE",
                   help="extra environment of both workers (KEY= removes KEY, e.g. OMP_PROC_BIND=)")
    # workers
    p.add_argument("--standalone", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("--yade-worker", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("--n", type=int, help=argparse.SUPPRESS)
    p.add_argument("--scene", help=argparse.SUPPRESS)
    p.add_argument("--steps", type=int, help=argparse.SUPPRESS)
    p.add_argument("--yade-threads", type=int, default=1, help=argparse.SUPPRESS)
    args = p.parse_args(sys.argv[1:])
    if args.yade_worker:
        return yade_worker(args)
    if args.standalone:
        return standalone_worker(args)
    if args.quick:
        args.sizes, args.thread_counts = [100, 1000], [1]
    if args.instrumented is not None and args.instrumented < 1:
        p.error("--instrumented must be >= 1")
    json_path, _ = common.out_paths(NAME, args.out, args.quick)
    rows = []
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="bench_yade_mode_") as tmp, \
            common.LoadMonitor(max(args.thread_counts), children=True) as load:
        for threads in args.thread_counts:
            for n in args.sizes:
                rows.append(one_size(n, threads, args, tmp))
    print_rows(rows)
    target = {f"{r['threads']}_threads": {"ratio": r["ratio"], "within_1.5x": r["ratio"] <= 1.5}
              for r in rows if r["blocks"] == 1000}
    for k, v in target.items():
        print(f"target at 1000 blocks, {k.replace('_', ' ')}: standalone/YADE = {v['ratio']:.2f} "
              f"({'met' if v['within_1.5x'] else 'NOT met'}: <= 1.5)")
    payload = {"inputs": {"sizes": args.sizes, "thread_counts": args.thread_counts,
                          "plan": {n: plan_for(n, args.quick) for n in args.sizes},
                          "windows": args.windows, "instrumented": args.instrumented,
                          "damping": 0.3, "settle": 0.8, "yade": "yade -n -jT -x (Debian 2023.02a)",
                          "env": dict(common.TIMING_ENV, OMP_NUM_THREADS="T"), "extra_env": args.env},
               "rows": rows, "target_1000": target, "wall_s": time.perf_counter() - t0, "load": load.result(),
               "caveat": common.load_caveat(load.result())}
    common.write_json(NAME, payload, json_path)


if __name__ == "__main__" or IN_YADE:
    main()

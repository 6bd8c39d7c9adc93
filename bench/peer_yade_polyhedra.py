"""Peer benchmark: YADE's own Polyhedra (Debian yade 2023.02a, CGAL) on the shared scenes.

Run (one thread, no GUI):

    yade -n -j1 -x bench/peer_yade_polyhedra.py [--cases pile,slide] [--out FILE] ...

yade passes the arguments after the script to it in sys.argv (checked on 2023.02a);
``PEER_YADE_ARGS`` (a string, split on whitespace) is read too, for launchers that
cannot pass arguments. ``--help`` lists the options.

Cases
-----
pile   bench/dem_scenes.pile(1000, seed=0): blocks fall into the open box (the box is
       five fixed Polyhedra boxes). Settling at YADE's cost is expensive, so it runs
       in two stages, both with the Volumetric law:
         settle: soft contacts (kn_settle, default kn/100) with the matching large
                 time step and Newton (Cundall) damping 0.3, until the pile is dense
                 (kinetic energy small) -- then the interactions' kn/ks are raised to
                 the benchmark stiffness in a few geometric steps, each relaxed;
         timed:  benchmark material (MATERIAL in dem_scenes, kn = 1e7 N/m face-face),
                 dt = 0.2 sqrt(m/kn), damping 0.3; N steps timed.
       The settled state is saved (O.save) to --state (default
       bench/results/peer_yade_pile_settled.yade.gz) and reused by later runs
       (``--resettle`` forces a new settle); block vertices/positions/orientations
       are also written as .npz next to it so that our code can start from the same
       pile.
slide  dem_scenes.sliding_block(): a 0.1 m cube resting face-down on a large fixed
       Polyhedra slab. The slab is horizontal and *gravity is rotated* by 30 deg
       (g = 9.81 (sin 30, 0, -cos 30)); the cube starts at its static overlap
       (mg cos(theta)/kn), at rest; friction angle 20 deg (tan phi used for both
       bodies' PolyhedraMat; Ip2 takes the min). Distance along x after 1 s against
       x = 1/2 g (sin th - tan phi cos th) t^2, at the stiffnesses listed in
       sliding_block()["stiffnesses"], dt = dt_factor*sqrt(m/kn), no damping.
       Observed: the error is positive and ~ 1/sqrt(ks) (0.67 / 0.21 / 0.066 % at
       kn = 1e6 / 1e7 / 1e8 N/m with ks = kn/2; at kn = 1e7: 0.41 % with ks = kn/8,
       0.11 % with ks = 2 kn) and independent of dt: the shear spring starts at zero,
       so for ~sqrt(m/ks) the friction is below its Coulomb cap and the cube gains
       ~ tan(phi) g cos(theta) sqrt(m/ks) of extra speed, kept for the whole second.

Timing: wall clock (perf_counter) around O.run(N, True), one thread (-j1), after 3
warm-up steps; "contacts" = interactions with overlap volume > 0 (every real
Polyhedra interaction had V > 0 here: the law drops pairs whose AABBs separate and
Ig2 fails for non-intersecting ones), counted before and after the timed steps and
averaged. us/contact/step = wall / steps / contacts (includes collider, integrator).
"""
import argparse
import json
import math
import os
import platform
import socket
import sys
import time

import numpy as np

# under ``yade -x`` the script is exec'ed with yade's globals: __file__ is /usr/bin/yade,
# sys.argv[0] is the script
_me = globals().get("__file__", "")
if not _me.endswith("peer_yade_polyhedra.py"):
    _me = sys.argv[0]
HERE = os.path.dirname(os.path.abspath(_me))
sys.path.insert(0, HERE)
import dem_scenes  # noqa: E402

import yade  # noqa: E402
from yade import O, utils  # noqa: E402
from yade.wrapper import (Bo1_Polyhedra_Aabb, ForceResetter, Ig2_Polyhedra_Polyhedra_PolyhedraGeom,  # noqa: E402
                          InsertionSortCollider, InteractionLoop, Ip2_PolyhedraMat_PolyhedraMat_PolyhedraPhys,
                          Law2_PolyhedraGeom_PolyhedraPhys_Volumetric, NewtonIntegrator, PolyhedraMat)
Vector3 = globals().get("Vector3") or yade.Vector3  # yade puts minieigen types in the globals

RESULTS = os.path.join(HERE, "results")

# Polyhedra_support.cpp warns "Unhandled switch case:0, function do_intersect" for
# (near-)degenerate CGAL intersections -- in the pile ~400 times per step, and writing
# them costs time: silenced (errors still print) unless PEER_YADE_WARN=1
if os.environ.get("PEER_YADE_WARN") != "1":
    from yade import log as _ylog
    _ylog.setLevel("Polyhedra_support.cpp", _ylog.ERROR)


def parse():
    ap = argparse.ArgumentParser(prog="peer_yade_polyhedra.py")
    ap.add_argument("--cases", default="pile,slide")
    ap.add_argument("--out", default=os.environ.get("PEER_YADE_OUT", os.path.join(RESULTS, "peer_yade_polyhedra.json")))
    ap.add_argument("--n", type=int, default=1000, help="pile: number of blocks")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--state", default=os.path.join(RESULTS, "peer_yade_pile_settled.yade.gz"))
    ap.add_argument("--resettle", action="store_true")
    ap.add_argument("--from-npz", default=None,
                    help="pile: build the settled pile from this .npz (save_pile_npz's layout: global "
                         "vertices, velocities, walls) instead of --state, so both codes start from one file")
    ap.add_argument("--settle-soft", type=float, default=100.0, help="kn / kn_settle")
    ap.add_argument("--settle-max-steps", type=int, default=4000)
    ap.add_argument("--settle-max-s", type=float, default=1500.0, help="wall-time cap of the settle")
    ap.add_argument("--ramp-steps", type=int, default=150, help="relaxation steps per stiffness stage")
    ap.add_argument("--timed-steps", type=int, default=30)
    ap.add_argument("--slide-dt-factors", default="0.2,0.05", help="dt = f*sqrt(m/kn)")
    ap.add_argument("--slide-stiffnesses", default="", help="override, comma list of kn [N/m]")
    ap.add_argument("--slide-ks-over-kn", type=float, default=None, help="override ks/kn of the slide")
    argv = sys.argv[1:] + os.environ.get("PEER_YADE_ARGS", "").split()
    return ap.parse_args(argv)


def log(*a):
    print("[peer_yade]", *a, flush=True)


def vec(p):
    return Vector3(float(p[0]), float(p[1]), float(p[2]))


def make_mat(kn, ks_over_kn, friction_rad, density, label):
    ym = dem_scenes.yade_material(kn, ks_over_kn)
    m = PolyhedraMat(young=ym["young"], poisson=ym["poisson"], density=density,
                     frictionAngle=friction_rad, label=label)
    return O.materials.append(m)


def engines(dt, damping, gravity, verlet):
    O.engines = [
        ForceResetter(),
        InsertionSortCollider([Bo1_Polyhedra_Aabb()], verletDist=verlet),
        InteractionLoop([Ig2_Polyhedra_Polyhedra_PolyhedraGeom()],
                        [Ip2_PolyhedraMat_PolyhedraMat_PolyhedraPhys()],
                        [Law2_PolyhedraGeom_PolyhedraPhys_Volumetric()]),
        NewtonIntegrator(damping=damping, gravity=vec(gravity), label="newton"),
    ]
    O.dt = dt


def contact_counts():
    """(real interactions = pairs the Ig2 treats every step, touching = overlap volume > 0,
    touching block-block only)."""
    real = touch = bb = 0
    for i in O.interactions:
        if not i.isReal:
            continue
        real += 1
        if i.geom.penetrationVolume > 0:
            touch += 1
            if not (O.bodies[i.id1].state.blockedDOFs or O.bodies[i.id2].state.blockedDOFs):
                bb += 1
    return real, touch, bb


def kinetic_energy(ids):
    e = 0.0
    for k in ids:
        s = O.bodies[k].state
        e += 0.5 * s.mass * s.vel.squaredNorm()
    return e


def set_stiffness(mat_ids, kn, ks_over_kn):
    ym = dem_scenes.yade_material(kn, ks_over_kn)
    for m in mat_ids:
        O.materials[m].young = ym["young"]
        O.materials[m].poisson = ym["poisson"]
    # Ip2 only builds phys for new interactions: update the existing ones
    for i in O.interactions:
        if i.isReal and i.phys is not None:
            i.phys.kn = 0.5 * ym["young"]
            i.phys.ks = 0.5 * ym["young"] * ym["poisson"]


def timed_run(nsteps):
    c0 = time.process_time()
    t0 = time.perf_counter()
    O.run(nsteps, True)
    return time.perf_counter() - t0, time.process_time() - c0


# --------------------------------------------------------------------------- pile

def build_pile(args):
    O.reset()
    mat = dem_scenes.MATERIAL
    scene = dem_scenes.pile(args.n, seed=args.seed)
    mid = make_mat(mat["kn"], mat["ks_over_kn"], math.radians(mat["friction_deg"]), mat["density"], "rock")
    wall_ids = []
    for lo, hi in scene["container"]["walls"]:
        b = utils.polyhedron([vec(p) for p in dem_scenes.box_vertices(lo, hi)], fixed=True, material=mid)
        wall_ids.append(O.bodies.append(b))
    ids = []
    for v, c in scene["blocks"]:
        ids.append(O.bodies.append(utils.polyhedron([vec(p + c) for p in v], material=mid)))
    masses = [O.bodies[k].state.mass for k in ids]
    return scene, mid, wall_ids, ids, masses


def settle_pile(args, res):
    t_start = time.perf_counter()
    mat = dem_scenes.MATERIAL
    scene, mid, wall_ids, ids, masses = build_pile(args)
    res["build_s"] = time.perf_counter() - t_start
    mmin = min(masses)
    kn, soft = mat["kn"], args.settle_soft
    kn_s = kn / soft
    set_stiffness([mid], kn_s, mat["ks_over_kn"])
    dt_s = dem_scenes.critical_dt(mmin, kn_s)
    size = scene["params"]["size"]
    engines(dt_s, 0.3, mat["gravity"], 0.05 * size)
    hist = []
    t0 = time.perf_counter()
    chunk = 100
    ek_ref = None
    while O.iter < args.settle_max_steps and time.perf_counter() - t0 < args.settle_max_s:
        O.run(chunk, True)
        ek = kinetic_energy(ids)
        real, touch, bb = contact_counts()
        ztop = max(O.bodies[k].state.pos[2] for k in ids)
        hist.append({"iter": O.iter, "t": O.time, "wall_s": time.perf_counter() - t0, "ekin": ek,
                     "real": real, "touching": touch, "ztop": ztop})
        log("settle it=%d t=%.3f s wall=%.0f s Ek=%.3e J real=%d touching=%d ztop=%.3f"
            % (O.iter, O.time, hist[-1]["wall_s"], ek, real, touch, ztop))
        ek_ref = max(ek_ref or 0.0, ek)
        if O.time > 0.5 and ek < 1e-3 * ek_ref:
            break
    settle = {"kn_settle": kn_s, "dt_settle": dt_s, "steps": O.iter, "time": O.time,
              "wall_s": time.perf_counter() - t0, "history": hist}
    # stiffen in geometric stages to the benchmark kn, relaxing at each
    stages = []
    k = kn_s
    while k < kn:
        k = min(kn, k * 10 ** 0.5)
        set_stiffness([mid], k, mat["ks_over_kn"])
        O.dt = dem_scenes.critical_dt(mmin, k)
        O.run(args.ramp_steps, True)
        real, touch, bb = contact_counts()
        stages.append({"kn": k, "dt": O.dt, "ekin": kinetic_energy(ids), "real": real, "touching": touch})
        log("stiffen kn=%.2e dt=%.2e Ek=%.3e real=%d touching=%d" % (k, O.dt, stages[-1]["ekin"], real, touch))
    settle["stiffen"] = stages
    settle["total_wall_s"] = time.perf_counter() - t_start
    os.makedirs(os.path.dirname(args.state), exist_ok=True)
    O.save(args.state)
    save_pile_npz(args.state.replace(".yade.gz", ".npz"), ids, wall_ids, scene)
    return settle


def save_pile_npz(path, ids, wall_ids, scene):
    """Settled pile for other codes: per block the global vertex coordinates (ragged,
    as flat array + offsets), centroid, orientation quaternion (w,x,y,z), velocity."""
    verts, offs, pos, ori, vel = [], [0], [], [], []
    for k in ids:
        b = O.bodies[k]
        q = b.state.ori
        for v in b.shape.v:
            g = b.state.pos + q * v
            verts.append([g[0], g[1], g[2]])
        offs.append(len(verts))
        pos.append(list(b.state.pos))
        aa = q.toAxisAngle()
        ax, an = aa[0], aa[1]
        ori.append([math.cos(an / 2)] + [math.sin(an / 2) * ax[i] for i in range(3)])
        vel.append(list(b.state.vel))
    np.savez_compressed(path, vertices=np.array(verts), offsets=np.array(offs), pos=np.array(pos),
                        ori_wxyz=np.array(ori), vel=np.array(vel),
                        walls_lo=np.array([w[0] for w in scene["container"]["walls"]]),
                        walls_hi=np.array([w[1] for w in scene["container"]["walls"]]),
                        time=O.time, seed=scene["params"]["seed"], n=scene["params"]["n"])


def pile_from_npz(path):
    """The pile save_pile_npz wrote, as YADE Polyhedra: walls fixed, blocks from their
    global vertices (YADE finds centroid and principal frame) with their velocities."""
    O.reset()
    d = np.load(path)
    mat = dem_scenes.MATERIAL
    mid = make_mat(mat["kn"], mat["ks_over_kn"], math.radians(mat["friction_deg"]), mat["density"], "rock")
    for lo, hi in zip(d["walls_lo"], d["walls_hi"]):
        O.bodies.append(utils.polyhedron([vec(p) for p in dem_scenes.box_vertices(lo, hi)], fixed=True, material=mid))
    off = d["offsets"]
    for i in range(int(d["n"])):
        b = utils.polyhedron([vec(p) for p in d["vertices"][off[i]:off[i + 1]]], material=mid)
        b.state.vel = vec(d["vel"][i])
        O.bodies.append(b)
    engines(1.0, 0.3, mat["gravity"], 0.05 * dem_scenes.pile(int(d["n"]), seed=int(d["seed"]))["params"]["size"])


def run_pile(args):
    res = {"scene": "dem_scenes.pile(n=%d, seed=%d)" % (args.n, args.seed)}
    mat = dem_scenes.MATERIAL
    if args.from_npz:
        pile_from_npz(args.from_npz)
        res["settle_reused"] = args.from_npz
    elif args.resettle or not os.path.exists(args.state):
        res["settle"] = settle_pile(args, res)
        res["settle_reused"] = False
    else:
        O.load(args.state)
        res["settle_reused"] = args.state
        prev = None
        if os.path.exists(args.out):
            try:
                prev = json.load(open(args.out)).get("pile", {}).get("settle")
            except Exception:
                prev = None
        res["settle"] = prev
    ids = [b.id for b in O.bodies if not b.state.blockedDOFs]
    masses = [O.bodies[k].state.mass for k in ids]
    dt = dem_scenes.critical_dt(min(masses), mat["kn"])
    O.dt = dt
    O.run(3, True)  # warm-up after load
    real0, touch0, bb0 = contact_counts()
    wall, cpu = timed_run(args.timed_steps)
    real1, touch1, bb1 = contact_counts()
    real, touch = 0.5 * (real0 + real1), 0.5 * (touch0 + touch1)
    sps = args.timed_steps / wall
    res.update({
        "n_blocks": len(ids), "kn": mat["kn"], "yade_material": dem_scenes.yade_material(mat["kn"], mat["ks_over_kn"]),
        "friction_deg": mat["friction_deg"], "dt": dt, "damping": 0.3, "timed_steps": args.timed_steps,
        "wall_s": wall, "cpu_s": cpu, "steps_per_s": sps,
        "real_interactions": real, "touching_contacts": touch, "touching_block_block": 0.5 * (bb0 + bb1),
        "contacts_per_block": touch / len(ids),
        "us_per_contact_step": 1e6 * wall / args.timed_steps / touch,
        "us_per_real_interaction_step": 1e6 * wall / args.timed_steps / real,
        "steps_per_cpu_s": args.timed_steps / cpu,
        "us_per_contact_step_cpu": 1e6 * cpu / args.timed_steps / touch,
        "own_cpu_fraction": cpu / wall,
        "ekin": kinetic_energy(ids),
    })
    # share of each engine (separate, short run with YADE's timing enabled)
    try:
        nb = max(3, args.timed_steps // 4)
        O.timingEnabled = True
        for e in O.engines:
            e.execTime = 0
        O.run(nb, True)
        tot = sum(e.execTime for e in O.engines)
        res["engine_share"] = {e.__class__.__name__: e.execTime / tot for e in O.engines}
        res["engine_share_steps"] = nb
        O.timingEnabled = False
    except Exception as exc:  # timing is optional
        res["engine_share_error"] = repr(exc)
    log("pile: %.3f steps/s, touching %d (real %d), %.1f us/contact/step (%.1f by CPU time)"
        % (sps, touch, real, res["us_per_contact_step"], res["us_per_contact_step_cpu"]))
    return res


# --------------------------------------------------------------------------- sliding block

def run_slide_one(sb, kn, dt_factor):
    O.reset()
    th, ph = math.radians(sb["theta_deg"]), math.radians(sb["phi_deg"])
    g = sb["g"]
    edge = sb["edge"]
    mid = make_mat(kn, sb["ks_over_kn"], ph, sb["density"], "cube")
    mass = sb["mass"]
    # static overlap depth of the face-face contact: m g cos(th) / kn
    delta = mass * g * math.cos(th) / kn
    L = 4.0  # slab length along x, far beyond the ~0.9 m travelled
    slab = utils.polyhedron([vec(p) for p in dem_scenes.box_vertices((-0.5, -0.5, -0.2), (L, 0.5, 0.0))],
                            fixed=True, material=mid)
    O.bodies.append(slab)
    cube = dem_scenes.cube_vertices(edge) + np.array([0.0, 0.0, 0.5 * edge - delta])
    cid = O.bodies.append(utils.polyhedron([vec(p) for p in cube], material=mid))
    dt = dt_factor * math.sqrt(mass / kn)
    engines(dt, 0.0, (g * math.sin(th), 0.0, -g * math.cos(th)), 0.01 * edge)
    x0 = O.bodies[cid].state.pos[0]
    nsteps = int(round(sb["duration"] / dt))
    wall, cpu = timed_run(nsteps)
    s = O.bodies[cid].state
    x = s.pos[0] - x0
    t = O.time
    exact = dem_scenes.sliding_distance(t, th, ph, g)
    ncont = sum(1 for i in O.interactions if i.isReal and i.geom.penetrationVolume > 0)
    r = {"kn": kn, "young": O.materials[mid].young, "poisson": O.materials[mid].poisson,
         "dt_factor": dt_factor, "dt": dt, "steps": nsteps, "t": t, "x": x, "x_exact": exact,
         "rel_error": (x - exact) / exact, "z_drift": s.pos[2] - (0.5 * edge - delta),
         "ang_vel": s.angVel.norm(), "vel_x": s.vel[0],
         "vel_exact": g * (math.sin(th) - math.tan(ph) * math.cos(th)) * t,
         "contacts_at_end": ncont, "wall_s": wall, "cpu_s": cpu, "steps_per_s": nsteps / wall,
         "steps_per_cpu_s": nsteps / cpu}
    log("slide kn=%.1e dt=%.2e (%.3g sqrt(m/kn)): x=%.6f exact=%.6f err=%+.4f%%  %.0f steps/s"
        % (kn, dt, dt_factor, x, exact, 100 * r["rel_error"], r["steps_per_s"]))
    return r


def run_slide(args):
    sb = dem_scenes.sliding_block()
    if args.slide_ks_over_kn is not None:
        sb["ks_over_kn"] = args.slide_ks_over_kn
    kns = [float(x) for x in args.slide_stiffnesses.split(",")] if args.slide_stiffnesses else sb["stiffnesses"]
    fac = [float(x) for x in args.slide_dt_factors.split(",")]
    runs = [run_slide_one(sb, kn, f) for kn in kns for f in fac]
    return {"case": sb, "gravity": "rotated by theta; slab horizontal", "runs": runs}


def main():
    args = parse()
    out = {"peer": "YADE Polyhedra", "yade_version": getattr(yade.config, "revision", None) or yade.version,
           "threads": O.numThreads, "host": socket.gethostname(), "python": platform.python_version(),
           "argv": sys.argv, "material": dem_scenes.MATERIAL, "date": time.strftime("%Y-%m-%dT%H:%M:%S")}
    try:
        out["cpu"] = [l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")][0]
    except Exception:
        pass
    out["loadavg_start"] = list(os.getloadavg())
    cases = args.cases.split(",")
    if "slide" in cases:
        out["slide"] = run_slide(args)
    if "pile" in cases:
        out["pile"] = run_pile(args)
    out["loadavg_end"] = list(os.getloadavg())
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(out, f, indent=1, default=float)
    print_table(out)
    log("wrote", args.out)


def print_table(out):
    print("\nYADE Polyhedra peer (%s, %d thread)" % (out["yade_version"], out["threads"]))
    if "pile" in out:
        p = out["pile"]
        print("pile: %d blocks, dt=%.2e s, %d steps timed: %.3f steps/s, touching contacts %.0f "
              "(%.2f/block, %.0f pairs in Ig2), %.1f us/contact/step"
              % (p["n_blocks"], p["dt"], p["timed_steps"], p["steps_per_s"], p["touching_contacts"],
                 p["contacts_per_block"], p["real_interactions"], p["us_per_contact_step"]))
        print("      own CPU %.0f%% of wall; by CPU time %.3f steps/s, %.1f us/contact/step"
              % (100 * p["own_cpu_fraction"], p["steps_per_cpu_s"], p["us_per_contact_step_cpu"]))
    if "slide" in out:
        print("%10s %10s %8s %10s %10s %10s %9s" % ("kn[N/m]", "dt[s]", "steps", "x[m]", "x_exact", "err[%]", "steps/s"))
        for r in out["slide"]["runs"]:
            print("%10.1e %10.2e %8d %10.6f %10.6f %+10.4f %9.0f"
                  % (r["kn"], r["dt"], r["steps"], r["x"], r["x_exact"], 100 * r["rel_error"], r["steps_per_s"]))


main()
if "YADE_NO_EXIT" not in os.environ:
    sys.exit(0)

#!/usr/bin/env python3
"""What compile-time specialisation of the stream-collide kernel buys.

The kernel is a template over <Forcing, LES, Walls>; a FluidLattice runs the
variant its scene needs (FluidLattice.variant). force_variant() makes it run a
more general compiled kernel instead (same physics: gravity zero, LES with
les=False uses C_w = 0), so the cost of carrying unused features is measured
on the same state.

Periodic n^3 box, MRT (default n = 96, quick 48):
  a  scene-chosen kernel (no forcing, no LES, no walls)
  b  force_variant(forcing)
  c  force_variant(forcing, les)
  d  force_variant(forcing, les, walls)
  ratios a/b, a/c, a/d = MLUPS(a) / MLUPS(x) = speed gained by specialisation.
Walled channel n^3 (no-slip z-, z+), MRT, no gravity:
  e  scene-chosen kernel (walls)
  f  force_variant(forcing, les, walls)    ratio e/f.

"A scene without features runs as fast as a kernel built without them" holds by
construction: the scene *selects* that kernel, which is checked here by printing
FluidLattice.variant of each case (a and e must not be forced).

Variants are timed interleaved (a b c d a b c d ...) for --rounds rounds, each
run >= --min-time s, and the median per variant is used, which spreads slow
drifts in machine load over all variants.

    /usr/bin/python3 bench/specialisation.py [--quick] [--n 128] [--threads 2]
"""
import argparse
import os
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common as C  # noqa: E402

NAME = "specialisation"


def parse_args():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--n", type=int, default=None, help="cells per direction (default 96, quick 48)")
    p.add_argument("--min-time", type=float, default=None, help="seconds per timed run (default 2, quick 0.4)")
    p.add_argument("--rounds", type=int, default=None, help="interleaved rounds (default 3, quick 1)")
    p.add_argument("--tau", type=float, default=0.6)
    p.add_argument("--collision", default="mrt", choices=["mrt", "bgk"])
    p.add_argument("--no-channel", action="store_true", help="skip the walled-channel pair")
    C.add_common_args(p, threads_default=os.cpu_count())
    a = p.parse_args()
    a.n = a.n or (48 if a.quick else 96)
    a.min_time = a.min_time or (0.4 if a.quick else 2.0)
    a.rounds = a.rounds or (1 if a.quick else 3)
    return a


CASES = [
    # key, scene, forced variant (None = scene's own), description
    ("a", "periodic", None, "periodic, scene kernel"),
    ("b", "periodic", dict(forcing=True), "periodic, forced forcing"),
    ("c", "periodic", dict(forcing=True, les=True), "periodic, forced forcing+les"),
    ("d", "periodic", dict(forcing=True, les=True, walls=True), "periodic, forced forcing+les+walls"),
    ("e", "channel", None, "channel, scene kernel"),
    ("f", "channel", dict(forcing=True, les=True, walls=True), "channel, forced forcing+les+walls"),
]
RATIOS = [("a/b", "a", "b"), ("a/c", "a", "c"), ("a/d", "a", "d"), ("e/f", "e", "f")]


def make(core, a, scene, forced):
    import numpy as np
    s = core.FluidSettings()
    s.shape = [a.n] * 3
    s.tau = a.tau
    s.collision = getattr(core.CollisionModel, a.collision)
    s.les = False
    s.gravity = [0.0, 0.0, 0.0]
    if scene == "channel":
        s.set_face(4, core.FaceRule(core.FaceType.no_slip))
        s.set_face(5, core.FaceRule(core.FaceType.no_slip))
    lat = core.FluidLattice(s)
    rng = np.random.default_rng(0)
    lat.initialise(np.ones((a.n,) * 3), 1e-3 * rng.standard_normal((3, a.n, a.n, a.n)))
    scene_variant = C.variant_str(lat.variant)
    if forced:
        lat.force_variant(core.KernelVariant(**forced))
    return lat, scene_variant


def main():
    a = parse_args()
    json_path, png_path, threads = C.start_run(NAME, a)
    core = C.core()
    cases = [c for c in CASES if not (a.no_channel and c[1] == "channel")]
    cells = a.n ** 3
    print(f"specialisation: {a.collision.upper()}, n = {a.n} ({cells} cells), {threads} thread(s), "
          f"{a.rounds} interleaved round(s) of >= {a.min_time} s", flush=True)
    # one lattice per case, kept alive across rounds (2 x 27 x 8 B x n^3 each)
    lattices = {}
    rows = {}
    for key, scene, forced, desc in cases:
        lat, scene_variant = make(core, a, scene, forced)
        lattices[key] = lat
        rows[key] = {"case": key, "scene": scene, "description": desc, "scene_variant": scene_variant,
                     "run_variant": C.variant_str(lat.variant), "variant_repr": repr(lat.variant),
                     "forced": forced is not None, "runs": [], "loads": []}
    for rnd in range(a.rounds):
        for key, *_ in cases:
            with C.LoadMonitor(threads) as mon:
                t = C.time_lattice(lattices[key], cells, min_time=a.min_time, warmup=2 if rnd == 0 else 0)
            rows[key]["runs"].append(t["mlups"])
            rows[key]["loads"].append(mon.result())
            print(f"  round {rnd + 1} {key}: {rows[key]['description']:<36} kernel {rows[key]['run_variant']:<20} "
                  f"{t['mlups']:7.2f} MLUPS ({t['steps']} steps)", flush=True)
    import numpy as np
    for key, r in rows.items():
        r["mlups"] = statistics.median(r["runs"])
        r["finite"] = bool(np.isfinite(lattices[key].velocity()).all())
        cav = [C.load_caveat(l) for l in r["loads"]]
        r["caveat"] = "; ".join(sorted({c for c in cav if c}))
    del lattices

    # the claim "a scene without features runs the featureless kernel"
    checks = []
    for key, scene, forced, _ in cases:
        if forced is None:
            expect = "none" if scene == "periodic" else "walls"
            checks.append({"case": key, "variant": rows[key]["variant_repr"], "expected": expect,
                           "ok": rows[key]["run_variant"] == expect})
    table = list(rows.values())
    print()
    C.print_table(table, [
        ("case", "case", ""), ("description", "description", ""),
        ("scene_variant", "scene_needs", ""), ("run_variant", "kernel_run", ""),
        ("mlups", "MLUPS", ".2f"), (lambda r: ", ".join(f"{x:.2f}" for x in r["runs"]), "runs", ""),
        (lambda r: r["mlups"] / rows["a" if r["scene"] == "periodic" else "e"]["mlups"], "rel", ".3f"),
        ("caveat", "caveat", ""),
    ], title="Kernel variants on the same scene (rel = MLUPS / scene-kernel MLUPS)")
    ratios = []
    for name, x, y in RATIOS:
        if x in rows and y in rows:
            per_round = [rx / ry for rx, ry in zip(rows[x]["runs"], rows[y]["runs"])]
            ratios.append({"ratio": name, "of": f"{rows[x]['run_variant']} / {rows[y]['run_variant']}",
                           "value": rows[x]["mlups"] / rows[y]["mlups"],
                           "per_round": per_round, "min": min(per_round), "max": max(per_round)})
    print()
    C.print_table(ratios, [
        ("ratio", "ratio", ""), ("of", "kernels", ""), ("value", "speed-up", ".3f"),
        ("min", "min_round", ".3f"), ("max", "max_round", ".3f"),
    ], title="Speed gained by compile-time specialisation (scene kernel MLUPS / general kernel MLUPS)")
    print()
    for c in checks:
        print(f"scene-chosen kernel, case {c['case']}: L.variant = {c['variant']} "
              f"-> {'OK' if c['ok'] else 'UNEXPECTED'} (expected {c['expected']}); a scene without "
              f"features runs the kernel compiled without them by construction")
    if any(r["caveat"] for r in table):
        print("CAVEAT: other processes competed for the CPUs during some timings (see caveat column).")
    C.write_json(NAME, {"args": {k: v for k, v in vars(a).items() if k != "worker_json"},
                        "threads": threads, "cases": table, "ratios": ratios, "checks": checks}, json_path)
    plot(a, table, ratios, threads, png_path)


def plot(a, table, ratios, threads, png_path):
    plt = C.pyplot()
    fig, ax = plt.subplots(figsize=(8, 4.2))
    colors = ["tab:green" if not r["forced"] else "tab:gray" for r in table]
    xs = range(len(table))
    ax.bar(xs, [r["mlups"] for r in table], color=colors)
    for x, r in zip(xs, table):
        if len(r["runs"]) > 1:
            ax.plot([x, x], [min(r["runs"]), max(r["runs"])], "k-", lw=1)
    ax.set_xticks(list(xs))
    ax.set_xticklabels([f"{r['case']}: {r['scene']}\n{r['run_variant']}" for r in table], fontsize=8)
    ax.set_ylabel("MLUPS")
    txt = ", ".join(f"{q['ratio']} = {q['value']:.2f}" for q in ratios)
    ax.set_title(f"{a.collision.upper()} {a.n}^3, {threads} thread(s): green = scene-chosen kernel\n{txt}",
                 fontsize=9)
    ax.grid(axis="y", alpha=0.3)
    C.save_figure(fig, NAME, png_path)


if __name__ == "__main__":
    main()

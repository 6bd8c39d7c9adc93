#!/usr/bin/env python3
"""Stability limit in Reynolds number of BGK, MRT and MRT+WALE on the 3-D
Taylor-Green vortex.

Periodic n^3 box, u = U (sin x cos y cos z, -cos x sin y cos z, 0) with
x = 2 pi (i + 1/2)/n (lattice units, lbm_cases.taylor_green_fields), rho = 1,
amplitude U = 0.05 by default. Length scale L = n / (2 pi), Re = U L / nu,
nu = (tau - 1/2)/3, i.e. tau = 1/2 + 3 U L / Re. Each probe runs
t = --turnovers * L / U steps (default 10 eddy turnover times) and is
*stable* if no DivergenceError is raised, the velocity stays finite and the
kinetic energy E = 1/2 sum rho |u|^2 never exceeds 1.01 E(0) (checked
--checks times during the run).

For every model the critical tau is bracketed between tau_min = 1/2 + 1e-6
and a stable tau (--tau-stable, raised if needed) and found by bisection in
log(tau - 1/2) (uniform relative resolution in nu and Re; --bisections
halvings). If tau_min itself is stable the model is stable over the whole
range and Re_crit is reported as a lower bound (">").

    /usr/bin/python3 bench/stability_map.py [--quick] [--n 32] [--threads 2]
"""
import argparse
import math
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common as C  # noqa: E402

NAME = "stability_map"
MODELS = ["bgk", "mrt", "mrt+wale"]
TAU_MIN = 0.5 + 1e-6


def parse_args():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--n", type=int, default=None, help="cells per direction (default 32, quick 16)")
    p.add_argument("--amplitude", type=float, default=0.05, help="TGV amplitude U (lattice units)")
    p.add_argument("--turnovers", type=float, default=10.0, help="run length in units of L/U")
    p.add_argument("--models", default=",".join(MODELS), help="comma list of " + ",".join(MODELS))
    p.add_argument("--bisections", type=int, default=None,
                   help="bisection steps in log(tau-1/2) (default 7, quick 5)")
    p.add_argument("--tau-stable", type=float, default=0.6, help="initial stable end of the bracket")
    p.add_argument("--c-wale", type=float, default=0.5, help="WALE constant for mrt+wale")
    p.add_argument("--energy-tol", type=float, default=0.01, help="allowed rise of E above E(0)")
    p.add_argument("--checks", type=int, default=20, help="energy/finiteness checks per run")
    p.add_argument("--noise", type=float, default=0.0,
                   help="add Gaussian velocity noise of this amplitude (relative to U, fixed seed) to "
                        "seed modes the symmetric TGV does not excite (default 0: pure TGV)")
    C.add_common_args(p, threads_default=os.cpu_count())
    a = p.parse_args()
    a.n = a.n or (16 if a.quick else 32)
    a.bisections = a.bisections if a.bisections is not None else (5 if a.quick else 7)
    a.models = [m.strip() for m in a.models.split(",") if m.strip()]
    for m in a.models:
        if m not in MODELS:
            p.error(f"unknown model {m!r}")
    return a


class Probe:
    """One stability run of the TGV at a given tau."""

    def __init__(self, a, core, cases):
        import numpy as np
        self.np = np
        self.a, self.core = a, core
        self.L = a.n / (2 * math.pi)
        self.steps = int(math.ceil(a.turnovers * self.L / a.amplitude))
        self.u0 = cases.taylor_green_fields(a.n, a.amplitude)
        if a.noise:
            self.u0 = self.u0 + a.noise * a.amplitude * np.random.default_rng(0).standard_normal(self.u0.shape)
        self.rho0 = np.ones((a.n,) * 3)
        self.u_max = float(np.sqrt((self.u0 ** 2).sum(axis=0).max()))
        self.e_init = None

    def reynolds(self, tau):
        return self.a.amplitude * self.L / ((tau - 0.5) / 3.0)

    def energy(self, lat):
        u = lat.velocity()
        rho = lat.density()
        if not (self.np.isfinite(u).all() and self.np.isfinite(rho).all()):
            return math.nan
        return 0.5 * float((rho * (u * u).sum(axis=0)).sum())

    def run(self, model, tau):
        a, core = self.a, self.core
        s = core.FluidSettings()
        s.shape = [a.n] * 3
        s.tau = tau
        s.collision = core.CollisionModel.bgk if model == "bgk" else core.CollisionModel.mrt
        s.les = model == "mrt+wale"
        s.c_wale = a.c_wale
        s.max_mach = min(0.4, max(0.1, 1.01 * math.sqrt(3.0) * self.u_max))  # initialise() checks it
        lat = core.FluidLattice(s)
        lat.initialise(self.rho0, self.u0)
        e0 = self.energy(lat)
        chunk = max(1, self.steps // max(1, a.checks))
        done, e_max, history = 0, 1.0, [(0, 1.0)]
        reason = None
        t0 = time.perf_counter()
        while done < self.steps:
            k = min(chunk, self.steps - done)
            try:
                lat.step(k)
            except core.DivergenceError as e:
                done = lat.steps
                reason = "DivergenceError: " + str(e).split(" (lattice units")[0]
                break
            done += k
            e = self.energy(lat)
            if not math.isfinite(e):
                reason = "non-finite velocity/density"
                break
            history.append((done, e / e0))
            e_max = max(e_max, e / e0)
            if e > (1 + a.energy_tol) * e0:
                reason = f"kinetic energy rose to {e / e0:.3f} E0"
                break
        wall = time.perf_counter() - t0
        return {"model": model, "tau": tau, "nu": (tau - 0.5) / 3, "re": self.reynolds(tau),
                "stable": reason is None, "reason": reason, "steps_run": done, "steps": self.steps,
                "e_max_ratio": e_max, "e_final_ratio": history[-1][1], "history": history,
                "wall_time": wall, "mlups": a.n ** 3 * done / wall / 1e6 if wall > 0 else None}


def bisect_model(a, probe, model, log):
    probes = []

    def run(tau):
        r = probe.run(model, tau)
        probes.append(r)
        log(r)
        return r

    # stable end of the bracket: raise tau (x4 in tau - 1/2) until stable
    tau_hi = a.tau_stable
    r_hi = run(tau_hi)
    tries = 0
    while not r_hi["stable"] and tries < 4:
        tau_hi = 0.5 + 4 * (tau_hi - 0.5)
        r_hi = run(tau_hi)
        tries += 1
    if not r_hi["stable"]:
        return {"model": model, "re_crit": None, "tau_crit": None, "bound": "none stable",
                "probes": probes}
    r_lo = run(TAU_MIN)
    if r_lo["stable"]:
        return {"model": model, "re_crit": r_lo["re"], "tau_crit": TAU_MIN, "bound": "lower",
                "re_unstable": None, "tau_unstable": None, "probes": probes}
    x_lo, x_hi = math.log(TAU_MIN - 0.5), math.log(tau_hi - 0.5)  # x_lo unstable, x_hi stable
    for _ in range(a.bisections):
        x = 0.5 * (x_lo + x_hi)
        r = run(0.5 + math.exp(x))
        if r["stable"]:
            x_hi = x
        else:
            x_lo = x
    tau_s, tau_u = 0.5 + math.exp(x_hi), 0.5 + math.exp(x_lo)
    return {"model": model, "re_crit": probe.reynolds(tau_s), "tau_crit": tau_s, "bound": "bracket",
            "re_unstable": probe.reynolds(tau_u), "tau_unstable": tau_u, "probes": probes}


def main():
    a = parse_args()
    json_path, png_path, threads = C.start_run(NAME, a)
    core = C.core()
    cases = C.lbm_cases()
    probe = Probe(a, core, cases)
    print(f"stability_map: TGV {a.n}^3, U = {a.amplitude}, L = n/(2 pi) = {probe.L:.3f}, "
          f"{a.turnovers:g} L/U = {probe.steps} steps per probe, {threads} thread(s), "
          f"{a.bisections} bisections in log(tau - 1/2) from tau_min = {TAU_MIN}", flush=True)

    def log(r):
        print(f"  {r['model']:<9} tau={r['tau']:.7f} Re={r['re']:10.1f}  "
              f"{'stable  ' if r['stable'] else 'UNSTABLE'} steps {r['steps_run']:>5}/{r['steps']}  "
              f"E/E0 final {r['e_final_ratio']:.3f}  {r['wall_time']:6.2f} s"
              + (f"  ({r['reason']})" if r["reason"] else ""), flush=True)

    t_start = time.perf_counter()
    with C.LoadMonitor(threads) as mon:
        results = [bisect_model(a, probe, m, log) for m in a.models]
    total = time.perf_counter() - t_start
    for res in results:
        stables = [p for p in res["probes"] if p["stable"]]
        res["n_probes"] = len(res["probes"])
        res["wall_time"] = sum(p["wall_time"] for p in res["probes"])
        if stables and res["re_crit"] is not None:
            res["e_final_at_crit"] = next(p["e_final_ratio"] for p in stables if p["tau"] == res["tau_crit"])

    print()
    C.print_table(results, [
        ("model", "model", ""),
        (lambda r: None if r["re_crit"] is None else (">" if r["bound"] == "lower" else "")
         + f"{r['re_crit']:.1f}", "Re_crit(stable)", ""),
        ("tau_crit", "tau_crit", ".7f"),
        (lambda r: r.get("re_unstable"), "Re_unstable", ".1f"),
        (lambda r: r.get("tau_unstable"), "tau_unstable", ".7f"),
        (lambda r: None if r.get("tau_unstable") is None else
         100 * abs(r["re_unstable"] / r["re_crit"] - 1), "bracket_%", ".1f"),
        ("n_probes", "probes", "d"), ("wall_time", "wall_s", ".1f"),
    ], title=f"Largest stable Re of the TGV {a.n}^3, U = {a.amplitude}, over {a.turnovers:g} L/U "
             f"(Re = U L/nu, L = n/(2 pi)); Re_unstable = smallest unstable Re probed")
    load = mon.result()
    caveat = C.load_caveat(load)
    print(f"total {total:.1f} s" + (f"  [load: {caveat}]" if caveat else ""))
    C.write_json(NAME, {"args": {k: v for k, v in vars(a).items() if k != "worker_json"},
                        "threads": threads, "length_scale": probe.L, "steps_per_probe": probe.steps,
                        "tau_min": TAU_MIN, "results": results, "total_wall_time": total,
                        "load": load}, json_path)
    plot(a, probe, results, png_path)


def plot(a, probe, results, png_path):
    plt = C.pyplot()
    fig, (ax_e, ax_r) = plt.subplots(1, 2, figsize=(11, 4.2))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    t_unit = probe.L / a.amplitude
    for k, res in enumerate(results):
        c = colors[k % len(colors)]
        crit = next((p for p in res["probes"] if p["stable"] and p["tau"] == res["tau_crit"]), None)
        unst = next((p for p in res["probes"] if not p["stable"] and p["tau"] == res.get("tau_unstable")), None)
        for p, ls, tag in ((crit, "-", "stable"), (unst, ":", "unstable")):
            if p:
                h = p["history"]
                ax_e.semilogy([s / t_unit for s, _ in h], [max(e, 1e-12) for _, e in h], ls, color=c,
                              label=f"{res['model']} Re={p['re']:.0f} ({tag})")
        for p in res["probes"]:
            ax_r.semilogx(p["re"], k, "o" if p["stable"] else "x", color=c if p["stable"] else "k", ms=6)
        if res["re_crit"]:
            ax_r.semilogx([res["re_crit"]], [k], "|", color=c, ms=22, mew=3)
    ax_e.axhline(1 + a.energy_tol, color="k", lw=0.8, ls="--")
    ax_e.set_xlabel("t U / L")
    ax_e.set_ylabel("E / E(0)")
    ax_e.set_title("kinetic energy at the stability limit")
    ax_e.legend(fontsize=7)
    ax_e.grid(True, which="both", alpha=0.3)
    ax_r.set_yticks(range(len(results)))
    ax_r.set_yticklabels([r["model"] for r in results])
    ax_r.set_ylim(-0.5, len(results) - 0.5)
    ax_r.set_xlabel("Re = U L / nu")
    ax_r.set_title("probes: o stable, x unstable, | Re_crit")
    ax_r.grid(True, which="both", axis="x", alpha=0.3)
    fig.suptitle(f"Taylor-Green vortex {a.n}^3, U = {a.amplitude}, {a.turnovers:g} L/U")
    fig.tight_layout()
    C.save_figure(fig, NAME, png_path)


if __name__ == "__main__":
    main()

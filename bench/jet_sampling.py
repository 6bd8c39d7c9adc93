#!/usr/bin/env python3
"""Cost of probes, running statistics and the jet boundaries (issue 19), as
shares of a fluid step on the throughput grid (128^3, periodic, MRT, double).

Cases, each beside the periodic baseline in one process, timed in turns with
it (--repeat rounds of --burst steps each); a share is the ratio of the fastest
bursts (noise only adds time), with the median of the per-round ratios beside it:
  periodic              the baseline
  + 10 point probes     sampled every step
  + plane + statistics  a 128^2-point plane probe and per-cell mean/rms, every 10 steps
  + statistics (every)  per-cell mean/rms every 10 steps and every step (the worst
                        case), taken in the fluid kernel (the default) or by a
                        kernel of their own (fused=False)
  uniform inlet/outlet  x-: uniform velocity inlet (face rule), x+: pressure outlet
  patch inlet/outflow   x-: round patch (D = n/4, parabolic, ramp) in a no-slip face, x+: outflow
  patch inlet/outlet    the same with a pressure outlet at x+
The boundary rows are shares against the periodic baseline (their kernel is the
walls variant: boundary cells take the general path).

    OMP_NUM_THREADS=2 /usr/bin/python3 bench/jet_sampling.py [--n 128] [--out F]
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common as C  # noqa: E402


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--n", type=int, default=128)
    p.add_argument("--burst", type=int, default=10, help="steps per timed burst (a multiple of 10)")
    p.add_argument("--repeat", type=int, default=15, help="rounds of case / baseline bursts")
    p.add_argument("--cases", default="", help="only the cases whose name contains this text")
    p.add_argument("--out", default=None)
    a = p.parse_args()
    C.core()
    import numpy as np
    from rockscour import Circle, Fluid, Inlet, kokkos_info

    n = a.n
    u = 0.03

    def fluid(boundaries=None):
        f = Fluid((n, n, n), 1.0, nu=0.02, dt=1.0, rho=1.0, boundaries=boundaries)
        rng = np.random.default_rng(0)
        f.initialise(velocity=1e-3 * rng.standard_normal((3, n, n, n)))
        return f

    patch = Inlet((u, 0, 0), patch=Circle((n / 2, n / 2), n / 8), profile="parabolic", ramp_time=50.0)
    cases = [
        ("periodic (a second lattice: the noise floor)", lambda: fluid(), None),
        ("+ 10 point probes (every step)", lambda: fluid(),
         lambda f: f.probe(np.random.default_rng(1).uniform(1, n - 2, (10, 3)), every=1)),
        ("+ plane probe + statistics (every 10)", lambda: fluid(),
         lambda f: (f.probe_plane((0.5, 0.5, n / 2), (n - 1.0, 0, 0), (0, n - 1.0, 0), (n, n), every=10),
                    f.statistics(every=10))),
        ("+ statistics (every 10)", lambda: fluid(), lambda f: f.statistics(every=10)),
        ("+ statistics (every 10, own kernel)", lambda: fluid(), lambda f: f.statistics(every=10, fused=False)),
        ("+ statistics (every step)", lambda: fluid(), lambda f: f.statistics(every=1)),
        ("+ statistics (every step, own kernel)", lambda: fluid(), lambda f: f.statistics(every=1, fused=False)),
        ("uniform inlet / pressure outlet", lambda: fluid({"x-": ("velocity_inlet", (u, 0, 0)),
                                                            "x+": ("pressure_outlet", 0.0)}), None),
        ("patch inlet / outflow", lambda: fluid({"x-": patch, "x+": "outflow"}), None),
        ("patch inlet / pressure outlet", lambda: fluid({"x-": patch, "x+": ("pressure_outlet", 0.0)}), None),
    ]
    # Paired timing (this VM's speed drifts by tens of per cent within a
    # minute): each case's lattice and the periodic baseline's take turns,
    # a burst of `burst` steps each (a multiple of every sampler's `every`),
    # and a case's share is the median of its per-round ratios.
    import time
    burst = a.burst

    def timed(f):
        t0 = time.perf_counter()
        f.lattice.step(burst)
        return (time.perf_counter() - t0) / burst

    baseline = fluid()
    baseline.lattice.step(2)
    rows = []
    for name, make, attach in cases:
        if a.cases not in name:
            continue
        f = make()
        keep = attach(f) if attach else None
        f.lattice.step(burst)  # warm-up, and the samplers' first samples
        pairs = [(timed(baseline), timed(f)) for _ in range(a.repeat)]
        ratios = sorted(case / base for base, case in pairs)
        ms = 1e3 * sorted(case for _, case in pairs)[len(pairs) // 2]
        base_ms = 1e3 * sorted(base for base, _ in pairs)[len(pairs) // 2]
        share = ratios[len(ratios) // 2] - 1
        # Noise only adds time: the fastest bursts' ratio is the steadier estimate.
        fastest = min(case for _, case in pairs) / min(base for base, _ in pairs) - 1
        rows.append({"case": name, "ms_per_step": ms, "baseline_ms_per_step": base_ms, "share": share,
                     "share_fastest": fastest, "share_min": ratios[0] - 1, "share_max": ratios[-1] - 1,
                     "variant": C.variant_str(f.lattice.variant), "steps_per_burst": burst})
        print(f"{name:40s} {ms:8.2f} ms/step (periodic beside it {base_ms:7.2f})  share {share:+.3f} "
              f"[{ratios[0] - 1:+.3f}, {ratios[-1] - 1:+.3f}], fastest bursts {fastest:+.3f}", flush=True)
        del keep, f
    C.print_table(rows, [("case", "case", ""), ("variant", "kernel", ""), ("ms_per_step", "ms/step", ".2f"),
                         ("baseline_ms_per_step", "periodic ms/step", ".2f"), ("share_fastest", "share (fastest)", "+.3f"), ("share", "median", "+.3f"),
                         ("share_min", "min", "+.3f"), ("share_max", "max", "+.3f")],
                  title=f"\nJet sampling and boundaries, {n}^3, MRT, double, {kokkos_info()['concurrency']} thread(s)")
    C.write_json("jet_sampling", {"n": n, "threads": kokkos_info()["concurrency"], "rows": rows}, a.out)


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Peer benchmark: lbmpy/pystencils-generated D3Q27 fused stream-collide (pull, two arrays).

Run with the venv made by scripts/bench_env.sh:

    OMP_NUM_THREADS=2 build/bench-venv/bin/python bench/peer_lbmpy.py \
        --n 128 --steps auto --methods srt,mrt --json out.json

What is measured per time step (fully periodic n^3 box, one ghost layer):
  * periodicity: lbmpy's LBMPeriodicityHandling slices copy the PDFs that stream
    across the boundary into the ghost layer of src (numpy slice copies, only the
    populations that are actually pulled: 9 per face, plus edges/corners).
    (LBMOptimisation(builtin_periodicity=...) -- wrap-around inside the kernel --
    fails to generate with lbmpy 2.0 / pystencils 2.0: "Cannot convert symbols to
    int" / "cannot determine truth value of Relational", so it is not offered.)
  * the generated OpenMP kernel: pull from src, collide, write dst;
  * pointer swap src <-> dst.
The periodicity cost is inside the timed loop. MLUPS = n^3 * steps / time / 1e6 (median of
--repeat timed runs; best run and the median single-step rate are reported too).
Codegen: double precision, OpenMP (thread count from OMP_NUM_THREADS; the number printed is
omp_get_max_threads() of the kernels' libgomp), SIMD intrinsics where pystencils supports the CPU.
Sanity line: Taylor-Green vortex on a small grid -- mass drift, finiteness, and the kinetic-energy
decay over 100 steps against exp(-4 nu k^2 t), nu = (1/omega - 1/2)/3.
"""

import argparse
import ctypes
import json
import math
import os
import re
import sys
import tempfile
import time

import turn_protocol  # bench/, next to this script


def parse_args():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--n", type=int, default=128, help="cells per direction (default 128)")
    p.add_argument("--steps", default="auto",
                   help="time steps per timed repeat, or 'auto' (run until >= --min-time s)")
    p.add_argument("--min-time", type=float, default=3.0, help="target timed duration for --steps auto")
    p.add_argument("--warmup", type=int, default=3, help="untimed warm-up steps")
    p.add_argument("--repeat", type=int, default=3,
                   help="number of timed runs; mlups = median run (best also reported)")
    p.add_argument("--methods", default="srt,mrt", help="comma list of srt,mrt")
    p.add_argument("--omega", type=float, default=1.8, help="shear relaxation rate (others 1.0 for MRT)")
    p.add_argument("--vectorise", choices=["auto", "on", "off"], default="auto",
                   help="auto: try SIMD intrinsics, fall back to scalar codegen")
    p.add_argument("--incompressible", action="store_true",
                   help="incompressible equilibrium (default: compressible)")
    p.add_argument("--sanity-n", type=int, default=24, help="grid for the quick correctness check (0 = skip)")
    p.add_argument("--cold", action="store_true",
                   help="use empty, private pystencils/lbmpy caches so codegen+compile times are cold")
    p.add_argument("--json", default=None, help="write results as a JSON list to this file")
    p.add_argument("--serve", default=None, metavar="METHOD",
                   help="turn-taking mode for bench/throughput.py: build METHOD (srt or mrt), check it, warm "
                        "up, print 'TURN READY <json>', then answer each stdin line 'run K' with "
                        "'TURN <seconds>' for K steps, until 'quit' (see bench/common.py TurnServer)")
    return p.parse_args()


ARGS = parse_args()
if ARGS.cold:
    # must happen before pystencils is imported (joblib disk cache of lbmpy update rules)
    os.environ["PYSTENCILS_CACHE_DIR"] = tempfile.mkdtemp(prefix="ps_cache_")
# pystencils compiles its boundary helpers with pyximport when Cython is
# importable; Debian's cython3 (a dependency of Debian's ParaView) would build
# them against Debian's scipy and numpy ABI and fail inside this venv's numpy.
# The periodic peer uses no boundaries: its pure-Python fallback is enough.
sys.modules.setdefault("pyximport", None)

import numpy as np  # noqa: E402
import sympy as sp  # noqa: E402
import pystencils as ps  # noqa: E402
import lbmpy  # noqa: E402
from pystencils import CreateKernelConfig, Target  # noqa: E402
from pystencils.jit import CpuJit  # noqa: E402
from pystencils.jit.cpu.compiler_info import CompilerInfo  # noqa: E402
from lbmpy import LBMConfig, LBMOptimisation, LBStencil, Method, Stencil  # noqa: E402
from lbmpy import create_lb_update_rule  # noqa: E402
from lbmpy.advanced_streaming import LBMPeriodicityHandling  # noqa: E402
from lbmpy.macroscopic_value_kernels import (  # noqa: E402
    macroscopic_values_getter, pdf_initialization_assignments)


def make_jit():
    # Debian ships /usr/include/python3.11/numpy -> system NumPy 1.x headers, and pystencils
    # puts the Python include dir first; the venv's NumPy is 2.x (pystencils 2 needs it).
    # Put the venv NumPy's headers in front, otherwise the kernel module fails to import.
    info = CompilerInfo.get_default(extra_cxxflags=["-I" + np.get_include()])  # -Ofast -fopenmp -march=native
    if ARGS.cold:
        return CpuJit(compiler_info=info, objcache=tempfile.mkdtemp(prefix="ps_jit_"))
    return CpuJit(compiler_info=info)  # persistent object cache in ~/.cache/pystencils


JIT = make_jit()


def cpu_flags():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("flags"):
                    return set(line.split(":", 1)[1].split())
    except OSError:
        pass
    return set()


def vector_targets():
    fl = cpu_flags()
    out = []
    if {"avx512f", "avx512vl", "avx512dq", "avx512bw"} <= fl:
        out.append(Target.X86_AVX512)
    if {"avx2", "fma"} <= fl:
        out.append(Target.X86_AVX)
    if "sse4_2" in fl:
        out.append(Target.X86_SSE)
    return out


def omp_threads():
    """omp_get_max_threads() of the libgomp instance the kernels are linked against."""
    for name in ("libgomp.so.1", "libomp.so", "libiomp5.so"):
        try:
            return int(ctypes.CDLL(name).omp_get_max_threads())
        except (OSError, AttributeError):
            continue
    return None


def kernel_config(target):
    kc = CreateKernelConfig(target=target, default_dtype="float64", jit=JIT)
    kc.cpu.openmp.enable = True
    if target.is_vector_cpu():
        kc.cpu.vectorize.enable = True
        kc.cpu.vectorize.assume_inner_stride_one = True  # fzyx: x is the unit-stride axis
        # (use_nontemporal_stores was tried: pystencils 2.0 still emits plain storeu, so it is not used)
    return kc


OMEGA = sp.Symbol("omega")


# generic-size fields (sizes/strides are kernel arguments), so one compiled kernel serves both the
# benchmark grid and the small sanity grid; layout fzyx = x fastest, one population per array plane
SRC_F, DST_F = ps.fields("src(27), dst(27): float64[3D]", layout="fzyx")


def build_lb_kernel(method_name):
    """Generate + compile the stream-pull-collide kernel; try SIMD targets (AVX512, AVX2, SSE, as the CPU
    flags allow) and fall back to the scalar GenericCPU target. Returns (compiled kernel, info dict)."""
    stencil = LBStencil(Stencil.D3Q27)
    method = {"srt": Method.SRT, "mrt": Method.MRT}[method_name]
    # MRT: lbmpy's orthogonal D3Q27 moments (Gram-Schmidt, shear/bulk separated); with only
    # `relaxation_rate` given, shear moments get omega and all other rates are set to 1.
    lbm_config = LBMConfig(stencil=stencil, method=method, relaxation_rate=OMEGA,
                           compressible=not ARGS.incompressible, streaming_pattern="pull")
    lbm_opt = LBMOptimisation(cse_global=True, symbolic_field=SRC_F,
                              symbolic_temporary_field=DST_F)
    t0 = time.perf_counter()
    update_rule = create_lb_update_rule(lbm_config=lbm_config, lbm_optimisation=lbm_opt)
    t_sym = time.perf_counter() - t0

    if ARGS.vectorise == "off":
        targets = [Target.GenericCPU]
    else:
        targets = vector_targets() + ([Target.GenericCPU] if ARGS.vectorise == "auto" else [])
    errors = []
    for target in targets:
        try:
            t1 = time.perf_counter()
            kc = kernel_config(target)
            kernel = ps.create_kernel(update_rule, config=kc)
            t2 = time.perf_counter()
            func = kernel.compile()
            t3 = time.perf_counter()
        except Exception as e:  # noqa: BLE001 - any codegen/compile failure -> try next target
            errors.append(f"{target.name}: {type(e).__name__}: {str(e).splitlines()[0][:160]}")
            continue
        code = kernel.get_c_code() if hasattr(kernel, "get_c_code") else ps.get_code_str(kernel)
        simd = bool(re.search(r"_mm(256|512)?_|__m(128|256|512)d", code))
        info = dict(target="GenericCPU" if target == Target.GenericCPU else target.name,
                    vectorised=simd and target.is_vector_cpu(),
                    openmp="omp parallel" in code, t_symbolic=t_sym, t_codegen=t2 - t1,
                    t_compile=t3 - t2, fallback_errors=errors, lb_method=update_rule.method)
        return func, info
    raise RuntimeError("no target could build the kernel: " + "; ".join(errors))


class Sim:
    def __init__(self, n):
        self.n = n
        self.dh = ps.create_data_handling((n, n, n), periodicity=True, default_target=Target.CPU,
                                          default_layout="fzyx", default_ghost_layers=1)
        self.dh.add_array("src", values_per_cell=27, dtype=np.float64, layout="fzyx", alignment=64)
        self.dh.add_array("dst", values_per_cell=27, dtype=np.float64, layout="fzyx", alignment=64)
        self.src = self.dh.cpu_arrays["src"]
        self.dst = self.dh.cpu_arrays["dst"]
        self.periodicity = None
        self.t_ghost = 0.0  # accumulated seconds spent in the periodic ghost-layer copy

    def attach(self, func, lb_method):
        self.func = func
        self.periodicity = LBMPeriodicityHandling(lb_method.stencil, self.dh, "src",
                                                  streaming_pattern="pull")

    def step(self, k, min_time=None):
        """Advance k steps; with min_time, keep going (k at least) until min_time seconds passed.
        Returns the list of per-step wall times."""
        src, dst, func, omega = self.src, self.dst, self.func, ARGS.omega
        clock = time.perf_counter
        tg = 0.0
        times = []
        t_start = clock()
        while len(times) < k or (min_time is not None and clock() - t_start < min_time):
            t0 = clock()
            self._ghost_copy(src)
            t1 = clock()
            func(src=src, dst=dst, omega=omega)
            src, dst = dst, src
            tg += t1 - t0
            times.append(clock() - t0)
        self.src, self.dst = src, dst
        self.t_ghost += tg
        return times

    def _ghost_copy(self, arr):
        # same as LBMPeriodicityHandling.__call__, but on whichever buffer is src right now
        # (the handler itself always copies dh.cpu_arrays['src'], which we swap by reference)
        for s, d in self.periodicity.comm_slices[0]:
            arr[d] = arr[s]


def aux_kernels(lb_method, sim):
    """init (equilibrium from rho,u) and getter (rho,u from pdfs) kernels, scalar target."""
    n = sim.n
    dh = ps.create_data_handling((n, n, n), periodicity=True, default_target=Target.CPU,
                                 default_layout="fzyx", default_ghost_layers=1)
    dh.add_array("rho", values_per_cell=1, layout="fzyx")
    dh.add_array("vel", values_per_cell=3, layout="fzyx")
    rho, vel = ps.fields("rho, vel(3): float64[3D]", layout="fzyx")
    pdf = SRC_F
    kc = CreateKernelConfig(target=Target.GenericCPU, default_dtype="float64", jit=JIT)
    init = ps.create_kernel(pdf_initialization_assignments(lb_method, rho.center, vel.center_vector,
                                                           pdf.center_vector), config=kc).compile()
    get = ps.create_kernel(macroscopic_values_getter(lb_method, rho, vel, pdf), config=kc).compile()
    return dh, init, get


def sanity(method_name, func, lb_method, n):
    """Taylor-Green vortex (x-y), u0=0.02: mass drift, finiteness, energy decay vs analytic."""
    sim = Sim(n)
    sim.attach(func, lb_method)
    dh, init, get = aux_kernels(lb_method, sim)
    rho = dh.cpu_arrays["rho"]
    vel = dh.cpu_arrays["vel"]
    k = 2 * np.pi / n
    x = (np.arange(n + 2) - 0.5)[:, None, None]  # interior cell i (1..n) centred at i-0.5
    y = (np.arange(n + 2) - 0.5)[None, :, None]
    u0 = 0.02
    rho[...] = 1.0
    vel[...] = 0.0
    vel[..., 0] = u0 * np.sin(k * x) * np.cos(k * y)
    vel[..., 1] = -u0 * np.cos(k * x) * np.sin(k * y)
    for a in (sim.src, sim.dst):
        a[...] = 0.0
    init(src=sim.src, rho=rho, vel=vel)

    def measure(arr):
        get(src=arr, rho=rho, vel=vel)
        inner = (slice(1, -1),) * 3
        # mass as sum(rho - 1) so that drift is not hidden by the rounding of sum(rho) ~ n^3
        return (math.fsum((rho[inner] - 1.0).ravel()),
                float((rho[inner] * (vel[inner] ** 2).sum(-1)).sum() * 0.5))

    m0, _ = measure(sim.src)
    # skip the initial transient (equilibrium-only initialisation has no non-equilibrium part),
    # then compare the energy decay over `steps` with exp(-2 nu |k|^2 t) for |u|, |k|^2 = 2 k^2
    sim.step(20)
    _, e0 = measure(sim.src)
    steps = 100
    sim.step(steps)
    m1, e1 = measure(sim.src)
    finite = bool(np.isfinite(sim.src).all())
    nu = (1.0 / ARGS.omega - 0.5) / 3.0
    e_expected = e0 * math.exp(-4.0 * nu * k * k * steps)  # |u| ~ exp(-2 nu k^2 t), E ~ |u|^2
    drift = abs(m1 - m0) / n ** 3  # mass drift per cell, relative to rho0 = 1
    ok = finite and drift < 1e-10 and abs((e1 / e0) / (e_expected / e0) - 1) < 0.01
    return dict(ok=ok, mass_drift=drift, finite=finite, energy_ratio=e1 / e0,
                energy_ratio_expected=e_expected / e0, steps=steps, n=n)


def benchmark_sim(func, lb_method):
    """The timed box: fluid at rest with a small random perturbation (values irrelevant for
    speed, but physical, so that no denormals or NaNs appear), warmed up."""
    sim = Sim(ARGS.n)
    sim.attach(func, lb_method)
    rng = np.random.default_rng(0)
    for a in (sim.src, sim.dst):
        a[...] = 0.0
    sim.src[1:-1, 1:-1, 1:-1, :] = 1e-5 * rng.standard_normal((ARGS.n,) * 3 + (27,))
    sim.step(ARGS.warmup)
    return sim


def serve(method_name):
    """Turn-taking server: the coordinator alternates bursts of ours and of this kernel, so
    both see the same machine speed (a VM's speed can drift 2x within seconds)."""
    func, info = build_lb_kernel(method_name)
    lb_method = info.pop("lb_method")
    san = sanity(method_name, func, lb_method, ARGS.sanity_n) if ARGS.sanity_n > 0 else None
    sim = benchmark_sim(func, lb_method)
    ready = dict(method=method_name, n=ARGS.n, threads=omp_threads(), vectorised=info["vectorised"],
                 target=info["target"], lbmpy_version=lbmpy.__version__, pystencils_version=ps.__version__,
                 fallback_errors=info["fallback_errors"], sanity=san)
    sim.t_ghost = 0.0
    turn_protocol.serve(sim.step, ready, lambda: {
        "finite_after_bench": bool(np.isfinite(sim.src[1:-1, 1:-1, 1:-1]).all()), "ghost_copy_s": sim.t_ghost})


def bench(method_name):
    func, info = build_lb_kernel(method_name)
    lb_method = info.pop("lb_method")
    sim = benchmark_sim(func, lb_method)
    # --steps auto: each repeat runs until >= --min-time seconds have passed (at least 5 steps);
    # --steps N: each repeat runs exactly N steps
    fixed = ARGS.steps != "auto"
    k = int(ARGS.steps) if fixed else 5
    runs, nsteps, step_times = [], [], []
    sim.t_ghost = 0.0
    load_before = os.getloadavg()[0]
    for _ in range(ARGS.repeat):
        t0 = time.perf_counter()
        st = sim.step(k, None if fixed else ARGS.min_time)
        runs.append(time.perf_counter() - t0)
        nsteps.append(len(st))
        step_times += st
    load_after = os.getloadavg()[0]
    cells = ARGS.n ** 3
    mlups_all = [cells * ns / t / 1e6 for ns, t in zip(nsteps, runs)]
    med = sorted(range(len(runs)), key=lambda i: mlups_all[i])[len(runs) // 2]  # median repeat
    steps, dt, mlups = nsteps[med], runs[med], mlups_all[med]
    ghost_frac = sim.t_ghost / sum(runs)
    mlups_step_median = cells / float(np.median(step_times)) / 1e6
    finite = bool(np.isfinite(sim.src[1:-1, 1:-1, 1:-1]).all())
    del sim
    san = sanity(method_name, func, lb_method, ARGS.sanity_n) if ARGS.sanity_n > 0 else None
    return dict(method=method_name, n=ARGS.n, threads=omp_threads(), mlups=mlups,
                vectorised=info["vectorised"], lbmpy_version=lbmpy.__version__,
                pystencils_version=ps.__version__, target=info["target"], openmp_in_code=info["openmp"],
                mlups_runs=mlups_all, mlups_best=max(mlups_all), mlups_step_median=mlups_step_median,
                steps=steps, seconds=dt,
                periodicity="ghost-layer copy (LBMPeriodicityHandling slices), timed",
                periodicity_time_fraction=ghost_frac,
                compressible=not ARGS.incompressible, omega=ARGS.omega,
                t_symbolic_s=info["t_symbolic"], t_codegen_s=info["t_codegen"],
                t_compile_s=info["t_compile"], fallback_errors=info["fallback_errors"],
                finite_after_bench=finite, sanity=san,
                loadavg_1min=[load_before, load_after], ncpu=os.cpu_count())


def main():
    if ARGS.serve:
        if ARGS.serve not in ("srt", "mrt"):
            sys.exit(f"--serve: unknown method {ARGS.serve!r} (srt, mrt)")
        serve(ARGS.serve)
        return
    methods = [m.strip().lower() for m in ARGS.methods.split(",") if m.strip()]
    for m in methods:
        if m not in ("srt", "mrt"):
            sys.exit(f"unknown method {m!r} (srt, mrt)")
    print(f"lbmpy {lbmpy.__version__}, pystencils {ps.__version__}, numpy {np.__version__}; "
          f"OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS', '<unset>')}, "
          f"omp_get_max_threads={omp_threads()}; "
          f"{'cold' if ARGS.cold else 'warm (cached)'} codegen", flush=True)
    results = []
    for m in methods:
        r = bench(m)
        results.append(r)
        for e in r["fallback_errors"]:
            print(f"  [{m}] fallback: {e}")
        s = r["sanity"]
        if s:
            print(f"  [{m}] sanity {'OK' if s['ok'] else 'FAIL'}: TGV {s['n']}^3 steps 20..{20 + s['steps']}: "
                  f"mass drift/cell {s['mass_drift']:.1e}, finite={s['finite']}, "
                  f"E/E0={s['energy_ratio']:.5f} (analytic {s['energy_ratio_expected']:.5f})", flush=True)
        runs = ", ".join(f"{x:.1f}" for x in r["mlups_runs"])
        if max(r["loadavg_1min"]) > (r["threads"] or 1) + 0.5:
            print(f"  [{m}] WARNING: 1-min load average {r['loadavg_1min'][0]:.1f}/{r['loadavg_1min'][1]:.1f} "
                  f"during timing on {r['ncpu']} CPUs: other processes were running, numbers are noisy")
        print(f"  [{m}] {r['mlups']:.1f} MLUPS (median of repeats [{runs}]; {r['steps']} steps in "
              f"{r['seconds']:.2f} s; from median step time {r['mlups_step_median']:.1f}), target "
              f"{r['target']}, symbolic {r['t_symbolic_s']:.1f} s + codegen {r['t_codegen_s']:.1f} s "
              f"+ compile {r['t_compile_s']:.1f} s; periodic ghost copy "
              f"{100 * r['periodicity_time_fraction']:.0f}% of timed loop", flush=True)
    print()
    hdr = (f"{'method':<6} {'n':>5} {'thr':>4} {'MLUPS':>8} {'best':>7} {'vec':>5} {'target':<11} "
           f"{'steps':>6} {'time_s':>7} {'gen+cc_s':>9}")
    print(hdr)
    print("-" * len(hdr))
    for r in results:
        gen = r["t_symbolic_s"] + r["t_codegen_s"] + r["t_compile_s"]
        print(f"{r['method']:<6} {r['n']:>5} {str(r['threads']):>4} {r['mlups']:>8.1f} {r['mlups_best']:>7.1f} "
              f"{str(r['vectorised']):>5} {r['target']:<11} {r['steps']:>6} {r['seconds']:>7.2f} {gen:>9.1f}")
    if ARGS.json:
        with open(ARGS.json, "w") as f:
            json.dump(results, f, indent=2)
        print(f"wrote {ARGS.json}")


if __name__ == "__main__":
    main()

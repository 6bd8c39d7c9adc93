"""Shared helpers for the D3Q27 fluid benchmarks in bench/.

* import of the compiled core (``core()``), thread control (``ensure_threads``,
  ``run_worker``: Kokkos/OpenMP fixes its thread count when the module is
  imported, so every thread count needs its own process);
* timing of a lattice (``time_lattice``) and a machine-load monitor
  (``LoadMonitor``: how many cores other processes used while we timed);
* output: ``print_table``, ``write_json`` (bench/results/<name>.json, with
  ``machine_info()``), ``pyplot()`` / ``save_figure`` (Agg backend, PNG).

Only the standard library is imported at module level, so this file can be
imported before OMP_NUM_THREADS is settled.
"""
import datetime
import json
import math
import os
import platform
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
BENCH = REPO / "bench"
RESULTS = BENCH / "results"
PYTHON = "/usr/bin/python3"  # Debian's python: numpy/matplotlib and the built module match it
PEER_PYTHON = REPO / "build" / "bench-venv" / "bin" / "python"

TIMING_ENV = {"OMP_PROC_BIND": "spread", "OMP_PLACES": "cores"}


# --------------------------------------------------------------------------- core / threads

# Environment variable naming a variant build (scripts/build_variant.sh) whose
# module core() imports instead of plugin/'s: how one benchmark run times builds.
VARIANT_BUILD_ENV = "ROCKSCOUR_BENCH_BUILD"


def variant_build_dir(name):
    """The directory of variant build ``name`` (scripts/build_variant.sh NAME ...,
    under $ROCKSCOUR_BUILD_DIR as the script puts it)."""
    return Path(os.environ.get("ROCKSCOUR_BUILD_DIR", REPO / "build")) / name


def core():
    """The compiled module rockscour._core: plugin/'s, or the variant build's named
    by $ROCKSCOUR_BENCH_BUILD (put on sys.path if needed)."""
    variant = os.environ.get(VARIANT_BUILD_ENV)
    plugin = str(variant_build_dir(variant) / "python") if variant else str(REPO / "plugin")
    if plugin not in sys.path:
        sys.path.insert(0, plugin)
    from rockscour import _core
    return _core


def bench_drivers():
    """The benchmark module rockscour._bench (timed C++ loops, not part of _core)."""
    core()
    from rockscour import _bench
    return _bench


def lbm_cases():
    core()
    from rockscour.validation import lbm_cases as cases
    return cases


def thread_counts(text):
    """Sorted distinct thread counts from a comma list (None: 1 and all CPUs)."""
    return sorted({int(t) for t in (text or f"1,{os.cpu_count() or 1}").split(",")})


def thread_env(threads, base=None):
    env = dict(os.environ if base is None else base)
    env["OMP_NUM_THREADS"] = str(int(threads))
    env.update(TIMING_ENV)
    return env


def ensure_threads(threads):
    """Make this process run with OMP_NUM_THREADS=threads (and the timing
    binding): if the environment differs, re-exec the same script with the same
    arguments under /usr/bin/python3. Must be called before core() is imported."""
    if threads is None:
        return
    if "rockscour._core" in sys.modules:
        raise RuntimeError("ensure_threads() must run before rockscour._core is imported")
    want = thread_env(threads)
    if all(os.environ.get(k) == want[k] for k in ["OMP_NUM_THREADS", *TIMING_ENV]):
        return
    sys.stdout.flush()
    sys.stderr.flush()
    os.execve(PYTHON, [PYTHON, os.path.abspath(sys.argv[0]), *sys.argv[1:]], want)


def start_run(name, args):
    """Common start of a single-process benchmark: thread environment (may
    re-exec), output paths, and the thread count in force.
    Returns (json_path, png_path, threads)."""
    ensure_threads(args.threads)
    json_path, png_path = out_paths(name, args.out, args.quick)
    return json_path, png_path, int(os.environ.get("OMP_NUM_THREADS", "0"))


def run_worker(script, args, threads, timeout=None, python=PYTHON, build=None):
    """Run ``python script *args --worker-json FILE`` with OMP_NUM_THREADS=threads
    (+ OMP_PROC_BIND=spread, OMP_PLACES=cores), on variant build ``build`` if given
    (core() imports its module); its stdout/stderr pass through.
    Returns the JSON the worker wrote to FILE. Raises RuntimeError on failure."""
    fd, path = tempfile.mkstemp(prefix="bench_worker_", suffix=".json")
    os.close(fd)
    try:
        cmd = [str(python), str(script), *map(str, args), "--worker-json", path]
        sys.stdout.flush()
        env = thread_env(threads)
        if build:
            if not (variant_build_dir(build) / "python" / "rockscour").is_dir():
                raise RuntimeError(f"variant build {build!r} missing: bash scripts/build_variant.sh {build} -D...")
            env[VARIANT_BUILD_ENV] = build
        else:
            env.pop(VARIANT_BUILD_ENV, None)
        proc = subprocess.run(cmd, env=env, timeout=timeout)
        if proc.returncode != 0:
            raise RuntimeError(f"worker failed (exit {proc.returncode}): {' '.join(cmd)}")
        with open(path) as f:
            return json.load(f)
    finally:
        os.unlink(path)


def run_json_command(cmd, threads, json_path, timeout=None):
    """Run an external command that writes JSON to json_path (e.g. the lbmpy peer)
    under the thread environment; returns (parsed JSON or None, error string or None)."""
    sys.stdout.flush()
    try:
        proc = subprocess.run([str(c) for c in cmd], env=thread_env(threads), timeout=timeout)
    except (OSError, subprocess.TimeoutExpired) as e:
        return None, f"{type(e).__name__}: {e}"
    if proc.returncode != 0:
        return None, f"exit status {proc.returncode}"
    try:
        with open(json_path) as f:
            return json.load(f), None
    except (OSError, ValueError) as e:
        return None, f"no JSON output: {e}"


class TurnServer:
    """A benchmark process that steps its own lattice on request, so that two codes can
    take turns in short bursts and see the same machine speed (on a shared VM it drifts
    by 2x within seconds: whole runs one after the other compare the moments, not the codes).

    The process runs turn_protocol.serve (stdout lines starting with "TURN "; the
    rest passes through): "TURN READY <json>" when warmed up, "TURN <seconds>" for
    each "run K", "TURN DONE <json>" after "quit"."""

    def __init__(self, cmd, threads, name, build=None, timeout=1800):
        env = thread_env(threads)
        env.pop(VARIANT_BUILD_ENV, None)
        if build:
            env[VARIANT_BUILD_ENV] = build
        self.name, self.timeout = name, timeout
        sys.stdout.flush()
        self.proc = subprocess.Popen([str(c) for c in cmd], env=env, stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, text=True, bufsize=1)
        self.ready = json.loads(self._reply("READY "))

    def _reply(self, prefix):
        for line in self.proc.stdout:
            if line.startswith("TURN " + prefix):
                return line[len("TURN " + prefix):].strip()
            if not line.startswith("TURN "):
                print(f"  [{self.name}] {line}", end="", flush=True)
        code = self.proc.wait(timeout=self.timeout)
        raise RuntimeError(f"{self.name}: process ended (exit {code}) before 'TURN {prefix.strip()}'")

    def run(self, steps):
        """Seconds for `steps` steps, timed inside the process."""
        self.proc.stdin.write(f"run {int(steps)}\n")
        self.proc.stdin.flush()
        return float(self._reply(""))

    def close(self):
        """Ends the process; returns its closing JSON."""
        self.proc.stdin.write("quit\n")
        self.proc.stdin.flush()
        done = json.loads(self._reply("DONE "))
        self.proc.wait(timeout=self.timeout)
        return done

    def kill(self):
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()


def take_turns(servers, cells, turns, burst_time, same_steps=False):
    """Alternate bursts of each server (the order flips every turn), each burst about
    burst_time seconds for the server's own speed (from one calibration burst), or with
    same_steps the same step count for all (the slowest's), for scenes whose cost changes
    as they evolve (a pile loosens).
    Returns per server {"mlups_median", "mlups_runs"} and, for the first server against
    each other one, the per-turn ratios of MLUPS ("ratio_median", quartiles, "ratios")."""
    steps = {}
    for s in servers:
        t = s.run(2) / 2
        steps[s.name] = max(1, round(burst_time / t))
    if same_steps:
        steps = dict.fromkeys(steps, min(steps.values()))
    mlups = {s.name: [] for s in servers}
    for k in range(turns):
        for s in (servers if k % 2 == 0 else servers[::-1]):
            mlups[s.name].append(cells * steps[s.name] / s.run(steps[s.name]) / 1e6)
    out = {s.name: {"steps_per_burst": steps[s.name], "mlups_runs": mlups[s.name],
                    "mlups_median": statistics.median(mlups[s.name])} for s in servers}
    first = servers[0].name
    for s in servers[1:]:
        ratios = [a / b for a, b in zip(mlups[first], mlups[s.name])]
        q = statistics.quantiles(ratios, n=4) if len(ratios) > 1 else ratios * 3
        out[f"{first}/{s.name}"] = {"ratios": ratios, "ratio_median": statistics.median(ratios),
                                    "ratio_quartiles": [q[0], q[2]]}
    return out


# --------------------------------------------------------------------------- machine state

def _proc_stat_busy():
    """(busy, total) jiffies over all CPUs from /proc/stat, or None."""
    try:
        with open("/proc/stat") as f:
            vals = [int(v) for v in f.readline().split()[1:]]
    except (OSError, ValueError):
        return None
    idle = vals[3] + (vals[4] if len(vals) > 4 else 0)  # idle + iowait
    total = sum(vals[:8])  # guest time is already inside user/nice
    return total - idle, total


class LoadMonitor:
    """Context manager: while timing, how busy were the CPUs with *other* work?

    other_cores = (all CPUs' busy time - this process's CPU time) / wall time,
    i.e. the average number of cores used by other processes. own_cpu_per_thread
    = this process's CPU time / (wall * threads): well below 1 means our threads
    were descheduled (or idle-waiting without spinning)."""

    MIN_WALL = 0.2  # seconds: shorter intervals report None (clock-tick resolution)

    def __init__(self, threads, children=False):
        self.threads = max(1, int(threads))
        self.children = children  # also count finished child processes as "own" (e.g. a peer run)
        self.hz = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100

    def __enter__(self):
        self.load0 = os.getloadavg()[0]
        self.stat0 = _proc_stat_busy()
        self.cpu0 = self._cpu()
        self.t0 = time.perf_counter()
        return self

    def __exit__(self, *exc):
        self.wall = time.perf_counter() - self.t0
        self.own = self._cpu() - self.cpu0
        self.load1 = os.getloadavg()[0]
        self.stat1 = _proc_stat_busy()
        return False

    def _cpu(self):
        t = os.times()
        return t.user + t.system + ((t.children_user + t.children_system) if self.children else 0.0)

    def result(self):
        other = None
        if self.stat0 and self.stat1 and self.wall > 0:
            busy = (self.stat1[0] - self.stat0[0]) / self.hz
            other = max(0.0, (busy - self.own) / self.wall)
        short = self.wall < self.MIN_WALL  # CPU times tick at 1/CLK_TCK (10 ms): too coarse
        return {"loadavg_1min": [round(self.load0, 2), round(self.load1, 2)],
                "other_cores": None if (other is None or short) else round(other, 3),
                "own_cpu_per_thread": None if short else round(self.own / (self.wall * self.threads), 3),
                "wall": round(self.wall, 4)}


def load_caveat(load, ncpu=None):
    """A warning string when other processes competed for the CPUs, else ''."""
    ncpu = ncpu or os.cpu_count() or 1
    msgs = []
    if load.get("other_cores") is not None and load["other_cores"] > 0.15:
        msgs.append(f"other processes used {load['other_cores']:.2f} of {ncpu} cores")
    if load.get("own_cpu_per_thread") is not None and load["own_cpu_per_thread"] < 0.85:
        msgs.append(f"own threads got {100 * load['own_cpu_per_thread']:.0f}% CPU")
    return "; ".join(msgs)


def l3_bytes():
    try:
        txt = Path("/sys/devices/system/cpu/cpu0/cache/index3/size").read_text().strip()
    except OSError:
        return None
    mult = {"K": 1024, "M": 1024 ** 2, "G": 1024 ** 3}.get(txt[-1:], 1)
    return int(txt.rstrip("KMG")) * mult


def _git(*args):
    try:
        return subprocess.run(["git", "-C", str(REPO), *args], capture_output=True, text=True,
                              timeout=10).stdout.strip()
    except (OSError, subprocess.TimeoutExpired):
        return ""


SIMD_FLAGS = ("sse4_2", "avx", "avx2", "fma", "avx512f", "avx512dq", "avx512bw", "avx512vl")


def cpu_simd_flags():
    """The vector-instruction flags of /proc/cpuinfo that decide the kernels' speed
    (AVX2 against AVX-512 machines differ 2.5x), in SIMD_FLAGS order."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("flags"):
                have = set(line.split(":", 1)[1].split())
                return [f for f in SIMD_FLAGS if f in have]
    except OSError:
        pass
    return []


def machine_info(with_core=True):
    cpu = platform.processor()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    info = {
        "date": datetime.datetime.now().isoformat(timespec="seconds"),
        "host": socket.gethostname(), "cpu": cpu, "cpu_simd_flags": cpu_simd_flags(),
        "ncpu": os.cpu_count(), "l3_bytes": l3_bytes(),
        "python": sys.version.split()[0],
        "git_commit": _git("rev-parse", "--short", "HEAD"),
        "git_dirty": bool(_git("status", "--porcelain", "--untracked-files=no", "--", "pkg", "plugin")),
        "omp": {k: os.environ.get(k) for k in ["OMP_NUM_THREADS", *TIMING_ENV]},
        "loadavg": list(os.getloadavg()),
    }
    if with_core:
        info["kokkos"] = dict(core().kokkos_info())
    info["core_module"] = core_module_info()
    return info


def core_module_info():
    """Path, size and mtime of the compiled module file (identifies the build that was
    timed: a rebuild while a benchmark runs shows up as different values per worker)."""
    import glob
    files = sorted(glob.glob(str(REPO / "plugin" / "rockscour" / "_core*.so")))
    if "rockscour._core" in sys.modules:
        files = [getattr(sys.modules["rockscour._core"], "__file__", files[0] if files else "")]
    if not files:
        return None
    try:
        st = os.stat(files[0])
    except OSError:
        return {"path": files[0]}
    return {"path": _rel(files[0]), "bytes": st.st_size,
            "mtime": datetime.datetime.fromtimestamp(st.st_mtime).isoformat(timespec="seconds")}


# --------------------------------------------------------------------------- timing

def finish_prefetch_tuning(lattice, step=None, most=64):
    """Step a lattice whose prefetch plan is on trial (prefetch='auto', first use
    on this CPU) until it has chosen, so no timed step runs a candidate; `step`
    (default lattice.step(1)) advances it, e.g. a coupling's advance(1).
    Returns the lattice's prefetch record (plan, origin, key, trials_s)."""
    record = getattr(lattice, "prefetch", None)
    while record is not None and record["origin"] == "tuning" and most > 0:
        (step or (lambda: lattice.step(1)))()
        most -= 1
        record = lattice.prefetch
    return record


def time_lattice(lattice, cells, min_time=2.0, warmup=2, repeat=1, max_steps=None):
    """Warm up, then time ``repeat`` runs, each of at least min_time seconds:
    N steps (estimated from one timed step), extended in further chunks until
    min_time has passed; later runs start from the previous run's step count.
    Returns dict(steps, seconds (median run), mlups (median run), mlups_runs, mlups_best)."""
    if warmup:
        lattice.step(warmup)
    finish_prefetch_tuning(lattice)
    t0 = time.perf_counter()
    lattice.step(1)
    t1 = time.perf_counter() - t0
    cap = max_steps or (1 << 40)
    steps = min(cap, max(1, math.ceil(1.05 * min_time / max(t1, 1e-9))))
    runs = []
    for _ in range(max(1, repeat)):
        t0 = time.perf_counter()
        lattice.step(steps)
        done = steps
        dt = time.perf_counter() - t0
        while dt < min_time and done < cap:
            extra = min(cap - done, max(1, math.ceil(1.05 * done * (min_time / max(dt, 1e-9) - 1))))
            lattice.step(extra)
            done += extra
            dt = time.perf_counter() - t0
        runs.append((done, dt))
        steps = done
    mlups = [cells * s / t / 1e6 for s, t in runs]
    order = sorted(range(len(runs)), key=lambda i: mlups[i])
    med = order[len(order) // 2]
    return {"steps": runs[med][0], "seconds": runs[med][1], "mlups": mlups[med],
            "mlups_runs": mlups, "mlups_best": max(mlups)}


# --------------------------------------------------------------------------- output

def fmt(value, spec=""):
    if value is None:
        return "-"
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    try:
        return format(value, spec)
    except (ValueError, TypeError):
        return str(value)


def print_table(rows, columns, title=None, file=None):
    """columns: list of (key or callable(row), header, format spec). Prints and returns the text."""
    cells = [[fmt(c[0](r) if callable(c[0]) else r.get(c[0]), c[2]) for c in columns] for r in rows]
    heads = [c[1] for c in columns]
    width = [max(len(h), *(len(row[i]) for row in cells)) if cells else len(h) for i, h in enumerate(heads)]
    left = [all(not _numeric(row[i]) for row in cells) for i in range(len(heads))]

    def line(vals):
        return "  ".join(v.ljust(w) if l else v.rjust(w) for v, w, l in zip(vals, width, left)).rstrip()

    out = []
    if title:
        out.append(title)
    out.append(line(heads))
    out.append("  ".join("-" * w for w in width))
    out.extend(line(r) for r in cells)
    text = "\n".join(out)
    print(text, file=file or sys.stdout, flush=True)
    return text


def _numeric(s):
    try:
        float(s.rstrip("%x"))
        return True
    except ValueError:
        return s == "-"


def write_json(name, payload, path=None):
    """Write payload (+ 'machine' info unless present) to bench/results/<name>.json."""
    path = Path(path) if path else RESULTS / f"{name}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    if isinstance(payload, dict) and "machine" not in payload:
        payload = {"benchmark": name, "machine": machine_info(with_core=False), **payload}
    with open(path, "w") as f:
        json.dump(payload, f, indent=2, default=_json_default)
        f.write("\n")
    print(f"wrote {_rel(path)}")
    return path


def write_worker_json(path, payload):
    with open(path, "w") as f:
        json.dump(payload, f, default=_json_default)


def _json_default(o):
    if hasattr(o, "item"):
        return o.item()
    if hasattr(o, "tolist"):
        return o.tolist()
    return str(o)


def _rel(path):
    try:
        return str(Path(path).resolve().relative_to(REPO))
    except ValueError:
        return str(path)


def pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def save_figure(fig, name, path=None):
    path = Path(path) if path else RESULTS / f"{name}.png"
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    print(f"wrote {_rel(path)}")
    return path


def variant_str(v):
    feats = [f for f in ("forcing", "les", "walls") if getattr(v, f)]
    return "+".join(feats) if feats else "none"


def add_common_args(parser, threads_default=None):
    parser.add_argument("--quick", action="store_true", help="small sizes for a smoke run (< 1 min)")
    parser.add_argument("--out", default=None,
                        help="output stem (default bench/results/<name>, or <name>_quick with --quick)")
    if threads_default is not False:
        parser.add_argument("--threads", type=int, default=threads_default,
                            help="OMP_NUM_THREADS for the run (re-executes in a fresh process); "
                                 "default: keep the environment's")
    parser.add_argument("--worker-json", default=None, help=argparse_suppress())
    return parser


def argparse_suppress():
    import argparse
    return argparse.SUPPRESS


def out_paths(name, out, quick=False):
    """(json path, png path) for --out stem, else bench/results/<name> (<name>_quick with
    --quick, so that smoke runs do not overwrite full-size results)."""
    stem = Path(out) if out else RESULTS / (f"{name}_quick" if quick else name)
    return stem.with_suffix(".json"), stem.with_suffix(".png")

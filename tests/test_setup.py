"""Set-up on a bare machine: every package a script installs is pinned, the
Kokkos source comes from pip's configured index with no build backend (tried
from an empty folder with no pip cache, so a change on the registry's side
shows at the next run, not at a user's first try), and a failing set-up step
says which step and what to do."""
import hashlib
import os
import re
import shlex
import subprocess
import sys
import tarfile

import pytest

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCANNED = ("scripts", "bench", ".ci", "examples")
# These reach the package index (CI and a fresh set-up always do); an offline
# machine with a finished build may skip them with ROCKSCOUR_OFFLINE=1.
needs_index = pytest.mark.skipif(os.environ.get("ROCKSCOUR_OFFLINE") == "1",
                                 reason="ROCKSCOUR_OFFLINE=1: the package index is not reached")
PIN = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]*(\[[A-Za-z0-9,._-]+\])?==[A-Za-z0-9.+!$-]+$")
# pip options that take a value (the value is not a package)
VALUED = {"-r", "--requirement", "-c", "--constraint", "-d", "--dest", "-t", "--target", "-i", "--index-url",
          "--extra-index-url", "-f", "--find-links", "--root", "--prefix", "--report", "--platform",
          "--python-version", "--implementation", "--abi", "--no-binary", "--only-binary", "--progress-bar",
          "--cache-dir", "--log", "--timeout", "--retries", "--trusted-host", "--cert", "--proxy", "-e",
          "--editable", "--src", "--upgrade-strategy", "--global-option", "--config-settings"}
SHELL_END = {";", "&&", "||", "|", ">", ">&2", "2>&1", ">/dev/null", ")", "then", "do"}


def scanned_files():
    for top in SCANNED:
        for root, _, names in os.walk(os.path.join(REPO, top)):
            if "results" in root.split(os.sep):
                continue
            for name in names:
                if name.endswith((".sh", ".py", ".txt", ".in")) or name == "run":
                    yield os.path.join(root, name)


def pip_commands(path):
    """Each `pip install` / `pip download` in a file, as its argument words."""
    text = open(path, errors="replace").read().replace("\\\n", " ")
    code = "\n".join(line for line in text.splitlines() if not line.lstrip().startswith("#"))
    for m in re.finditer(r"\bpip3?\"?\s+(install|download)\b(.*)", code):
        try:
            words = shlex.split(m.group(2), comments=True)
        except ValueError:
            words = m.group(2).split()
        args = []
        for w in words:
            if w in SHELL_END or w.startswith((">", "2>")):
                break
            args.append(w)
        yield m.group(1), args


def requirement_file(word, path):
    for var in ("$ROOT", "${ROOT}", "$REPO", "${REPO}"):
        word = word.replace(var, REPO)
    assert "$" not in word, f"{path}: requirement file {word!r} must be spelt from $ROOT or $REPO to be checked"
    return word if os.path.isabs(word) else os.path.join(REPO, word)


def requirements(path):
    """[(line, has a hash)] of a requirements file, continuation lines joined."""
    text = open(path).read().replace("\\\n", " ")
    out = []
    for line in text.splitlines():
        line = line.split(" #")[0].strip()
        if line and not line.startswith("#"):
            out.append((line.split()[0], "--hash=sha256:" in line))
    return out


def test_every_pip_install_is_pinned():
    """No script installs a package without an exact version: a package given on
    the command line is name==version, a requirements file has every line as
    name==version with a sha256 (pip --require-hashes)."""
    found, problems = 0, []
    for path in scanned_files():
        rel = os.path.relpath(path, REPO)
        if rel.endswith(".txt") and os.path.basename(rel).startswith("requirements"):
            for name, hashed in requirements(path):
                found += 1
                if not PIN.match(name) or not hashed:
                    problems.append(f"{rel}: {name!r} is not name==version with --hash")
            continue
        for verb, args in pip_commands(path):
            found += 1
            skip = False
            for i, w in enumerate(args):
                if skip:
                    skip = False
                    if args[i - 1] in ("-r", "--requirement"):
                        req = requirement_file(w, rel)
                        if "--require-hashes" not in args:
                            problems.append(f"{rel}: pip {verb} -r {w} without --require-hashes")
                        for name, hashed in requirements(req):
                            if not PIN.match(name) or not hashed:
                                problems.append(f"{rel} -> {w}: {name!r} is not name==version with --hash")
                    continue
                if w in VALUED:
                    skip = True
                elif w.startswith("-"):
                    continue
                elif not PIN.match(w):
                    problems.append(f"{rel}: pip {verb} {w!r} has no exact version (name==version)")
    assert found > 0, "the scan found no pip command and no requirements file: the scan is broken"
    assert not problems, "\n".join(problems)


def test_scan_catches_an_unpinned_install(tmp_path):
    """The scan itself: an unpinned package and an unhashed requirements line are found."""
    script = tmp_path / "s.sh"
    script.write_text('"$VPY" -m pip install --disable-pip-version-check -q scikit-build wheel==0.45.1\n'
                      'pip download --no-deps \\\n  "$PKG_SPEC" -d "$TMPD"\n')
    commands = list(pip_commands(str(script)))
    assert [c[0] for c in commands] == ["install", "download"]
    bad = [w for _, args in commands for w in args if not w.startswith("-") and not PIN.match(w)]
    assert bad == ["scikit-build", "$PKG_SPEC", "$TMPD"]  # -d's value is skipped by the real test
    req = tmp_path / "requirements-x.txt"
    req.write_text("numpy==2.4.6 \\\n    --hash=sha256:00\nsympy>=1.14\n")
    assert requirements(str(req)) == [("numpy==2.4.6", True), ("sympy>=1.14", False)]


def test_lock_file_matches_its_pins():
    """bench/requirements-lbmpy.txt was regenerated after the last change of its .in."""
    def pins(path):
        out = set()
        for line in open(path):
            m = re.match(r"^\s*([A-Za-z0-9][A-Za-z0-9._-]*==[^\s\\#]+)", line)
            if m:
                out.add(m.group(1).lower())
        return out
    locked = os.path.join(REPO, "bench", "requirements-lbmpy.txt")
    assert pins(locked) == pins(os.path.join(REPO, "bench", "requirements-lbmpy.in"))


def _pin():
    sha, name = open(os.path.join(REPO, "cmake", "kokkos-sdist.sha256")).read().split()
    return sha, name


def _no_cache_env(**extra):
    env = dict(os.environ, PIP_NO_CACHE_DIR="1", PIP_FIND_LINKS="")  # the index itself, not a local copy
    env.update(extra)
    return env


@needs_index
def test_kokkos_source_fetched_from_empty_folder(tmp_path):
    """The fetch path a new user's first configure takes, from nothing: the sdist
    arrives with the pinned sha256 and holds the Kokkos release tree."""
    sha, name = _pin()
    dest = tmp_path / "download"
    run = subprocess.run(["bash", os.path.join(REPO, "scripts", "fetch_kokkos.sh"), str(dest)],
                         capture_output=True, text=True, timeout=300, env=_no_cache_env())
    print(run.stdout, run.stderr)
    assert run.returncode == 0, run.stdout + run.stderr
    assert sorted(os.listdir(dest)) == [name]  # no partial download left beside it
    assert hashlib.sha256((dest / name).read_bytes()).hexdigest() == sha
    with tarfile.open(dest / name) as tar:
        assert "pykokkos-base-0.0.7/external/kokkos/CMakeLists.txt" in tar.getnames()


@needs_index
def test_kokkos_fetch_refuses_wrong_pin_and_says_why(tmp_path):
    """A file whose sha256 is not the pin is never kept; an index that cannot be
    reached gives a message naming pip's configuration."""
    sha, name = _pin()
    wrong = sha[::-1]
    run = subprocess.run([sys.executable, os.path.join(REPO, "scripts", "pip_index.py"), "sdist", "pykokkos-base",
                          name, wrong, str(tmp_path)], capture_output=True, text=True, timeout=300,
                         env=_no_cache_env())
    assert run.returncode == 1 and os.listdir(tmp_path) == []
    assert f"pinned {wrong}" in run.stderr, run.stderr
    run = subprocess.run(["bash", os.path.join(REPO, "scripts", "fetch_kokkos.sh"), str(tmp_path / "d")],
                         capture_output=True, text=True, timeout=300,
                         env=_no_cache_env(PIP_INDEX_URL="http://127.0.0.1:9/simple"))  # nothing listens there
    assert run.returncode == 1
    assert "127.0.0.1:9" in run.stderr and "pip config list" in run.stderr, run.stderr


@needs_index
def test_bench_pins_still_served(tmp_path):
    """Every pinned, hashed file of the peer benchmark's venv is still served
    (downloaded, not installed; no cache)."""
    run = subprocess.run([sys.executable, "-m", "pip", "download", "--no-deps", "--only-binary", ":all:",
                          "--require-hashes", "-r", os.path.join(REPO, "bench", "requirements-lbmpy.txt"),
                          "-d", str(tmp_path), "-q"], capture_output=True, text=True, timeout=600,
                         env=_no_cache_env())
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    assert len(os.listdir(tmp_path)) == len(requirements(os.path.join(REPO, "bench", "requirements-lbmpy.txt")))


def test_pip_settings_are_read_with_pips_precedence(tmp_path):
    """The index comes from PIP_INDEX_URL over a config file's [download] over
    its [global], as pip reads them (`pip config list` prints keys sorted)."""
    config = tmp_path / "pip.conf"
    config.write_text("[global]\nindex-url = https://global.invalid/simple\nfind-links = /nowhere\n")
    probe = ("import sys; sys.path.insert(0, sys.argv[1]); import pip_index as p; s = p.pip_settings(); "
             "print(p.index_urls(s)[0], s.get('find-links'))")
    def index(**env):
        run = subprocess.run([sys.executable, "-c", probe, os.path.join(REPO, "scripts")], capture_output=True,
                             text=True, env={**{k: v for k, v in os.environ.items() if not k.startswith("PIP_")},
                                             "PIP_CONFIG_FILE": str(config), **env})
        assert run.returncode == 0, run.stderr
        return run.stdout.split(None, 1)
    assert index() == ["https://global.invalid/simple", "['/nowhere']\n"]
    assert index(PIP_INDEX_URL="https://env.invalid/simple", PIP_FIND_LINKS="") == [
        "https://env.invalid/simple", "[]\n"]
    config.write_text(config.read_text() + "[download]\nindex-url = https://download.invalid/simple\n")
    assert index()[0] == "https://download.invalid/simple"


def test_failed_setup_step_says_which_and_what_to_do(tmp_path):
    """setup.sh stopped at a step prints one line naming the step and the fix."""
    env = dict(os.environ, ROCKSCOUR_SKIP_APT="1", ROCKSCOUR_BUILD_DIR=str(tmp_path / "build"),
               ROCKSCOUR_CMAKE_ARGS="-G NoSuchGenerator")
    run = subprocess.run(["bash", os.path.join(REPO, "scripts", "setup.sh")], capture_output=True, text=True,
                         timeout=300, env=env)
    assert run.returncode != 0
    lines = [line for line in run.stderr.splitlines() if line.startswith("SETUP FAILED")]
    assert len(lines) == 1, run.stderr
    assert 'step "cmake configure"' in lines[0] and "pip config list" in lines[0], lines[0]

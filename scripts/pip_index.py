#!/usr/bin/python3
"""Files of a package straight from the index pip is configured to use.

No build backend, no venv, no pip cache: the file list comes from the index's
simple API (PEP 691 JSON, or PEP 503 HTML), the file is downloaded and its
sha256 checked against a pin before it is moved into place. The index, extra
indexes, local find-links folders, CA bundle, proxy and time-out are pip's own
settings (`pip config list`, PIP_* variables), so no host is named here.

  pip_index.py sdist PROJECT FILENAME SHA256 DESTDIR
      put FILENAME (an sdist of PROJECT) into DESTDIR, checked against SHA256
  pip_index.py lock REQUIREMENTS_IN REQUIREMENTS_TXT
      write REQUIREMENTS_TXT: each `name==version` of REQUIREMENTS_IN with the
      sha256 of every file the index serves for it (for pip --require-hashes)
"""
import hashlib
import html.parser
import json
import os
import re
import shutil
import ssl
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.parse
import urllib.request

PYTHON = sys.executable
ATTEMPTS = 3


class IndexFailure(RuntimeError):
    pass


def pip_settings():
    """pip's effective settings as {option: [values]}, as its download command reads
    them: the environment (PIP_*) over the [download] section over [global]
    (`pip config list` has already merged the files, later files winning, and
    prints its keys sorted, not in precedence)."""
    out = subprocess.run([PYTHON, "-m", "pip", "config", "list"], capture_output=True, text=True)
    by_section = {}
    for line in out.stdout.splitlines():
        m = re.match(r"""^([^.=]*)\.([\w-]+)=(['"])(.*)\3$""", line.strip())
        if m:
            section, option, _, value = m.groups()
            by_section.setdefault(section, {})[option] = value
    settings = {}
    for section in ("global", "download", ":env:"):  # lowest precedence first
        for option, value in by_section.get(section, {}).items():
            settings[option] = value.split() if option in ("extra-index-url", "find-links") else [value]
    return settings


def default_index():
    # pip's own default, so that no host is written in this project
    from pip._internal.models.index import PyPI
    return PyPI.simple_url


def index_urls(settings):
    if "no-index" in settings and settings["no-index"][0].lower() in ("1", "true", "yes", "on"):
        return []
    return (settings.get("index-url") or [default_index()]) + settings.get("extra-index-url", [])


def opener(settings):
    cafile = (settings.get("cert") or [None])[0]
    context = ssl.create_default_context(cafile=cafile) if cafile else ssl.create_default_context()
    handlers = [urllib.request.HTTPSHandler(context=context)]
    proxy = (settings.get("proxy") or [None])[0]
    if proxy:
        handlers.append(urllib.request.ProxyHandler({"http": proxy, "https": proxy}))
    return urllib.request.build_opener(*handlers)


def timeout(settings):
    return float((settings.get("timeout") or settings.get("default-timeout") or ["60"])[0])


class _Links(html.parser.HTMLParser):
    def __init__(self, base):
        super().__init__()
        self.base, self.files = base, []

    def handle_starttag(self, tag, attrs):
        href = dict(attrs).get("href") if tag == "a" else None
        if href:
            url = urllib.parse.urljoin(self.base, href)
            name = urllib.parse.unquote(urllib.parse.urlsplit(url).path.rsplit("/", 1)[-1])
            frag = urllib.parse.urlsplit(url).fragment
            sha = frag[len("sha256="):] if frag.startswith("sha256=") else None
            self.files.append({"filename": name, "url": url.split("#")[0], "sha256": sha})


def _retry(what, fn):
    for attempt in range(1, ATTEMPTS + 1):
        try:
            return fn()
        except (urllib.error.URLError, OSError, ValueError) as e:  # ValueError: a malformed URL
            client_error = isinstance(e, ValueError) or isinstance(e, urllib.error.HTTPError) and 400 <= e.code < 500
            if attempt == ATTEMPTS or client_error:  # a 404 stays a 404
                raise IndexFailure(f"{what}: {e}") from e
            time.sleep(attempt)


def project_files(index, project, settings):
    """[{filename, url, sha256}] of PROJECT on INDEX."""
    base = index.rstrip("/") + "/" + canonical(project) + "/"
    request = urllib.request.Request(base, headers={
        "Accept": "application/vnd.pypi.simple.v1+json, text/html;q=0.1"})

    def get():
        with opener(settings).open(request, timeout=timeout(settings)) as r:
            return r.headers.get("Content-Type", ""), r.read(), r.geturl()
    kind, body, base = _retry(f"listing {base}", get)  # links are relative to where a redirect led
    if "json" in kind:
        return [{"filename": f["filename"], "url": urllib.parse.urljoin(base, f["url"]),
                 "sha256": f.get("hashes", {}).get("sha256")} for f in json.loads(body)["files"]]
    links = _Links(base)
    links.feed(body.decode("utf-8", "replace"))
    return links.files


def canonical(name):
    return re.sub(r"[-_.]+", "-", name).lower()


def release_of(filename):
    """(canonical project name, version) of a wheel (name-version-tags.whl)
    or sdist (name-version.tar.gz) file name; None for anything else."""
    if filename.endswith(".whl"):
        name, version = filename[:-len(".whl")].split("-")[:2]
    elif filename.endswith((".tar.gz", ".zip")):
        name, _, version = filename[:-len(".tar.gz" if filename.endswith(".tar.gz") else ".zip")].rpartition("-")
    else:
        return None
    return canonical(name), version


def sha256_of(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def download(url, dest, sha256, settings):
    """Download URL to DEST only if its content has SHA256."""
    fd, tmp = tempfile.mkstemp(dir=os.path.dirname(dest), prefix=".part-")
    os.close(fd)
    try:
        def get():
            with opener(settings).open(url, timeout=timeout(settings)) as r, open(tmp, "wb") as f:
                shutil.copyfileobj(r, f)
        _retry(f"downloading {url}", get)
        got = sha256_of(tmp)
        if got != sha256:
            raise IndexFailure(f"{url}: sha256 {got}, pinned {sha256} (not the pinned file)")
        os.chmod(tmp, 0o644)
        os.replace(tmp, dest)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def fetch_sdist(project, filename, sha256, destdir):
    settings = pip_settings()
    dest = os.path.join(destdir, filename)
    os.makedirs(destdir, exist_ok=True)
    for folder in settings.get("find-links", []):   # local folders pip would look in first
        candidate = os.path.join(folder, filename)
        if os.path.isfile(candidate) and sha256_of(candidate) == sha256:
            shutil.copyfile(candidate, dest)
            return f"copied from find-links folder {folder}"
    problems = []
    for index in index_urls(settings):
        try:
            files = project_files(index, project, settings)
        except IndexFailure as e:
            problems.append(str(e))
            continue
        # sdist names are normalised differently by different tools (pykokkos-base / pykokkos_base)
        matches = [f for f in files if canonical(f["filename"]) == canonical(filename)]
        if not matches:
            problems.append(f"{index}: no file {filename} among {len(files)} files of {project}")
        for f in matches:
            if f["sha256"] and f["sha256"] != sha256:
                problems.append(f"{index}: {f['filename']} has sha256 {f['sha256']}, pinned {sha256}")
                continue
            try:
                download(f["url"], dest, sha256, settings)
                return f"downloaded from {index}"
            except IndexFailure as e:
                problems.append(str(e))
    if not problems:
        problems.append("pip is configured with no index (no-index) and no find-links folder holds it")
    raise IndexFailure("; ".join(problems))


def lock(requirements_in, requirements_txt):
    settings = pip_settings()
    out = [f"# generated by scripts/pip_index.py lock {os.path.basename(requirements_in)} "
           f"{os.path.basename(requirements_txt)}: do not edit, edit {os.path.basename(requirements_in)}"]
    for line in open(requirements_in):
        line = line.split("#")[0].strip()
        if not line:
            continue
        m = re.fullmatch(r"([A-Za-z0-9][A-Za-z0-9._-]*)==([A-Za-z0-9.+!-]+)", line)
        if not m:
            raise IndexFailure(f"{requirements_in}: '{line}' is not pinned as name==version")
        name, version = m.groups()
        indexes = index_urls(settings)
        if not indexes:
            raise IndexFailure("pip is configured with no index (no-index): nothing to lock against")
        files = project_files(indexes[0], name, settings)
        hashes = sorted({f["sha256"] for f in files
                         if f["sha256"] and release_of(f["filename"]) == (canonical(name), version)})
        if not hashes:
            raise IndexFailure(f"{name}=={version}: the index serves no file for it")
        out.append(f"{name}=={version} \\")
        out += [f"    --hash=sha256:{h}" + (" \\" if i + 1 < len(hashes) else "") for i, h in enumerate(hashes)]
    with open(requirements_txt, "w") as f:
        f.write("\n".join(out) + "\n")


def main(argv):
    try:
        if len(argv) == 6 and argv[1] == "sdist":
            print(fetch_sdist(*argv[2:]))
        elif len(argv) == 4 and argv[1] == "lock":
            lock(argv[2], argv[3])
        else:
            print(__doc__, file=sys.stderr)
            return 2
    except IndexFailure as e:
        print(f"pip_index: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))

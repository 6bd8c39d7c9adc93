"""The layers of pkg/ (docs/architecture.md) are enforced by the build: each
CMake target compiles with an include root that holds only the layers it may
use, so a source of pkg/lbm that includes pkg/dem does not compile. Checked
here by compiling one-line sources with each layer's real compile command
(build/compile_commands.json)."""
import json
import os
import shlex
import subprocess

import pytest

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BUILD = os.environ.get("ROCKSCOUR_BUILD_DIR", os.path.join(REPO, "build"))

# A light header of each layer, and which layers each layer may include.
HEADER = {"common": "pkg/common/Divide.hpp", "lbm": "pkg/lbm/D3Q27.hpp",
          "dem": "pkg/dem/BlockMaterial.hpp", "coupling": "pkg/coupling/SolidCoverage.hpp"}
MAY_USE = {"common": {"common"}, "lbm": {"common", "lbm"}, "dem": {"common", "dem"},
           "coupling": {"common", "lbm", "dem", "coupling"}}


def compile_command(layer):
    """The build's command for one source of `layer`, as an argument list."""
    path = os.path.join(BUILD, "compile_commands.json")
    assert os.path.exists(path), f"{path} missing: configure the build (scripts/setup.sh) first"
    with open(path) as f:
        entries = json.load(f)
    folder = os.path.join(REPO, "pkg", layer) + os.sep
    for e in entries:
        if os.path.realpath(e["file"]).startswith(os.path.realpath(folder)):
            return e, shlex.split(e["command"]) if "command" in e else e["arguments"]
    raise AssertionError(f"no source of pkg/{layer} in {path}")


def compiles(layer, header, tmp_path):
    entry, args = compile_command(layer)
    source = tmp_path / f"probe_{layer}.cpp"
    source.write_text(f'#include "{header}"\nint main() {{ return 0; }}\n')
    out, skip = [], False
    for a in args:  # the same flags, this source, syntax only
        if skip:
            skip = False
        elif a in ("-o", "-c"):
            skip = a == "-o"
        elif a.startswith("-M") or os.path.realpath(os.path.join(entry["directory"], a)) == os.path.realpath(entry["file"]):
            skip = a in ("-MF", "-MT", "-MQ")
        else:
            out.append(a)
    run = subprocess.run(out + ["-fsyntax-only", str(source)], cwd=entry["directory"], capture_output=True, text=True)
    return run.returncode == 0, run.stderr


@pytest.mark.parametrize("layer", sorted(MAY_USE))
def test_each_layer_sees_only_the_layers_it_may_use(layer, tmp_path):
    for other, header in HEADER.items():
        ok, errors = compiles(layer, header, tmp_path)
        allowed = other in MAY_USE[layer]
        print(f"pkg/{layer} including {header}: {'compiles' if ok else 'refused'} (allowed: {allowed})")
        if allowed:
            assert ok, errors[-2000:]
        else:
            assert not ok and header in errors and "No such file" in errors, errors[-2000:]

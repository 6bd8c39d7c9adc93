"""Checkpoints: save a run and go on from it later, in another process, bitwise
as if it had never stopped.

One HDF5 file (Debian's h5py) holds a format name and version, one group per
part (``fluid``, ``blocks``) with its arrays and a JSON description, and a
SHA-256 digest of every array and description, checked on load: a
truncated, corrupted or foreign file is refused, naming what is wrong. A file
is written to a temporary name beside the target and renamed over it once
complete (``os.replace``, atomic on POSIX), so a process killed while writing
leaves the last good checkpoint in place.

    from rockscour import checkpoint
    checkpoint.save("run.h5", fluid=fluid, blocks=system)
    ...                                   # in a new process, after rebuilding the blocks:
    saved = checkpoint.load("run.h5", blocks=system)
    fluid = saved.fluid                   # a new Fluid, at the saved step

The fluid is rebuilt from the parameters it was made with (inlets, probes and
statistics included); a block system is restored into one the script has
built the same way (same shapes, materials and blocks in the same order),
since shapes are inputs, not state: a system that differs is refused, naming
the block or shape.
"""
import hashlib
import json
import os
import tempfile

import numpy as np

FORMAT = "rockscour-checkpoint"
VERSION = 1


class CheckpointError(ValueError):
    """A checkpoint could not be written or read back: the message says what and why."""


# -- the file ---------------------------------------------------------------------
def _h5py():
    try:
        import h5py
    except ImportError as e:  # pragma: no cover - setup.sh installs python3-h5py
        raise CheckpointError("checkpoints need h5py (Debian: apt install python3-h5py; "
                              "scripts/setup.sh installs it)") from e
    return h5py


def _digest(array):
    a = np.ascontiguousarray(array)
    h = hashlib.sha256(f"{a.dtype.str}{a.shape}".encode())
    h.update(a.view(np.uint8).reshape(-1) if a.size else b"")
    return h.hexdigest()


def _description(meta):
    return np.frombuffer(json.dumps(meta, sort_keys=True).encode(), dtype=np.uint8)


def write(path, parts):
    """Write ``parts`` {name: (arrays {name: ndarray}, meta JSON-able dict)} to
    ``path`` atomically (temporary file, fsync, rename)."""
    h5py = _h5py()
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    try:
        handle, temporary = tempfile.mkstemp(dir=folder, prefix=f".{os.path.basename(path)}.", suffix=".partial")
        os.close(handle)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(temporary, 0o666 & ~umask)  # mkstemp's 0600 would make the checkpoint unreadable to the group
    except OSError as e:
        raise CheckpointError(f"checkpoint {path!r} cannot be written in {folder!r}: {e.strerror}") from None
    digests = {}
    try:
        with h5py.File(temporary, "w") as f:
            f.attrs["format"] = FORMAT
            f.attrs["version"] = VERSION
            for part, (arrays, meta) in parts.items():
                group = f.create_group(part)
                for name, array in {**arrays, "description": _description(meta)}.items():
                    array = np.ascontiguousarray(array)
                    group.create_dataset(name, data=array)
                    digests[f"{part}/{name}"] = _digest(array)
            f.attrs["digests"] = json.dumps(digests, sort_keys=True)
        with open(temporary, "rb+") as handle:
            os.fsync(handle.fileno())
        os.replace(temporary, path)
        directory = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(directory)
        finally:
            os.close(directory)
    except BaseException as e:
        if os.path.exists(temporary):
            os.remove(temporary)
        if isinstance(e, OSError):  # disk full, permissions...: named by the checkpoint, not the temporary file
            raise CheckpointError(f"checkpoint {path!r} could not be written: {e}") from None
        raise
    return path


def read(path):
    """{part: (arrays, meta)} of a checkpoint, every digest checked."""
    h5py = _h5py()
    path = os.fspath(path)
    if not os.path.exists(path):
        raise CheckpointError(f"checkpoint {path!r} does not exist")
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        raise CheckpointError(f"checkpoint {path!r} is not a readable HDF5 file (truncated, or not a "
                              f"checkpoint): {e}") from None
    with f:
        found = f.attrs.get("format")
        if found != FORMAT:
            raise CheckpointError(f"{path!r} is not a rockscour checkpoint (format {found!r}, expected {FORMAT!r})")
        version = int(f.attrs.get("version", -1))
        if version != VERSION:
            raise CheckpointError(f"checkpoint {path!r} has format version {version}; this rockscour reads "
                                  f"version {VERSION} only")
        try:
            digests = json.loads(f.attrs["digests"])
        except (KeyError, ValueError):
            raise CheckpointError(f"checkpoint {path!r}: its table of digests is missing or damaged") from None
        parts = {}
        seen = set()
        try:
            for part, group in f.items():
                arrays = {}
                for name, dataset in group.items():
                    key = f"{part}/{name}"
                    array = dataset[()]
                    if key not in digests:
                        raise CheckpointError(f"checkpoint {path!r}: '{key}' is not in its table of digests")
                    if _digest(array) != digests[key]:
                        raise CheckpointError(f"checkpoint {path!r} is corrupted: '{key}' does not match its "
                                              f"SHA-256 digest")
                    arrays[name] = array
                    seen.add(key)
                meta = json.loads(arrays.pop("description").tobytes().decode())
                parts[part] = (arrays, meta)
        except CheckpointError:
            raise
        except (OSError, KeyError, ValueError) as e:
            raise CheckpointError(f"checkpoint {path!r} could not be read (truncated or damaged): {e}") from None
        missing = sorted(set(digests) - seen)
        if missing:
            raise CheckpointError(f"checkpoint {path!r} is incomplete: {', '.join(missing[:5])} missing")
    return parts


# -- what goes in -----------------------------------------------------------------
def _jsonable(value):
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    if hasattr(value, "__len__") and hasattr(value, "__getitem__"):  # YADE's Vector3 and the like
        return [_jsonable(value[k]) for k in range(len(value))]
    raise CheckpointError(f"cannot save {value!r} ({type(value).__name__}) in a checkpoint")


def fluid_part(fluid):
    """(arrays, meta) of a Fluid: how it was built, and its state now."""
    from .inlets import FACES, Circle, Ellipse, Inlet
    values, spelling, owner = fluid._construction
    lattice = fluid.lattice
    lattice.check_divergence()  # a blow-up not read yet (divergence_check_every > 1) is not saved
    arrays = {"populations": lattice.populations(True)}
    if fluid.settings.les:
        arrays["les_velocity"] = lattice.les_velocity()
    solid = lattice.cell_kinds() == 2  # (empty when the scene has no walls or solid cells)
    if solid.any():  # else set_solid would classify the cells for nothing
        arrays["solid"] = solid.astype(np.uint8)
    boundaries = {}
    for face, rule in (values.get("boundaries") or {}).items():
        if not isinstance(rule, Inlet):
            boundaries[face] = {"rule": _jsonable(rule)}
            continue
        patch = rule.patch
        if patch is None:
            patch_meta = None
        elif isinstance(patch, Circle):
            patch_meta = {"kind": "circle", "centre": list(patch.centre), "radius": patch.radii[0]}
        elif isinstance(patch, Ellipse):
            patch_meta = {"kind": "ellipse", "centre": list(patch.centre), "radii": list(patch.radii)}
        else:
            patch_meta = {"kind": "rectangle", "lo": list(patch.lo), "hi": list(patch.hi)}
        profile = rule.profile
        if not isinstance(profile, str):  # a callable or an array: the velocities it gave the face cells
            arrays[f"inlet_profile_{face}"] = rule.face_velocity(fluid, face)[0]
            profile = None
        fluctuation = lattice.inflow_fluctuation(FACES.index(face))
        if fluctuation.size:
            arrays[f"inlet_fluctuation_{face}"] = fluctuation
        boundaries[face] = {"inlet": {
            "velocity": list(rule.velocity), "patch": patch_meta, "profile": profile,
            "exponent": rule.exponent, "outside": _jsonable(rule.outside), "turbulence": rule.turbulence,
            "correlation_time": rule.correlation_time, "ramp_time": rule.ramp_time,
            "amplitude": None if rule.amplitude is None else [list(map(float, a)) for a in rule.amplitude],
            "seed": rule.seed}}
    samplers = []
    for k, sampler in enumerate(fluid.samplers):
        core = sampler.core
        if hasattr(core, "squares"):
            arrays[f"statistics_{k}_mean"] = core.mean()
            arrays[f"statistics_{k}_squares"] = core.squares()
            samplers.append({"kind": "statistics", "every": core.every, "fused": core.fused,
                             "vtk": fluid.statistics_sampler is sampler, "samples": core.samples,
                             "first_step": core.first_step, "last_step": core.last_step})
        else:
            arrays[f"probe_{k}_points"] = sampler.points
            arrays[f"probe_{k}_steps"] = np.asarray(core.steps, np.int64)
            arrays[f"probe_{k}_records"] = core.records
            samplers.append({"kind": "probe", "every": core.every, "name": sampler.name,
                             "grid_shape": _jsonable(getattr(sampler, "grid_shape", None))})
    plain = {k: v for k, v in values.items() if k != "boundaries"}
    meta = {"values": _jsonable(plain), "boundaries": boundaries, "spelling": spelling, "owner": owner,
            "steps": int(lattice.steps), "shape": list(fluid.shape), "samplers": samplers}
    return arrays, meta


def restore_fluid(arrays, meta):
    """A new Fluid from fluid_part's (arrays, meta), at the saved step."""
    from .fluid import Fluid
    from .inlets import FACES, Circle, Ellipse, Inlet, Rectangle
    from .probes import Probe
    boundaries = {}
    for face, entry in meta["boundaries"].items():
        if "rule" in entry:
            rule = entry["rule"]
            boundaries[face] = tuple(rule) if isinstance(rule, list) else rule
            continue
        d = dict(entry["inlet"])
        patch = d.pop("patch")
        if patch is not None:
            patch = dict(patch)
            patch = {"circle": Circle, "ellipse": Ellipse, "rectangle": Rectangle}[patch.pop("kind")](**patch)
        if d["profile"] is None:
            d["profile"] = arrays[f"inlet_profile_{face}"]
        if isinstance(d["outside"], list):
            d["outside"] = tuple(d["outside"])
        if d["amplitude"] is not None:
            d["amplitude"] = tuple(np.array(a) for a in d["amplitude"])
        boundaries[face] = Inlet(patch=patch, **d)
    values = dict(meta["values"], boundaries=boundaries)
    fluid = Fluid.from_parameters(values, meta["spelling"], meta["owner"])
    if list(fluid.shape) != meta["shape"]:
        raise CheckpointError(f"the fluid rebuilt from the checkpoint has shape {fluid.shape}, saved {meta['shape']}")
    if "solid" in arrays:
        fluid.set_solid(arrays["solid"].astype(bool))
    lattice = fluid.lattice
    lattice.set_populations(arrays["populations"], meta["steps"], True,
                            arrays["les_velocity"] if "les_velocity" in arrays else None)
    for face in boundaries:
        saved = arrays.get(f"inlet_fluctuation_{face}")
        if saved is not None:
            lattice.set_inflow_fluctuation(FACES.index(face), saved)
    for k, s in enumerate(meta["samplers"]):
        if s["kind"] == "statistics":
            stats = fluid.statistics(s["every"], vtk=s["vtk"], fused=s["fused"])
            stats.core.restore(arrays[f"statistics_{k}_mean"], arrays[f"statistics_{k}_squares"], s["samples"],
                               s["first_step"], s["last_step"])
        else:
            probe = Probe(fluid, arrays[f"probe_{k}_points"], s["every"], s["name"])
            if s["grid_shape"] is not None:
                probe.grid_shape = tuple(s["grid_shape"])
            probe.core.restore(arrays[f"probe_{k}_steps"], arrays[f"probe_{k}_records"])
    return fluid


def blocks_part(system):
    state = system.state()
    arrays = {key.replace("/", "_", 1): value for key, value in state.items()}
    return arrays, {"keys": sorted(state)}


def restore_blocks(system, arrays, meta):
    state = {key: arrays[key.replace("/", "_", 1)] for key in meta["keys"]}
    try:
        system.restore_state(state)
    except ValueError as e:
        raise CheckpointError(f"blocks: {e}") from None


# -- the calls users make ----------------------------------------------------------
class Checkpoint:
    """What load() gives back: ``fluid`` (a new Fluid, or None), ``blocks`` (the
    system restored, or None), ``path``."""

    def __init__(self, path, fluid=None, blocks=None):
        self.path, self.fluid, self.blocks = path, fluid, blocks


def save(path, fluid=None, blocks=None):
    """Save ``fluid`` (a Fluid) and/or ``blocks`` (a BlockSystem) to ``path``, atomically."""
    if fluid is None and blocks is None:
        raise CheckpointError("save: nothing to save (give fluid=, blocks= or both)")
    parts = {}
    if fluid is not None:
        parts["fluid"] = fluid_part(fluid)
    if blocks is not None:
        parts["blocks"] = blocks_part(blocks)
    return write(path, parts)


def load(path, blocks=None):
    """Read ``path``: its fluid is rebuilt (``.fluid``); its block state goes into
    ``blocks``, a BlockSystem built as the saved one was. A checkpoint with blocks
    and no ``blocks`` given, or the reverse, is refused."""
    parts = read(path)
    if "yade" in parts:
        raise CheckpointError(f"checkpoint {os.fspath(path)!r} holds a YADE scene (saved by rockscour.save): load "
                              f"it inside YADE with rockscour.load")
    if ("blocks" in parts) != (blocks is not None):
        raise CheckpointError(
            f"checkpoint {os.fspath(path)!r} " + ("holds a block system: pass blocks=, the system rebuilt as the "
                                                  "saved run built it" if "blocks" in parts else
                                                  "holds no block system, but blocks= was given"))
    fluid = restore_fluid(*parts["fluid"]) if "fluid" in parts else None
    if blocks is not None:
        restore_blocks(blocks, *parts["blocks"])
    return Checkpoint(os.fspath(path), fluid, blocks)

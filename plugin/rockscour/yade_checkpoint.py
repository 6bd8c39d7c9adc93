"""Save a YADE scene with rockscour engines and resume it, bitwise
(importable inside YADE only)::

    rockscour.save("run.h5")      # between O.run calls: YADE's scene and the engines' state
    ...                           # a new YADE process, the same imports:
    rockscour.load("run.h5")      # YADE's scene, then the engines come back
    O.run(1000, True)             # as if the saved run had never stopped

YADE's ``O.save`` keeps only the PyRunner part of rockscour's engines and the
plain Material part of a BlockMat; so one checkpoint file (checkpoint.py's
format) holds YADE's own saved scene (``O.sceneToString()``), the BlockMats
and the bodies' rock-mass face tags, and each engine's class, attributes and
state (the BlockEngine's bookkeeping and contact history, the FluidEngine's
fluid, clock and held loads). A scene saved with plain ``O.save`` and loaded
with ``O.load`` is refused at its first step, with this advice. Save between
``O.run`` calls, not from inside the scene loop: YADE counts a step done only
after its last engine.
"""
import os

import numpy as np
import yade.wrapper as _yw

from . import checkpoint
from .checkpoint import CheckpointError, _jsonable
from .yade_blocks import _LOADED_TAGS, BlockMat, RockMassFaces, rockMassTags
from .yade_engine import PluginEngine, attributes

O = _yw.Omega()

# YADE's own attributes of a PeriodicEngine that O.load kept on the PyRunner
# and the new engine takes over, so its schedule goes on where it stopped.
_PERIODIC = ("label", "dead", "ompThreads", "iterPeriod", "iterLast", "nDo", "nDone", "initRun", "virtPeriod",
             "virtLast", "realPeriod", "realLast", "firstIterRun", "stopAtIter", "stopAtTime")


def _engine_classes():
    from .block_engine import BlockEngine
    from .fluid_engine import FluidEngine
    return {"BlockEngine": BlockEngine, "FluidEngine": FluidEngine}


def _tuples(value):
    """JSON's lists back as the tuples engine attributes are given as."""
    if isinstance(value, list):
        return tuple(_tuples(v) for v in value)
    if isinstance(value, dict):
        return {k: _tuples(v) for k, v in value.items()}
    return value


def _bodies_part():
    """The BlockMats of the bodies (O.save keeps their Material part only) and the
    rock-mass face tags of the bodies (kept by no YADE file either); with the indices
    the engines name them by."""
    materials, bodyMaterial, tables, bodyTable, arrays = [], [], [], [], {}
    materialIndex, tableIndex = {}, {}
    for b in O.bodies:
        if b is None:
            continue
        if isinstance(b.mat, BlockMat):
            m = b.mat
            if id(m) not in materialIndex:
                materialIndex[id(m)] = len(materials)
                values = {name: m.__dict__[name] for name in attributes(type(m)) if name in m.__dict__}
                materials.append({"density": m.density, "label": m.label, "attributes": _jsonable(values)})
            bodyMaterial.append([b.id, materialIndex[id(m)]])
        faces, table = rockMassTags(b.id, b)
        if faces is not None:
            if id(table) not in tableIndex:
                tableIndex[id(table)] = len(tables)
                tables.append(table.saved())
            normals, kinds, planes = faces
            arrays[f"faces_{b.id}_normals"] = np.asarray(normals, float)
            arrays[f"faces_{b.id}_kinds"] = np.asarray(kinds, np.int64)
            arrays[f"faces_{b.id}_planes"] = np.asarray(planes, np.int64)
            bodyTable.append([b.id, tableIndex[id(table)]])
    meta = {"materials": materials, "bodyMaterial": bodyMaterial, "tables": tables, "bodyTable": bodyTable}
    return (arrays, meta), {"materials": materialIndex, "tables": tableIndex}


def _restore_bodies(arrays, meta):
    """Put the BlockMats back on their bodies and keep the face tags; returns what the
    engines name by index: {"materials": [BlockMat], "tables": [RockMassFaces]}."""
    made = [BlockMat(density=m["density"], label=m["label"], **_tuples(m["attributes"])) for m in meta["materials"]]
    for body, k in meta["bodyMaterial"]:
        O.bodies[body].mat = made[k]
    tables = [RockMassFaces.fromSaved(t) for t in meta["tables"]]
    _LOADED_TAGS.clear()
    for body, k in meta["bodyTable"]:
        faces = (arrays[f"faces_{body}_normals"], arrays[f"faces_{body}_kinds"].tolist(),
                 arrays[f"faces_{body}_planes"].tolist())
        _LOADED_TAGS[body] = (O.bodies[body], (faces, tables[k]))
    return {"materials": made, "tables": tables}


def save(path):
    """Save the YADE scene and every rockscour engine's state in ``path`` (written to a
    temporary file and renamed: a process killed meanwhile leaves the last good one).
    Between O.run calls only (refused while the scene runs)."""
    if O.running:
        raise CheckpointError("rockscour.save: the scene is running; save between O.run calls "
                              "(O.run(n, True), or O.pause() first): YADE counts a step done only after its last "
                              "engine")
    classes = _engine_classes()
    scene = np.frombuffer(O.sceneToString(), dtype=np.uint8)
    parts = {"yade": ({"scene": scene}, {"iter": int(O.iter), "time": O.time})}
    parts["bodies"], indices = _bodies_part()
    engines = []
    for position, e in enumerate(O.engines):
        if not isinstance(e, PluginEngine):
            continue
        name = type(e).__name__
        if name not in classes:
            raise CheckpointError(f"rockscour.save: engine {e.name} ({name}) cannot be saved")
        arrays, meta = e._checkpointState(indices)
        # (a FluidEngine's boundaries, inlets included, are saved with its fluid)
        values = {k: e.__dict__[k] for k in attributes(type(e)) if k in e.__dict__
                  and not (name == "FluidEngine" and k == "boundaries")}
        try:
            values = _jsonable(values)
        except CheckpointError as x:
            raise CheckpointError(f"rockscour.save: {e.name}: {x}") from None
        meta.update({"class": name, "position": position, "key": e._key, "attributes": values})
        part = f"engine_{position}"
        parts[part] = (arrays, meta)
        engines.append(part)
    parts["yade"][1]["engines"] = engines
    return checkpoint.write(path, parts)


def _looks_like_yade_file(path):
    """YADE's O.save writes boost archives: XML (plain or compressed) or binary."""
    try:
        with open(path, "rb") as f:
            head = f.read(64)
    except OSError:
        return False
    return (head.startswith((b"<?xml", b"BZh", b"\x1f\x8b")) or b"serialization::archive" in head
            or os.fspath(path).endswith((".yade", ".xml", ".bz2", ".gz")))


def load(path):
    """Load a scene saved by :func:`save`: YADE's scene, then its rockscour engines
    rebuilt with their attributes and state, in their places in O.engines. Refused,
    naming the reason, for a file of another kind; a load that fails once YADE's scene
    is in leaves an empty scene (O.reset()), never a half-restored one."""
    path = os.fspath(path)
    try:
        parts = checkpoint.read(path)
    except CheckpointError:
        if _looks_like_yade_file(path):
            raise CheckpointError(
                f"{path!r} is a file of YADE's O.save: it holds no rockscour engine state (YADE keeps only their "
                f"PyRunner part), so its scene cannot go on. Save with rockscour.save(path) and load with "
                f"rockscour.load(path)") from None
        raise
    if "yade" not in parts:
        raise CheckpointError(f"checkpoint {path!r} holds no YADE scene (saved by rockscour.checkpoint.save, not "
                              f"rockscour.save): use rockscour.checkpoint.load")
    arrays, meta = parts["yade"]
    O.stringToScene(arrays["scene"].tobytes())
    try:
        if O.iter != meta["iter"] or O.time != meta["time"]:
            raise CheckpointError(f"YADE's scene came back at O.iter = {O.iter}, O.time = {O.time!r}; the "
                                  f"checkpoint was taken at {meta['iter']}, {meta['time']!r}")
        scene = _restore_bodies(*parts["bodies"])
        engines = _restored_engines(parts, meta["engines"], scene)
    except Exception as e:
        O.reset()
        _LOADED_TAGS.clear()
        raise CheckpointError(f"checkpoint {path!r} could not be loaded (the scene was reset): {e}") from None
    O.engines = engines
    return [e for e in engines if isinstance(e, PluginEngine)]


def _restored_engines(parts, names, scene):
    """O.engines with each saved rockscour engine rebuilt in its place, its state restored
    (BlockEngines first: a FluidEngine couples their bodies)."""
    classes = _engine_classes()
    engines = list(O.engines)
    restored = []
    for part in names:
        state, info = parts[part]
        position = info["position"]
        loaded = engines[position] if position < len(engines) else None
        if loaded is None or info["key"] not in getattr(loaded, "command", ""):
            raise CheckpointError(f"O.engines[{position}] is not the saved {info['class']} (the file was not "
                                  f"written by rockscour.save)")
        engine = classes[info["class"]](**_tuples(info["attributes"]))
        for name in _PERIODIC:
            if hasattr(loaded, name):
                setattr(engine, name, getattr(loaded, name))
        engines[position] = engine
        restored.append((engine, state, info))
    for engine, state, info in sorted(restored, key=lambda r: r[2]["class"] != "BlockEngine"):
        engine._restoreCheckpointState(state, info, scene)
    return engines


__all__ = ["save", "load"]

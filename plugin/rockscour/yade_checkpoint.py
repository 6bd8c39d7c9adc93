"""Save a YADE scene with rockscour engines and resume it, bitwise
(importable inside YADE only)::

    rockscour.save("run.h5")      # between O.run calls: YADE's scene and the engines' state
    ...                           # a new YADE process, the same imports:
    rockscour.load("run.h5")      # O.load of the scene, then the engines come back
    O.run(1000, True)             # as if the saved run had never stopped

YADE's ``O.save`` keeps only the PyRunner part of rockscour's engines and the
plain Material part of a BlockMat; so one checkpoint file (checkpoint.py's
format) holds YADE's own saved scene (its bytes, from ``O.save``), the
BlockMats and the bodies' rock-mass face tags, and each engine's class,
attributes and state (the BlockEngine's contact history, the FluidEngine's
fluid, clock and held loads). A scene saved with plain ``O.save`` and loaded
with ``O.load`` is refused at its first step, with this advice. Save between
``O.run`` calls (``O.run(n, True)``), not from inside the scene loop: YADE
counts a step done only after its last engine.
"""
import os
import tempfile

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


def _scene_bytes():
    """YADE's O.save of the scene now, as bytes (binary format, bitwise)."""
    folder = tempfile.mkdtemp(prefix="rockscour-yade-")
    path = os.path.join(folder, "scene.yade")
    try:
        O.save(path)
        with open(path, "rb") as f:
            return np.frombuffer(f.read(), dtype=np.uint8)
    finally:
        if os.path.exists(path):
            os.remove(path)
        os.rmdir(folder)


def _materials_part():
    """The BlockMats of the bodies (O.save keeps their Material part only) and the
    rock-mass face tags of the bodies (Python attributes, not kept either)."""
    materials, bodyMaterial, tables, bodyTable, arrays = [], [], [], [], {}
    index = {}
    for b in O.bodies:
        if b is None:
            continue
        if isinstance(b.mat, BlockMat):
            m = b.mat
            if id(m) not in index:
                index[id(m)] = len(materials)
                values = {name: m.__dict__[name] for name in attributes(type(m)) if name in m.__dict__}
                materials.append({"density": m.density, "label": m.label, "attributes": _jsonable(values)})
            bodyMaterial.append([b.id, index[id(m)]])
        faces, table = rockMassTags(b.id, b)
        if faces is not None:
            if id(table) not in index:
                index[id(table)] = len(tables)
                tables.append({"sets": _jsonable(table.sets), "intact": _jsonable(table.intact),
                               "planeCount": table.planeCount})
            normals, kinds, planes = faces
            arrays[f"faces_{b.id}_normals"] = np.asarray(normals, float)
            arrays[f"faces_{b.id}_kinds"] = np.asarray(kinds, np.int64)
            arrays[f"faces_{b.id}_planes"] = np.asarray(planes, np.int64)
            bodyTable.append([b.id, index[id(table)]])
    return arrays, {"materials": materials, "bodyMaterial": bodyMaterial, "tables": tables, "bodyTable": bodyTable}


def _restore_materials(arrays, meta):
    made = []
    for m in meta["materials"]:
        mat = BlockMat(density=m["density"], label=m["label"], **m["attributes"])
        made.append(mat)
    for body, k in meta["bodyMaterial"]:
        O.bodies[body].mat = made[k]
    tables = []
    for t in meta["tables"]:
        table = RockMassFaces.__new__(RockMassFaces)
        table.sets = [tuple(s) for s in t["sets"]]
        table.intact = tuple(t["intact"])
        table.planeCount = t["planeCount"]
        tables.append(table)
    _LOADED_TAGS.clear()
    for body, k in meta["bodyTable"]:
        _LOADED_TAGS[body] = ((arrays[f"faces_{body}_normals"], arrays[f"faces_{body}_kinds"].tolist(),
                               arrays[f"faces_{body}_planes"].tolist()), tables[k])


def _looks_like_yade_file(path):
    """YADE's O.save writes boost archives: XML (plain or compressed) or binary."""
    try:
        with open(path, "rb") as f:
            head = f.read(64)
    except OSError:
        return False
    return (head.startswith((b"<?xml", b"BZh", b"\x1f\x8b")) or b"serialization::archive" in head
            or os.fspath(path).endswith((".yade", ".xml", ".bz2", ".gz")))


def save(path):
    """Save the YADE scene and every rockscour engine's state in ``path`` (written to a
    temporary file and renamed: a process killed meanwhile leaves the last good one)."""
    classes = _engine_classes()
    parts = {"yade": ({"scene": _scene_bytes()}, {"iter": int(O.iter), "time": O.time, "dt": O.dt})}
    parts["bodies"] = _materials_part()
    engines = []
    for position, e in enumerate(O.engines):
        if not isinstance(e, PluginEngine):
            continue
        name = type(e).__name__
        if name not in classes:
            raise CheckpointError(f"rockscour.save: engine {e.name} ({name}) cannot be saved")
        arrays, meta = e._checkpointState()
        values = {k: e.__dict__[k] for k in attributes(type(e)) if k in e.__dict__}
        meta.update({"class": name, "position": position, "key": e._key, "attributes": _jsonable(values)})
        part = f"engine_{position}"
        parts[part] = (arrays, meta)
        engines.append(part)
    parts["yade"][1]["engines"] = engines
    return checkpoint.write(path, parts)


def load(path):
    """Load a scene saved by :func:`save`: YADE's O.load of its scene, then its
    rockscour engines rebuilt with their attributes and state, in their places
    in O.engines. Refused, naming the reason, for a file of another kind."""
    try:
        parts = checkpoint.read(path)
    except CheckpointError:
        if _looks_like_yade_file(path):
            raise CheckpointError(
                f"{os.fspath(path)!r} is a file of YADE's O.save: it holds no rockscour engine state (YADE keeps "
                f"only their PyRunner part), so its scene cannot go on. Save with rockscour.save(path) and load "
                f"with rockscour.load(path)") from None
        raise
    if "yade" not in parts:
        raise CheckpointError(f"checkpoint {os.fspath(path)!r} holds no YADE scene (saved by rockscour.checkpoint."
                              f"save, not rockscour.save): use rockscour.checkpoint.load")
    arrays, meta = parts["yade"]
    folder = tempfile.mkdtemp(prefix="rockscour-yade-")
    scene = os.path.join(folder, "scene.yade")
    try:
        with open(scene, "wb") as f:
            f.write(arrays["scene"].tobytes())
        O.load(scene)
    finally:
        if os.path.exists(scene):
            os.remove(scene)
        os.rmdir(folder)
    if O.iter != meta["iter"] or O.time != meta["time"]:
        raise CheckpointError(f"checkpoint {os.fspath(path)!r}: YADE's scene came back at O.iter = {O.iter}, "
                              f"the checkpoint was taken at {meta['iter']}")
    _restore_materials(*parts["bodies"])
    classes = _engine_classes()
    engines = list(O.engines)
    restored = []
    for part in meta["engines"]:
        state, info = parts[part]
        position = info["position"]
        loaded = engines[position] if position < len(engines) else None
        if loaded is None or info["key"] not in getattr(loaded, "command", ""):
            raise CheckpointError(f"checkpoint {os.fspath(path)!r}: O.engines[{position}] is not the saved "
                                  f"{info['class']} (the file is damaged or was not written by rockscour.save)")
        engine = classes[info["class"]](**info["attributes"])
        for name in _PERIODIC:
            if hasattr(loaded, name):
                setattr(engine, name, getattr(loaded, name))
        engines[position] = engine
        restored.append((engine, state, info))
    O.engines = engines
    for engine, state, info in restored:  # BlockEngines first: the FluidEngine couples their bodies
        if info["class"] == "BlockEngine":
            engine._restoreCheckpointState(state, info)
    for engine, state, info in restored:
        if info["class"] != "BlockEngine":
            engine._restoreCheckpointState(state, info)
    return [engine for engine, _, _ in restored]


__all__ = ["save", "load"]

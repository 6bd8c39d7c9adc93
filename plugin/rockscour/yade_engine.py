"""What rockscour's YADE engines share (importable inside YADE only).

An engine is a Python subclass of YADE's ``PyRunner``, so it is a real YADE
Engine in ``O.engines`` with its ``label``, ``iterPeriod`` and ``dead``. YADE
does not call a Python ``action()``; it runs the ``command`` string, which
calls back into the engine through a registry keyed by a unique string.

Attributes are :class:`Attribute` descriptors: a unit, a default and a
check, listed in the class help in YADE's ``name(=default)`` style.
"""
import uuid
import weakref

import yade.wrapper as _yw

from . import _core

O = _yw.Omega()

# Engines by key; weak, so an engine dropped from O.engines is freed.
_ENGINES = weakref.WeakValueDictionary()


class EngineError(RuntimeError):
    """A rockscour engine refused the scene: the message names what to change."""


class Attribute:
    """A documented engine or material attribute: ``doc``, ``unit``,
    ``default``; ``check(name, value)`` returns the value to store or raises
    ValueError naming the limit. Made by :func:`declared` from the core's
    parameter tables, so each is declared once, in C++."""

    def __init__(self, default, doc, unit="", check=None, limits="", changeable=False):
        self.default, self.unit, self.check, self.changeable = default, unit, check, changeable
        self.__doc__ = f"{doc}{f' [{unit}]' if unit else ''}{f'; {limits}' if limits else ''} (default {default!r})"

    def __set_name__(self, owner, name):
        self.name = name

    def __get__(self, obj, owner=None):
        if obj is None:
            return self
        return obj.__dict__.get(self.name, self.default)

    def __set__(self, obj, value):
        if self.check is not None:
            value = self.check(f"{type(obj).__name__}.{self.name}", value)
        obj.__dict__[self.name] = value
        changed = getattr(obj, "_attributeChanged", None)
        if changed is not None:
            changed(self.name)


def declared(*models, leave=()):
    """Class decorator: one Attribute per parameter of the core's tables
    ``models`` (pkg/common/Parameter.hpp), named in YADE's camelCase, with the
    table's default, unit, doc line and limits, checked by the core. ``leave``:
    parameters the class has otherwise (a YADE attribute)."""
    def declare(cls):
        for model in models:
            for p in _core.parameters(model):
                if p.name in leave:
                    continue
                name = p.spelled("engine")
                limits = p.limits("engine") if p.kind in ("number", "whole") else ""
                doc = _core.parameter_doc(model, p.name, "engine")

                def check(spelled, value, model=model, parameter=p.name):
                    return _core.check_parameter(model, parameter, value, spelled, "engine")

                attribute = Attribute(p.default, doc, p.unit, check, "" if limits == "a number" else limits,
                                      p.changeable)
                attribute.__set_name__(cls, name)
                setattr(cls, name, attribute)
        return cls
    return declare


def attributes(cls):
    """The Attribute descriptors of a class and its bases, by name."""
    found = {}
    for klass in reversed(cls.__mro__):
        found.update({k: v for k, v in vars(klass).items() if isinstance(v, Attribute)})
    return found


def documented(cls):
    """Class decorator: append the attribute list, YADE style, to the help."""
    lines = [f"{name}(={a.default!r})\n    {a.__doc__}" for name, a in attributes(cls).items()]
    cls.__doc__ = (cls.__doc__ or "").rstrip() + "\n\nAttributes:\n\n" + "\n".join(lines) + "\n"
    return cls


def setAttributes(obj, kw):
    """Set keyword arguments that are Attributes of ``obj``; refuse others."""
    known = attributes(type(obj))
    for name, value in kw.items():
        if name not in known:
            raise TypeError(f"{type(obj).__name__} has no attribute {name!r}; its attributes are "
                            f"{', '.join(sorted(known))} (and YADE's label, dead, iterPeriod)")
        setattr(obj, name, value)


_RESTORED = (
    "a rockscour engine was restored by O.load/O.loadTmp (or copied): YADE saves only its PyRunner part, not "
    "the plugin's state (block materials, contact history, fluid populations), so this scene cannot go on. "
    "Save with rockscour.save(path) and resume with rockscour.load(path) instead of O.save/O.load: one file "
    "holds YADE's scene and the engines' state")

_YADE_KEYWORDS = ("label", "dead", "iterPeriod", "ompThreads")


def sameObject(a, b):
    """The same YADE object (body, State...): YADE's == compares the C++ objects. ``is``
    compares Python wrappers, and YADE makes a new one at each access to an object it
    made itself (the bodies of O.load)."""
    return a is not None and b is not None and a == b


class BodyGroup:
    """Bodies an engine owns, as other engines (the FluidEngine) couple them:
    their YADE ``ids``, the ``system`` (a BlockSystem) holding their states in
    the core's frame as the owner imposed them this step, the ``frames``
    (YadeBodies) that turn loads about their centroids into loads about
    YADE's body origins, and the ``owner``'s name for messages."""

    def __init__(self, owner, ids, system, frames):
        self.owner, self.ids, self.system, self.frames = owner, ids, system, frames


def bodyProviders(engines):
    """The engines of ``engines`` whose bodies other engines couple, in order."""
    return [e for e in engines if getattr(e, "providesBodies", False)]


def bodyGroups(engines):
    """The BodyGroups of the providers in ``engines`` that have bodies, in order."""
    return [g for g in (e.bodyGroup() for e in bodyProviders(engines)) if g is not None]


class PluginEngine(_yw.PyRunner):
    """Base of rockscour's engines: registers itself and dispatches YADE's
    PyRunner call to :meth:`_run`. Subclasses set ``addsForces`` when they add
    forces that NewtonIntegrator must integrate in the same step, and
    ``providesBodies`` when they own bodies that other engines couple
    (:meth:`bodyGroup`, :meth:`criticalDt`): engines find each other that way
    in O.engines, not by importing each other."""

    addsForces = False
    providesBodies = False

    def bodyGroup(self):
        """The bodies this engine owns (:class:`BodyGroup`), or None when it has none yet."""
        return None

    def criticalDt(self):
        """Largest O.dt this engine's bodies accept [s]."""
        return float("inf")

    def __init__(self, **kw):
        yadeKw = {k: kw.pop(k) for k in _YADE_KEYWORDS if k in kw}
        yadeKw.setdefault("iterPeriod", 1)
        yadeKw["initRun"] = True  # a PeriodicEngine skips its first step otherwise
        self._key = uuid.uuid4().hex
        _yw.PyRunner.__init__(self, command=f"import rockscour.yade_engine as _rs; _rs.dispatch({self._key!r})",
                              **yadeKw)
        _ENGINES[self._key] = self
        self._placeChecked = None
        setAttributes(self, kw)

    @property
    def name(self):
        return f"{type(self).__name__} {self.label!r}" if self.label else type(self).__name__

    def _checkPlace(self):
        """Refuse a scene whose engine list would give wrong forces; cheap
        when O.engines did not change since the last call."""
        engines = O.engines
        # Compared by identity through weak references: no id reused, no cycle.
        last = self._placeChecked
        if last is not None and len(last) == len(engines) and all(w() is e for w, e in zip(last, engines)):
            return
        mine = next((i for i, e in enumerate(engines) if e is self), None)
        if mine is None:  # the PyRunner that called is a copy of this engine
            raise EngineError(_RESTORED)
        if self.addsForces:
            kinds = [type(e).__name__ for e in engines]
            resetters = [i for i, k in enumerate(kinds) if k == "ForceResetter"]
            newtons = [i for i, k in enumerate(kinds) if k == "NewtonIntegrator"]
            order = f"O.engines = [ForceResetter(), ..., {type(self).__name__}(), ..., NewtonIntegrator()]"
            if not resetters or resetters[0] > mine:
                raise EngineError(f"{self.name} adds forces to O.forces, so a ForceResetter must come before it "
                                  f"in O.engines (else forces pile up from step to step): {order}")
            if any(i < mine for i in newtons):
                raise EngineError(f"{self.name} comes after NewtonIntegrator in O.engines: the forces it adds "
                                  f"would be wiped by ForceResetter before NewtonIntegrator uses them. "
                                  f"Put it before: {order}")
            if any(mine < i < min(newtons, default=len(engines)) for i in resetters):
                raise EngineError(f"{self.name}: a ForceResetter between it and NewtonIntegrator would wipe the "
                                  f"forces it adds: {order}")
            self._checkEngines(engines)
        self._placeChecked = [weakref.ref(e) for e in engines]

    def _checkEngines(self, engines):
        """Subclass hook: refuse other engines that conflict with this one."""

    def _run(self):
        raise NotImplementedError


def dispatch(key):
    """Called by the engine's PyRunner command at every run."""
    engine = _ENGINES.get(key)
    if engine is None:
        raise EngineError(_RESTORED)
    _core.use_kokkos_in_this_thread()  # O.run steps engines in a thread of its own
    engine._checkPlace()
    engine._run()

"""Help text and call signatures of the Python front ends, generated from the
core's parameter tables (pkg/common/Parameter.hpp; ``_core.parameters``)."""
import inspect

from . import _core


def parameter_help(model, spelling="python"):
    """The declared parameters of ``model`` (see ``_core.parameters``), one
    entry each: name(=default) [unit], the doc line and the limits."""
    lines = []
    for p in _core.parameters(model):
        unit = f" [{p.unit}]" if p.unit else ""
        limits = p.limits(spelling)
        limits = f"; {limits}" if p.kind in ("number", "whole") and limits != "a number" else ""
        doc = _core.parameter_doc(model, p.name, spelling)
        lines.append(f"      {p.spelled(spelling)}(={p.default_text}){unit}\n          {doc}{limits}")
    return "\n".join(lines)


def _signature(model, required):
    """The call signature of a front end of ``model``, its parameters in declaration order
    (``required``: no default)."""
    parameters = [inspect.Parameter("self", inspect.Parameter.POSITIONAL_OR_KEYWORD)]
    for p in _core.parameters(model):
        default = inspect.Parameter.empty if p.name in required else p.default
        parameters.append(inspect.Parameter(p.name, inspect.Parameter.POSITIONAL_OR_KEYWORD, default=default))
    return inspect.Signature(parameters)


def choices(model, name):
    """The names a Choice parameter accepts, the default first."""
    return tuple(next(p for p in _core.parameters(model) if p.name == name).choices)

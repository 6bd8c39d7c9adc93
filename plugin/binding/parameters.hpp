#pragma once
// Python values of the core's parameter tables (pkg/common/Parameter.hpp):
// converted by the parameter's kind and checked against its limits, in one
// place for every front end.
#include <string>

#include <pybind11/pybind11.h>

#include "pkg/common/ParameterValues.hpp"

namespace rockscour::binding {

// "python" (snake_case) or "engine" (YADE camelCase); anything else is refused.
Spelling spellingNamed(const std::string& name);

// The table of a model: "fluid", "block_material", "block_system", "coupling",
// "fluid_engine", "block_engine".
const ParameterTable& parameterTable(const std::string& model);

// `value` for parameter `p`, converted (float, int, bool, str, tuple) and
// checked; ValueError names it `spelled`.
pybind11::object checkedValue(const Parameter& p, pybind11::handle value, const std::string& spelled, Spelling s);

// Every keyword of `given` (spelled as values.spelling() spells) checked into
// `values`; an unknown keyword is a TypeError listing the known ones.
// Faces-kind parameters are left to the caller.
void setValues(ParameterValues& values, const pybind11::dict& given, const std::string& owner);

}  // namespace rockscour::binding

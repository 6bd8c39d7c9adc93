// Bindings of the parameter tables: each model's parameters as Python
// objects (name, spelling, unit, default, limits, doc), and the one
// conversion and check of a Python value against its declaration.
#include <cmath>
#include <map>
#include <sstream>

#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "pkg/coupling/CouplingParameters.hpp"
#include "pkg/dem/BlockMaterial.hpp"
#include "pkg/dem/BlockSystem.hpp"
#include "pkg/lbm/FluidParameters.hpp"
#include "pkg/lbm/InletParameters.hpp"
#include "plugin/binding/bindings.hpp"
#include "plugin/binding/engine_options.hpp"
#include "plugin/binding/parameters.hpp"

namespace py = pybind11;

namespace rockscour::binding {

namespace {

const std::map<std::string, const ParameterTable*>& tables() {
  static const std::map<std::string, const ParameterTable*> all{
      {"fluid", &lbm::kFluidParameters},
      {"inlet", &lbm::kInletParameters},
      {"block_material", &dem::kBlockMaterialParameters},
      {"block_system", &dem::kBlockSystemParameters},
      {"coupling", &coupling::kCouplingParameters},
      {"fluid_engine", &kFluidEngineOptions},
      {"block_engine", &kBlockEngineOptions},
  };
  return all;
}

bool isInstance(py::handle value, const char* module, const char* type) {
  return py::isinstance(value, py::module_::import(module).attr(type));
}

bool isReal(py::handle v) { return !py::isinstance<py::bool_>(v) && isInstance(v, "numbers", "Real"); }

[[noreturn]] void refuse(const std::string& spelled, py::handle value, const std::string& must) {
  throw std::invalid_argument(spelled + " = " + std::string(py::repr(value)) + " must be " + must);
}

std::string unitSuffix(const Parameter& p) { return *p.unit ? std::string(" [") + p.unit + "]" : std::string(); }

// Three numbers from a sequence (not a string), or refused with `must`.
std::array<double, 3> triple(py::handle value, const std::string& spelled, const std::string& must, bool whole) {
  if (py::isinstance<py::str>(value) || py::isinstance<py::bytes>(value) || !py::isinstance<py::sequence>(value) ||
      py::len(value) != 3)
    refuse(spelled, value, must);
  std::array<double, 3> out{};
  py::sequence items = py::reinterpret_borrow<py::sequence>(value);
  for (int a = 0; a < 3; ++a) {
    py::object item = items[a];
    if (!isReal(item)) refuse(spelled, value, must);
    out[a] = item.cast<double>();
    if (!std::isfinite(out[a]) || (whole && (out[a] != std::floor(out[a]) || out[a] < 1 || out[a] > 2147483647.0)))
      refuse(spelled, value, must);
  }
  return out;
}

std::string defaultText(const Parameter& p) {
  std::ostringstream s;
  if (p.required) return "required";
  switch (p.kind) {
    case ParameterKind::Flag: return p.number ? "True" : "False";
    case ParameterKind::Choice: return "'" + p.choice(0) + "'";
    case ParameterKind::Text: return "'" + std::string(p.text) + "'";
    case ParameterKind::Vector: s << "(" << p.number << ", " << p.number << ", " << p.number << ")"; return s.str();
    default: break;
  }
  if (p.optional) return "None";
  s << p.number;
  return s.str();
}

py::object defaultValue(const Parameter& p) {
  if (p.required || p.optional) return py::none();
  switch (p.kind) {
    case ParameterKind::Whole: return py::int_(static_cast<long long>(p.number));
    case ParameterKind::Flag: return py::bool_(p.number != 0);
    case ParameterKind::Choice: return py::str(p.choice(0));
    case ParameterKind::Text: return py::str(p.text);
    case ParameterKind::Vector: return py::make_tuple(p.number, p.number, p.number);
    default: return py::float_(p.number);
  }
}

const char* kindName(ParameterKind k) {
  switch (k) {
    case ParameterKind::Number: return "number";
    case ParameterKind::Whole: return "whole";
    case ParameterKind::Flag: return "flag";
    case ParameterKind::Choice: return "choice";
    case ParameterKind::Vector: return "vector";
    case ParameterKind::Cells: return "cells";
    case ParameterKind::Text: return "text";
    case ParameterKind::Faces: return "faces";
    case ParameterKind::Object: return "object";
  }
  return "";
}

}  // namespace

Spelling spellingNamed(const std::string& name) {
  if (name == "python") return Spelling::Python;
  if (name == "engine") return Spelling::Engine;
  throw std::invalid_argument("spelling = '" + name + "' must be 'python' or 'engine'");
}

const ParameterTable& parameterTable(const std::string& model) {
  const auto it = tables().find(model);
  if (it == tables().end()) {
    std::string known;
    for (const auto& [name, table] : tables()) known += (known.empty() ? "" : ", ") + name;
    throw std::invalid_argument("no parameter table '" + model + "'; tables are " + known);
  }
  return *it->second;
}

py::object checkedValue(const Parameter& p, py::handle value, const std::string& spelled, Spelling s) {
  if (value.is_none() && p.optional) return py::none();
  switch (p.kind) {
    case ParameterKind::Number: {
      if (!isReal(value)) refuse(spelled, value, "a number " + p.limits(s) + unitSuffix(p));
      const double v = value.cast<double>();
      p.check(v, spelled, s);
      return py::float_(v);
    }
    case ParameterKind::Whole: {
      if (!isReal(value)) refuse(spelled, value, "a whole number " + p.limits(s));
      const double v = value.cast<double>();
      p.check(v, spelled, s);
      return py::int_(static_cast<long long>(v));
    }
    case ParameterKind::Flag: {
      const bool numpyBool = py::hasattr(value, "dtype") && py::str(value.attr("dtype").attr("kind")).cast<std::string>() == "b";
      // 0 and 1 (1.0, numpy's 1) stand for False and True, as Python's `in (True, False)` takes them.
      const bool zeroOrOne = isReal(value) && (value.cast<double>() == 0 || value.cast<double>() == 1);
      if (!(py::isinstance<py::bool_>(value) || numpyBool || zeroOrOne)) refuse(spelled, value, "True or False");
      return py::bool_(value.cast<bool>());
    }
    case ParameterKind::Choice: {
      if (!py::isinstance<py::str>(value)) refuse(spelled, value, p.limits(s));
      p.choiceIndex(value.cast<std::string>(), spelled);
      return py::reinterpret_borrow<py::object>(value);
    }
    case ParameterKind::Text:
      if (!py::isinstance<py::str>(value)) refuse(spelled, value, "a str");
      return py::reinterpret_borrow<py::object>(value);
    case ParameterKind::Vector: {
      const auto v = triple(value, spelled, "three finite numbers" + unitSuffix(p), false);
      return py::make_tuple(v[0], v[1], v[2]);
    }
    case ParameterKind::Cells: {
      const auto v = triple(value, spelled, "three whole numbers of cells >= 1, (nx, ny, nz)", true);
      return py::make_tuple(int(v[0]), int(v[1]), int(v[2]));
    }
    case ParameterKind::Faces:
      if (!py::isinstance<py::dict>(value)) refuse(spelled, value, "a dict face -> rule, e.g. dict(z-='no_slip')");
      return py::dict(py::reinterpret_borrow<py::dict>(value));  // a copy: the user's dict may change later
    case ParameterKind::Object:
      return py::reinterpret_borrow<py::object>(value);  // the front end checks it
  }
  throw std::logic_error("unknown parameter kind");
}

void setValues(ParameterValues& values, const py::dict& given, const std::string& owner) {
  const ParameterTable& table = values.table();
  for (auto item : given) {
    const std::string key = py::str(item.first);
    const Parameter* p = table.find(key, values.spelling());
    if (!p) {
      std::string known;
      for (const Parameter& q : table) known += (known.empty() ? "" : ", ") + q.spelled(values.spelling());
      throw py::type_error(owner + " has no parameter '" + key + "'; its parameters are " + known);
    }
    if (p->kind == ParameterKind::Faces || p->kind == ParameterKind::Object) continue;
    py::object v = checkedValue(*p, item.second, key, values.spelling());
    if (v.is_none()) {
      values.setNone(*p);
    } else if (p->kind == ParameterKind::Vector || p->kind == ParameterKind::Cells) {
      const auto t = v.cast<py::tuple>();
      values.setVector(*p, {t[0].cast<double>(), t[1].cast<double>(), t[2].cast<double>()});
    } else if (p->kind == ParameterKind::Choice || p->kind == ParameterKind::Text) {
      values.setText(*p, v.cast<std::string>());
    } else {
      values.setNumber(*p, v.cast<double>());
    }
  }
}

void bindParameters(py::module_& m) {
  py::class_<Parameter>(m, "Parameter",
                        "One declared parameter of a model: name, unit, default, limits and doc line.")
      .def_property_readonly("name", [](const Parameter& p) { return std::string(p.name); })
      .def_property_readonly("unit", [](const Parameter& p) { return std::string(p.unit); })
      .def_property_readonly("kind", [](const Parameter& p) { return std::string(kindName(p.kind)); })
      .def_property_readonly("default", &defaultValue)
      .def_property_readonly("default_text", &defaultText, "the default as help shows it")
      .def_property_readonly("required", [](const Parameter& p) { return p.required; })
      .def_property_readonly("optional", [](const Parameter& p) { return p.optional; })
      .def_property_readonly("choices", [](const Parameter& p) {
             std::vector<std::string> names;
             if (p.kind == ParameterKind::Choice)
               for (int i = 0; i < p.choiceCount(); ++i) names.push_back(p.choice(i));
             return names; }, "the names a Choice parameter accepts, the default first (else empty)")
      .def_property_readonly("changeable", [](const Parameter& p) { return p.changeable; },
                             "may change once the model is built")
      .def("spelled", [](const Parameter& p, const std::string& s) { return p.spelled(spellingNamed(s)); },
           py::arg("spelling") = "python", "the name in 'python' (snake_case) or 'engine' (camelCase) spelling")
      .def("limits", [](const Parameter& p, const std::string& s) { return p.limits(spellingNamed(s)); },
           py::arg("spelling") = "python");
  m.def("parameters",
        [](const std::string& model) {
          const ParameterTable& t = parameterTable(model);
          py::list out;
          for (const Parameter& p : t) out.append(py::cast(p, py::return_value_policy::reference));
          return out;
        },
        py::arg("model"), "The declared parameters of a model ('fluid', 'inlet', 'block_material', 'block_system', "
                          "'coupling', 'fluid_engine', 'block_engine'), in declaration order.");
  m.def("parameter_doc",
        [](const std::string& model, const std::string& name, const std::string& spelling) {
          const ParameterTable& t = parameterTable(model);
          return t.render(t.at(name).doc, spellingNamed(spelling));
        },
        py::arg("model"), py::arg("name"), py::arg("spelling") = "python",
        "The doc line of a parameter, other parameters named in that spelling.");
  m.def("check_parameter",
        [](const std::string& model, const std::string& name, py::handle value, const std::string& spelled,
           const std::string& spelling) {
          return checkedValue(parameterTable(model).at(name), value, spelled, spellingNamed(spelling));
        },
        py::arg("model"), py::arg("name"), py::arg("value"), py::arg("spelled"), py::arg("spelling") = "python",
        "The value converted by the parameter's kind and checked against its limits; ValueError names it "
        "`spelled`.");
}

}  // namespace rockscour::binding

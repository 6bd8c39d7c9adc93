#pragma once
// One declaration per user-facing parameter, in the spirit of YADE's
// attribute macro: name, unit, default, limits and one doc line. A model
// (the fluid, a block material, the coupling, an engine's options) lists its
// parameters in one table; the bindings expose the table, and the Python
// front ends (Fluid, FluidEngine, BlockMat...) generate their attributes,
// help text and checks from it. The core checks values with the same
// entries, naming the parameter as the user spelled it.
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <string_view>
#include <type_traits>

namespace rockscour {

// How a user spells a parameter: snake_case in the Python API
// (Fluid(dt=...), BlockSystem.add_material(...)) or YADE's camelCase for
// engines and materials (FluidEngine(fluidDt=...)). The camelCase name is
// derived from the snake_case one unless a parameter declares its own.
enum class Spelling { Python, Engine };

enum class ParameterKind {
  Number,  // a real number (with limits); `optional`: or None, "not given"
  Whole,   // an integer (with limits)
  Flag,    // True or False
  Choice,  // one of the names in `choices`
  Vector,  // three finite real numbers
  Cells,   // three whole numbers >= 1 (a grid shape)
  Text,    // a string
  Faces,   // a dict face -> boundary rule (the fluid's boundaries)
  Object,  // a value the front end interprets and checks (a patch shape, a profile array or
           // function, a table): declared and documented here, default None
};

struct Parameter {
  static constexpr double kNone = std::numeric_limits<double>::infinity();

  const char* name = "";        // snake_case
  const char* unit = "";        // SI unit, "" when dimensionless
  const char* doc = "";         // one line
  ParameterKind kind = ParameterKind::Number;
  double number = 0;            // default of Number, Whole, Flag (0/1) and of each Vector component
  const char* text = "";        // default of Text (a Choice's default is its first choice)
  const char* choices = "";     // Choice: the names, separated by '|'
  bool required = false;        // no default: the user must give it
  bool optional = false;        // None is allowed and means "not given" (the default then)
  double lower = -kNone, upper = kNone;
  bool lowerOpen = false, upperOpen = false;
  const char* lowerParameter = nullptr;  // the lower limit is this other parameter's value (checked together)
  const char* engineName = nullptr;      // YADE spelling when not the derived camelCase
  const char* why = "";                  // reason for the limit, appended to the refusal
  bool changeable = false;               // may change once the model is built (output, per-exchange options)

  // -- declaring (constexpr, so tables are constants) ----------------------
  static constexpr Parameter numberOf(const char* name, const char* unit, double value, const char* doc) {
    Parameter p;
    p.name = name, p.unit = unit, p.doc = doc, p.number = value;
    return p;
  }
  static constexpr Parameter wholeOf(const char* name, double value, const char* doc) {
    Parameter p = numberOf(name, "", value, doc);
    p.kind = ParameterKind::Whole;
    return p;
  }
  static constexpr Parameter flagOf(const char* name, bool value, const char* doc) {
    Parameter p = numberOf(name, "", value ? 1 : 0, doc);
    p.kind = ParameterKind::Flag;
    return p;
  }
  static constexpr Parameter choiceOf(const char* name, const char* choices, const char* doc) {
    // The first choice is the default.
    Parameter p = numberOf(name, "", 0, doc);
    p.kind = ParameterKind::Choice, p.choices = choices;
    return p;
  }
  static constexpr Parameter vectorOf(const char* name, const char* unit, const char* doc) {
    Parameter p = numberOf(name, unit, 0, doc);
    p.kind = ParameterKind::Vector;
    return p;
  }
  static constexpr Parameter cellsOf(const char* name, const char* doc) {
    Parameter p = numberOf(name, "cells", 0, doc);
    p.kind = ParameterKind::Cells, p.required = true;
    return p;
  }
  static constexpr Parameter textOf(const char* name, const char* value, const char* doc) {
    Parameter p = numberOf(name, "", 0, doc);
    p.kind = ParameterKind::Text, p.text = value;
    return p;
  }
  static constexpr Parameter facesOf(const char* name, const char* doc) {
    Parameter p = numberOf(name, "", 0, doc);
    p.kind = ParameterKind::Faces, p.optional = true;
    return p;
  }
  static constexpr Parameter objectOf(const char* name, const char* unit, const char* doc) {
    Parameter p = numberOf(name, unit, 0, doc);
    p.kind = ParameterKind::Object, p.optional = true;
    return p;
  }
  constexpr Parameter above(double v) const { Parameter p = *this; p.lower = v, p.lowerOpen = true; return p; }
  constexpr Parameter atLeast(double v) const { Parameter p = *this; p.lower = v, p.lowerOpen = false; return p; }
  constexpr Parameter below(double v) const { Parameter p = *this; p.upper = v, p.upperOpen = true; return p; }
  constexpr Parameter atMost(double v) const { Parameter p = *this; p.upper = v, p.upperOpen = false; return p; }
  // The lower limit is another parameter's value (open), checked where both are known
  // (checkAbove); `above`/`atLeast` may add a fixed limit below it, checked alone.
  constexpr Parameter aboveParameter(const char* other) const {
    Parameter p = *this;
    p.lowerParameter = other;
    return p;
  }
  constexpr Parameter orNone() const { Parameter p = *this; p.optional = true; return p; }
  constexpr Parameter mustGive() const { Parameter p = *this; p.required = true; return p; }
  constexpr Parameter engine(const char* n) const { Parameter p = *this; p.engineName = n; return p; }
  constexpr Parameter because(const char* reason) const { Parameter p = *this; p.why = reason; return p; }
  constexpr Parameter changeableLater() const { Parameter p = *this; p.changeable = true; return p; }

  // -- using ----------------------------------------------------------------
  // The name as the user spells it.
  std::string spelled(Spelling s) const;
  // "> 0", ">= 0", "in (0, 0.4]", "in (max_mach, 1]" (spelled), "one of 'mrt', 'bgk'".
  std::string limits(Spelling s) const;
  // Number / Whole: finite and within the fixed limits, else std::invalid_argument
  // "<spelled> = <value> [unit] must be finite and <limits>".
  void check(double value, const std::string& spelled, Spelling s) const;
  // The same with the limit given by `lowerParameter`, whose value is `lowerValue`.
  void checkAbove(double value, double lowerValue, const std::string& spelled, Spelling s) const;
  // Choice: the index of `value` in `choices`, else std::invalid_argument naming the choices.
  int choiceIndex(std::string_view value, const std::string& spelled) const;
  int choiceCount() const;
  std::string choice(int index) const;

 private:
  static std::string camelOrSnake(const char* other, Spelling s);
};

// snake_case -> camelCase (c_wale -> cWale).
std::string camelCase(std::string_view snake);

// A model's parameters in declaration order. The rows are Parameters, or
// structs whose first member is the Parameter (e.g. with the field it sets).
class ParameterTable {
 public:
  template <class Row, std::size_t N>
  constexpr ParameterTable(const char* model, const Row (&rows)[N])
      : model(model), rows_(rows), row_(&parameterOf<Row>), count(N) {}

  const char* model;

  class Iterator {
   public:
    Iterator(const ParameterTable* t, std::size_t i) : table_(t), i_(i) {}
    const Parameter& operator*() const { return (*table_)[i_]; }
    Iterator& operator++() { ++i_; return *this; }
    bool operator!=(const Iterator& o) const { return i_ != o.i_; }

   private:
    const ParameterTable* table_;
    std::size_t i_;
  };

  std::size_t size() const { return count; }
  const Parameter& operator[](std::size_t i) const { return row_(rows_, i); }
  Iterator begin() const { return {this, 0}; }
  Iterator end() const { return {this, count}; }
  std::size_t indexOf(const Parameter& p) const;
  // The parameter named `name` (snake_case); std::logic_error if the table has none.
  const Parameter& at(std::string_view name) const;
  // The parameter a user spelled `spelled` in spelling `s`, or nullptr.
  const Parameter* find(std::string_view spelled, Spelling s) const;
  // `text` with every {name} of a parameter replaced by its spelling in `s`
  // (docs and messages that mention other parameters).
  std::string render(std::string_view text, Spelling s) const;
  // Check a number against parameter `name`, naming it as spelled in `s`.
  void check(std::string_view name, double value, Spelling s) const { at(name).check(value, at(name).spelled(s), s); }

 private:
  template <class Row>
  static const Parameter& parameterOf(const void* rows, std::size_t i) {
    const Row& row = static_cast<const Row*>(rows)[i];
    if constexpr (std::is_same_v<Row, Parameter>) {
      return row;
    } else {
      static_assert(std::is_same_v<decltype(Row::parameter), Parameter>,
                    "a table's rows are Parameters, or structs with a Parameter member `parameter`");
      return row.parameter;
    }
  }
  const void* rows_;
  const Parameter& (*row_)(const void*, std::size_t);

 public:
  std::size_t count;
};

}  // namespace rockscour

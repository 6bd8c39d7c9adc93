#pragma once
// The values a user gave for one model's parameters (ParameterTable), each
// already checked against its own declaration, the others at their
// defaults. The core reads them by name and checks what involves several
// parameters, naming them as the user spelled them.
#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "pkg/common/Parameter.hpp"

namespace rockscour {

class ParameterValues {
 public:
  ParameterValues(const ParameterTable& table, Spelling spelling);

  const ParameterTable& table() const { return *table_; }
  Spelling spelling() const { return spelling_; }
  // The name of `name` (snake_case) as the user spells it.
  std::string spelled(std::string_view name) const { return table_->at(name).spelled(spelling_); }

  // Setting a checked value (the caller converted and checked it by kind).
  void setNumber(const Parameter& p, double value);
  void setNone(const Parameter& p);
  void setText(const Parameter& p, std::string value);
  void setVector(const Parameter& p, std::array<double, 3> value);
  // Refuses a required parameter that was not given, naming it.
  void requireGiven() const;

  double number(std::string_view name) const;                  // Number, Whole, Flag (0/1)
  std::optional<double> optionalNumber(std::string_view name) const;  // Number.orNone()
  bool flag(std::string_view name) const { return number(name) != 0; }
  std::array<double, 3> vector(std::string_view name) const;   // Vector, Cells
  std::array<int, 3> cells(std::string_view name) const;
  const std::string& text(std::string_view name) const;        // Text, Choice

 private:
  struct Value {
    bool given = false, none = false;
    double number = 0;
    std::array<double, 3> vector{0, 0, 0};
    std::string text;
  };
  std::size_t row(std::string_view name) const;
  const Value& value(std::string_view name, ParameterKind expected) const;

  const ParameterTable* table_;
  Spelling spelling_;
  std::vector<Value> values_;
};

}  // namespace rockscour

#include "pkg/common/ParameterValues.hpp"

#include <stdexcept>

namespace rockscour {

ParameterValues::ParameterValues(const ParameterTable& table, Spelling spelling)
    : table_(&table), spelling_(spelling), values_(table.count) {
  for (std::size_t i = 0; i < table.count; ++i) {
    const Parameter& p = table[i];
    Value& v = values_[i];
    v.number = p.number;
    v.vector = {p.number, p.number, p.number};
    v.text = p.kind == ParameterKind::Choice ? p.choice(0) : std::string(p.text);
    v.none = p.optional;
  }
}

std::size_t ParameterValues::row(std::string_view name) const { return table_->indexOf(table_->at(name)); }

void ParameterValues::setNumber(const Parameter& p, double value) {
  Value& v = values_[row(p.name)];
  v.given = true, v.none = false, v.number = value;
}

void ParameterValues::setNone(const Parameter& p) {
  if (!p.optional) throw std::logic_error(std::string(p.name) + " cannot be None");
  Value& v = values_[row(p.name)];
  v.given = true, v.none = true;
}

void ParameterValues::setText(const Parameter& p, std::string value) {
  Value& v = values_[row(p.name)];
  v.given = true, v.none = false, v.text = std::move(value);
}

void ParameterValues::setVector(const Parameter& p, std::array<double, 3> value) {
  Value& v = values_[row(p.name)];
  v.given = true, v.none = false, v.vector = value;
}

void ParameterValues::requireGiven() const {
  for (std::size_t i = 0; i < table_->count; ++i) {
    const Parameter& p = (*table_)[i];
    if (p.required && !values_[i].given)
      throw std::invalid_argument(p.spelled(spelling_) + " is not set: it has no default (" + p.doc +
                                  (*p.unit ? std::string(" [") + p.unit + "]" : std::string()) + ")");
  }
}

const ParameterValues::Value& ParameterValues::value(std::string_view name, ParameterKind expected) const {
  const Parameter& p = table_->at(name);
  const bool numeric = expected == ParameterKind::Number;
  const bool ok = numeric ? (p.kind == ParameterKind::Number || p.kind == ParameterKind::Whole ||
                             p.kind == ParameterKind::Flag)
                          : expected == ParameterKind::Vector
                                ? (p.kind == ParameterKind::Vector || p.kind == ParameterKind::Cells)
                                : (p.kind == ParameterKind::Text || p.kind == ParameterKind::Choice);
  if (!ok) throw std::logic_error(std::string("parameter ") + p.name + " is read as the wrong kind");
  return values_[row(name)];
}

double ParameterValues::number(std::string_view name) const {
  const Value& v = value(name, ParameterKind::Number);
  if (v.none) throw std::logic_error(std::string(table_->at(name).name) + " is None: read it with optionalNumber");
  return v.number;
}

std::optional<double> ParameterValues::optionalNumber(std::string_view name) const {
  const Value& v = value(name, ParameterKind::Number);
  return v.none ? std::nullopt : std::optional<double>(v.number);
}

std::array<double, 3> ParameterValues::vector(std::string_view name) const {
  return value(name, ParameterKind::Vector).vector;
}

std::array<int, 3> ParameterValues::cells(std::string_view name) const {
  const auto v = vector(name);
  return {int(v[0]), int(v[1]), int(v[2])};
}

const std::string& ParameterValues::text(std::string_view name) const { return value(name, ParameterKind::Text).text; }

}  // namespace rockscour

#include "pkg/common/Parameter.hpp"

#include <cctype>
#include <sstream>
#include <stdexcept>

namespace rockscour {

namespace {

std::string formatted(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

std::string withUnit(double value, const char* unit) {
  return formatted(value) + (*unit ? std::string(" ") + unit : std::string());
}

}  // namespace

std::string camelCase(std::string_view snake) {
  std::string out;
  bool upper = false;
  for (char c : snake) {
    if (c == '_') {
      upper = true;
      continue;
    }
    out += upper ? char(std::toupper(static_cast<unsigned char>(c))) : c;
    upper = false;
  }
  return out;
}

std::string Parameter::spelled(Spelling s) const {
  if (s == Spelling::Python) return name;
  return engineName ? std::string(engineName) : camelCase(name);
}

int Parameter::choiceCount() const {
  int n = 1;
  for (const char* c = choices; *c; ++c) n += *c == '|';
  return n;
}

std::string Parameter::choice(int index) const {
  std::string_view all(choices);
  for (int i = 0; i < index; ++i) all.remove_prefix(all.find('|') + 1);
  return std::string(all.substr(0, all.find('|')));
}

int Parameter::choiceIndex(std::string_view value, const std::string& spelledName) const {
  for (int i = 0; i < choiceCount(); ++i)
    if (choice(i) == value) return i;
  throw std::invalid_argument(spelledName + " = '" + std::string(value) + "' must be " + limits(Spelling::Python));
}

std::string Parameter::limits(Spelling s) const {
  if (kind == ParameterKind::Choice) {
    std::string text = "one of ";
    for (int i = 0; i < choiceCount(); ++i) text += (i ? ", '" : "'") + choice(i) + "'";
    return text;
  }
  const bool hasLower = lowerParameter || std::isfinite(lower), hasUpper = std::isfinite(upper);
  const std::string low = lowerParameter ? camelOrSnake(lowerParameter, s) : formatted(lower);
  if (hasLower && hasUpper)
    return "in " + std::string(lowerOpen || lowerParameter ? "(" : "[") + low + ", " + formatted(upper) + (upperOpen ? ")" : "]");
  if (hasLower) return std::string(lowerOpen || lowerParameter ? "> " : ">= ") + low;
  if (hasUpper) return std::string(upperOpen ? "< " : "<= ") + formatted(upper);
  return "a number";
}

std::string Parameter::camelOrSnake(const char* other, Spelling s) {
  return s == Spelling::Python ? std::string(other) : camelCase(other);
}

void Parameter::check(double value, const std::string& spelledName, Spelling s) const {
  // Whole numbers only where a double holds them exactly (|n| <= 2^53).
  const bool whole = kind != ParameterKind::Whole || (value == std::floor(value) && std::fabs(value) <= 0x1p53);
  const bool inside = std::isfinite(value) && whole && (lowerOpen ? value > lower : value >= lower) &&
                      (upperOpen ? value < upper : value <= upper);
  if (inside) return;
  const std::string range = limits(s);
  std::string must = kind == ParameterKind::Whole ? "a whole number" : "finite";
  if (range != "a number") must += (kind == ParameterKind::Whole ? " " : " and ") + range;
  throw std::invalid_argument(spelledName + " = " + withUnit(value, unit) + " must be " + must +
                              (*why ? std::string(": ") + why : std::string()));
}

void Parameter::checkAbove(double value, double lowerValue, const std::string& spelledName, Spelling s) const {
  const bool inside = std::isfinite(value) && value > lowerValue && (upperOpen ? value < upper : value <= upper);
  if (inside) return;
  const std::string other = camelOrSnake(lowerParameter, s);
  throw std::invalid_argument(spelledName + " = " + withUnit(value, unit) + " must be finite and lie in " +
                              "(" + other + " = " + formatted(lowerValue) + ", " + formatted(upper) +
                              (upperOpen ? ")" : "]") + (*why ? std::string(": ") + why : std::string()));
}

std::size_t ParameterTable::indexOf(const Parameter& p) const {
  for (std::size_t i = 0; i < count; ++i)
    if (&(*this)[i] == &p) return i;
  throw std::logic_error(std::string("parameter ") + p.name + " is not one of the " + model + " parameters");
}

const Parameter& ParameterTable::at(std::string_view name) const {
  for (const Parameter& p : *this)
    if (name == p.name) return p;
  throw std::logic_error(std::string("the ") + model + " parameters have none named '" + std::string(name) + "'");
}

const Parameter* ParameterTable::find(std::string_view spelledName, Spelling s) const {
  for (const Parameter& p : *this)
    if (p.spelled(s) == spelledName) return &p;
  return nullptr;
}

std::string ParameterTable::render(std::string_view text, Spelling s) const {
  std::string out;
  while (!text.empty()) {
    const std::size_t open = text.find('{'), close = text.find('}', open);
    if (open == std::string_view::npos || close == std::string_view::npos) break;
    out += text.substr(0, open);
    out += at(text.substr(open + 1, close - open - 1)).spelled(s);
    text.remove_prefix(close + 1);
  }
  return out + std::string(text);
}

}  // namespace rockscour

#include "core/parameters.h"

#include <cmath>
#include <stdexcept>

#include <fmt/core.h>

namespace forcelab {

bool ParamSpec::allows(double v) const {
  if (!std::isfinite(v)) return false;
  if (min_exclusive ? !(v > min) : !(v >= min)) return false;
  return v <= max;
}

std::string ParamSpec::range_text() const {
  auto num = [](double v) {
    return std::isinf(v) ? std::string(v < 0 ? "-inf" : "inf") : fmt::format("{:g}", v);
  };
  return fmt::format("{}{}, {}{}", min_exclusive || std::isinf(min) ? "(" : "[", num(min), num(max),
                     std::isinf(max) ? ")" : "]");
}

ParamValues defaults_of(const std::vector<ParamSpec>& table) {
  ParamValues values;
  for (const auto& spec : table) values[spec.name] = spec.default_value;
  return values;
}

double param(const ParamValues& values, const std::string& name) {
  auto it = values.find(name);
  if (it == values.end()) throw std::out_of_range("parameter '" + name + "' has no value");
  return it->second;
}

}  // namespace forcelab

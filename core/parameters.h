#pragma once
// A parameter table: each model and integrator describes its parameters once, here, and the CLI's `list`,
// scene validation and the tests all read the same table.
#include <limits>
#include <map>
#include <string>
#include <vector>

namespace forcelab {

// An unbounded end of a parameter's range.
inline constexpr double kInf = std::numeric_limits<double>::infinity();

struct ParamSpec {
  std::string name;
  double default_value;
  std::string unit;  // SI, e.g. "kg", "m", "N/m"; "1" for dimensionless
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_exclusive = false;  // true: the value must be > min (a strictly positive length or mass)
  std::string description;

  bool allows(double v) const;
  std::string range_text() const;  // "(0, inf)", "[0, 1]"
};

// Values by parameter name, every entry of the table present once resolved.
using ParamValues = std::map<std::string, double>;

ParamValues defaults_of(const std::vector<ParamSpec>& table);

// The value of `name`; throws std::out_of_range naming the key if absent (a programming error).
double param(const ParamValues& values, const std::string& name);

}  // namespace forcelab

#pragma once
// Overrides: scene keys set by their dotted path, as forcelab run --set takes them (KEY=VALUE, the value
// TOML), built from typed values so that every tool quotes and writes them alike: a string as a TOML basic
// string (quotes and backslashes escaped), a number with as many significant digits as asked (17 by
// default: the same double back).
#include <string>
#include <utility>
#include <vector>

#include <fmt/core.h>

namespace forcelab {

// s as a TOML basic string.
inline std::string toml_string(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

class Overrides {
 public:
  Overrides() = default;
  explicit Overrides(std::vector<std::string> lines) : lines_(std::move(lines)) {}

  Overrides& set(const std::string& key, const std::string& value) { return line(key, toml_string(value)); }
  Overrides& set(const std::string& key, const char* value) { return set(key, std::string(value)); }
  Overrides& set(const std::string& key, double value, int digits = 17) {
    return line(key, fmt::format("{:.{}g}", value, digits));
  }
  Overrides& set(const std::string& key, long value) { return line(key, fmt::format("{}", value)); }
  Overrides& set(const std::string& key, bool value) { return line(key, value ? "true" : "false"); }
  // A value already written as TOML (a command line's --set, an array).
  Overrides& line(const std::string& key, const std::string& toml) {
    lines_.push_back(key + "=" + toml);
    return *this;
  }
  Overrides& add(const std::vector<std::string>& lines) {
    lines_.insert(lines_.end(), lines.begin(), lines.end());
    return *this;
  }

  const std::vector<std::string>& lines() const { return lines_; }

 private:
  std::vector<std::string> lines_;
};

}  // namespace forcelab

#pragma once
// Errors that reach the user. An InputError is bad input (file, key, value): the CLI prints its message on
// one line and exits 2. A NumericalError is a run that went wrong (NaN, instability): exit 3.
#include <stdexcept>
#include <string>

namespace forcelab {

class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class NumericalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace forcelab

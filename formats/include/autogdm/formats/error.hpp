#pragma once

#include <stdexcept>
#include <string>

namespace autogdm {

// The one exception type of the project. Its message names the file (or option) and what was
// expected; each executable's main catches it once, prints it and exits non-zero.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace autogdm

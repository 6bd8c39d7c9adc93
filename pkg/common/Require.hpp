#pragma once
// The one check of the core's input: a false condition throws
// std::invalid_argument (ValueError in Python) with a message that names the
// parameter and its limit.
#include <stdexcept>
#include <string>

namespace rockscour {

inline void require(bool ok, const std::string& message) {
  if (!ok) throw std::invalid_argument(message);
}

}  // namespace rockscour

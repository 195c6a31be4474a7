#pragma once
#include <stdexcept>

namespace powderdem::cli {

// A malformed command line: reported with the usage text.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace powderdem::cli

// A bad command line: the command exits with status 2 and the message on stderr.
#pragma once

#include <stdexcept>

namespace oph::cli {

/// Thrown for a usage error found outside CLI11's own checks (a required --out, a device the
/// scene cannot run headless); its message names the option and the value.
class UsageError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

}  // namespace oph::cli

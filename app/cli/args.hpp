// A small, strict command-line parser: every option is declared, unknown ones are errors.
#pragma once

#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace oph::cli {

class UsageError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// Whether argv[first..] asks for --help or -h.
bool wants_help(int argc, char** argv, int first);

class Args {
public:
    /// Parses argv[first..]: "--name value" for names in `valued`, "--name" for `flags`.
    Args(int argc, char** argv, int first, const std::set<std::string>& valued,
         const std::set<std::string>& flags);

    bool flag(const std::string& name) const { return flags_.count(name) > 0; }
    bool has(const std::string& name) const { return values_.count(name) > 0; }
    std::string str(const std::string& name, const std::string& fallback) const;
    /// An integer in [lo, hi]; UsageError naming the option and value otherwise.
    long long integer(const std::string& name, long long fallback, long long lo, long long hi) const;

private:
    std::map<std::string, std::string> values_;
    std::set<std::string> flags_;
};

}  // namespace oph::cli

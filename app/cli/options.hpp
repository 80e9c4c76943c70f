// op-haptics-cli's command line, through CLI11: the checks its options share, worded the
// project's way ("--steps = '0': expected an integer in [1, 10000000]"), and the translation
// of CLI11's parse errors into those messages.
#pragma once

#include <CLI/CLI.hpp>

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "app/cli/usage_error.hpp"

namespace oph::cli {

/// A decimal integer in [lo, hi] (CLI::Range on the value; "010" is ten, not octal eight).
CLI::Validator integer_in(long long lo, long long hi);

/// A finite number in [lo, hi] (CLI::Range on the value; nan and inf are refused).
CLI::Validator number_in(double lo, double hi);

/// One of `names` (CLI::IsMember).
CLI::Validator one_of(const std::vector<std::string>& names);

/// A value `parse` accepts: it throws UsageError, whose message is the error, for any other
/// (parse_coupling, for one: the allowed values are the ones that function knows).
CLI::Validator accepted_by(std::function<void(const std::string&)> parse, const std::string& description);

/// A transform: the value becomes `rewrite(value)`; a UsageError from it is the error.
CLI::Validator rewritten_by(std::function<std::string(const std::string&)> rewrite, const std::string& description);

/// --out DIR for a command's files: created if missing and proven writable (a probe file
/// made and removed) before the command runs, so a bad directory is a UsageError naming
/// --out ("--out DIR: cannot write there"), not a lost run.
std::filesystem::path writable_dir(const std::string& dir);

/// The names of the (sub)commands the parse selected below `top`: "simulate", "device list".
std::string selected_command(const CLI::App& top);

/// This project's wording of a CLI11 parse error: a bad value reads "--NAME = 'VALUE':
/// expected ...", an unknown option "unknown option '--x' (see --help)", an unknown command
/// "unknown command 'x'".
std::string usage_message(const CLI::App& top, const CLI::Error& e);

/// The help a --help asks for: the selected command's; where that command has commands of
/// its own (device, experiment), theirs too.
std::string help_text(const CLI::App& top);

}  // namespace oph::cli

#include "app/cli/options.hpp"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace oph::cli {
namespace {

std::string shown(double x) {
    std::ostringstream o;
    o << x;
    return o.str();
}

// "'VALUE': WHY": the form usage_message() turns into "--NAME = 'VALUE': WHY"
std::string refused(const std::string& value, const std::string& why) { return "'" + value + "': " + why; }

// Digits with an optional sign and no leading zero: read alike by strtoll in base 10 and by
// CLI11's conversion (base 0, where "010" would be octal and "0x10" hexadecimal).
bool plain_decimal(const std::string& s) {
    std::size_t i = (!s.empty() && (s[0] == '+' || s[0] == '-')) ? 1 : 0;
    if (i == s.size()) return false;
    if (s[i] == '0' && i + 1 < s.size()) return false;
    for (; i < s.size(); ++i)
        if (!std::isdigit(static_cast<unsigned char>(s[i]))) return false;
    return true;
}

const CLI::App* selected_leaf(const CLI::App& top) {
    const CLI::App* a = &top;
    while (!a->get_subcommands().empty()) a = a->get_subcommands().front();
    return a;
}

bool has_commands(const CLI::App& a) {
    return !a.get_subcommands([](const CLI::App*) { return true; }).empty();
}

}  // namespace

CLI::Validator integer_in(long long lo, long long hi) {
    const CLI::Validator range = CLI::Range(lo, hi);
    const std::string expected = "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    return CLI::Validator(
        [range, expected](std::string& in) {
            if (!plain_decimal(in)) return refused(in, expected + " (decimal digits, no leading zero)");
            errno = 0;
            std::strtoll(in.c_str(), nullptr, 10);
            if (errno == ERANGE || !range(in).empty()) return refused(in, expected);
            return std::string{};
        },
        "in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
}

CLI::Validator number_in(double lo, double hi) {
    const CLI::Validator range = CLI::Range(lo, hi);
    const std::string expected = "expected a number in [" + shown(lo) + ", " + shown(hi) + "]";
    return CLI::Validator(
        [range, expected](std::string& in) {
            char* end = nullptr;
            const double x = std::strtod(in.c_str(), &end);
            if (in.empty() || *end != '\0' || !std::isfinite(x) || !range(in).empty()) return refused(in, expected);
            return std::string{};
        },
        "in [" + shown(lo) + ", " + shown(hi) + "]");
}

CLI::Validator one_of(const std::vector<std::string>& names) {
    const CLI::Validator member = CLI::IsMember(names);
    std::string expected = "expected ";
    for (std::size_t k = 0; k < names.size(); ++k)
        expected += (k == 0 ? "'" : k + 1 == names.size() ? " or '" : ", '") + names[k] + "'";
    return CLI::Validator(
        [member, expected](std::string& in) { return member(in).empty() ? std::string{} : refused(in, expected); },
        member.get_description());
}

CLI::Validator accepted_by(std::function<void(const std::string&)> parse, const std::string& description) {
    return CLI::Validator(
        [parse](std::string& in) {
            try {
                parse(in);
            } catch (const UsageError& e) {
                return std::string(e.what());
            }
            return std::string{};
        },
        description);
}

CLI::Validator rewritten_by(std::function<std::string(const std::string&)> rewrite, const std::string& description) {
    return CLI::Validator(
        [rewrite](std::string& in) {
            try {
                in = rewrite(in);
            } catch (const UsageError& e) {
                return std::string(e.what());
            }
            return std::string{};
        },
        description);
}

std::filesystem::path writable_dir(const std::string& dir) {
    namespace fs = std::filesystem;
    if (dir.empty()) throw UsageError("--out '': needs a directory");
    std::error_code ec;
    if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) throw UsageError("--out " + dir + ": not a directory");
    fs::create_directories(dir, ec);
    if (ec) throw UsageError("--out " + dir + ": cannot create the directory (" + ec.message() + ")");
    const fs::path probe = fs::path(dir) / ".oph-write-probe";
    {
        std::ofstream f(probe);
        if (!(f << "probe\n")) throw UsageError("--out " + dir + ": cannot write there");
    }
    fs::remove(probe, ec);
    return dir;
}

std::string selected_command(const CLI::App& top) {
    std::string path;
    for (const CLI::App* a = &top; !a->get_subcommands().empty();) {
        a = a->get_subcommands().front();
        path += (path.empty() ? "" : " ") + a->get_name();
    }
    return path;
}

std::string usage_message(const CLI::App& top, const CLI::Error& e) {
    const std::string what = e.what();
    if (dynamic_cast<const CLI::ExtrasError*>(&e)) {
        const CLI::App* leaf = selected_leaf(top);
        const std::vector<std::string> extra = leaf->remaining();
        if (extra.empty()) return what;
        const std::string& x = extra.front();
        if (x.rfind('-', 0) == 0) return "unknown option '" + x + "' (see --help)";
        if (leaf == &top || has_commands(*leaf)) return "unknown command '" + x + "' (see --help)";
        return "unexpected argument '" + x + "'";
    }
    if (dynamic_cast<const CLI::ArgumentMismatch*>(&e) && what.find(" missing") != std::string::npos)
        return "option " + what.substr(0, what.find(':')) + " needs a value";
    if (dynamic_cast<const CLI::ValidationError*>(&e)) {
        // CLI11 words it "NAME: WHY"; our checks' WHY is "'VALUE': expected ..." or, from a
        // parsing function such as parse_coupling, a whole message that starts with NAME
        const std::size_t colon = what.find(": ");
        if (colon != std::string::npos) {
            const std::string name = what.substr(0, colon), why = what.substr(colon + 2);
            if (why.rfind('\'', 0) == 0) return name + " = " + why;
            if (why.rfind(name, 0) == 0) return why;
        }
    }
    return what;
}

std::string help_text(const CLI::App& top) {
    const CLI::App* leaf = selected_leaf(top);
    const bool expand = leaf != &top && has_commands(*leaf);
    return top.help("", expand ? CLI::AppFormatMode::All : CLI::AppFormatMode::Normal);
}

}  // namespace oph::cli

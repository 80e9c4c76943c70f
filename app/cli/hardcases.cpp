// `hardcases`: runs every row of the hard-case catalogue (app/hardcases/hard_cases.hpp) and
// prints one table (case, invariant, worst measured value with its unit, limit, pass), or with
// --json one object. Exit status 0 only when every row passes.
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "app/cli/commands.hpp"
#include "app/cli/json_output.hpp"
#include "app/cli/options.hpp"
#include "app/hardcases/hard_cases.hpp"

namespace oph::cli {
namespace {

const char* kHardcasesAbout =
    "Runs the hard-case catalogue (docs/hardcases.md): device faults (teleports, d = 0, +Inf,\n"
    "NaN and 1e30 readings, a frozen or lost device, a jump inside then a lift) on the paper\n"
    "box and the bunny with each coupling; parameter extremes (k_c, k_f, stiffness, n_s, dt);\n"
    "odd geometry (one particle, collinear, coplanar, inverted, 180 degree turns, 2 mm and 1 m,\n"
    "masses 1:1e5, a thin plate, a long bar, a torus, non-manifold input, invalid input); and\n"
    "1e6 haptic ticks at rest. Each row: the worst value of one invariant over its runs and\n"
    "the limit it must keep. --json: {\"rows\": [{case, invariant, worst, unit, limit, sense,\n"
    "limit_why, worst_in, pass, seconds}], \"all_pass\", \"seconds\"} (a number that is not\n"
    "finite is null). Exit status 0 when every row passes, 1 otherwise.";

struct HardcasesOptions {
    bool json = false;
    std::string filter;
};

std::string value_text(double v) {
    char b[64];
    std::snprintf(b, sizeof b, "%.4g", v);
    return b;
}

int run_hardcases(const HardcasesOptions& o) {
    std::vector<hardcases::Result> results;
    double total_s = 0.0;
    bool all = true;
    for (const hardcases::HardCase& row : hardcases::catalogue()) {
        if (!o.filter.empty() && row.name.find(o.filter) == std::string::npos &&
            row.invariant.find(o.filter) == std::string::npos)
            continue;
        results.push_back(hardcases::run_case(row));
        total_s += results.back().seconds;
        all = all && results.back().pass;
    }
    if (o.json) {
        Json j;
        j["rows"] = Json::array();
        for (const hardcases::Result& r : results) {
            Json row;
            row["case"] = r.row->name;
            row["invariant"] = r.row->invariant;
            row["worst"] = json_number(r.measured.worst);
            row["unit"] = r.row->unit;
            row["limit"] = json_number(r.row->limit);
            row["sense"] = r.row->sense == hardcases::Sense::AtMost ? "at_most" : "at_least";
            row["limit_why"] = r.row->limit_why;
            row["worst_in"] = r.measured.where;
            row["pass"] = r.pass;
            row["seconds"] = json_number(r.seconds);
            j["rows"].push_back(row);
        }
        j["all_pass"] = all;
        j["seconds"] = json_number(total_s);
        print_json(j);
        return all ? 0 : 1;
    }
    std::printf("| case | invariant | worst measured | limit | pass |\n|---|---|---|---|---|\n");
    int failed = 0;
    for (const hardcases::Result& r : results) {
        const std::string unit = r.row->unit.empty() ? "" : " " + r.row->unit;
        const std::string where = r.measured.where.empty() ? "" : " (" + r.measured.where + ")";
        std::printf("| %s | %s | %s%s%s | %s %s%s | %s |\n", r.row->name.c_str(), r.row->invariant.c_str(),
                    value_text(r.measured.worst).c_str(), unit.c_str(), where.c_str(),
                    r.row->sense == hardcases::Sense::AtMost ? "<=" : ">=", value_text(r.row->limit).c_str(),
                    unit.c_str(), r.pass ? "yes" : "NO");
        failed += r.pass ? 0 : 1;
    }
    std::printf("%zu rows, %d failed, %.1f s\n", results.size(), failed, total_s);
    return all ? 0 : 1;
}

}  // namespace

void add_hardcases(CLI::App& app, int& status) {
    auto o = std::make_shared<HardcasesOptions>();
    CLI::App* s = app.add_subcommand("hardcases", "run the hard-case catalogue and print its table");
    s->add_flag("--json", o->json, "print one JSON object instead of the table");
    s->add_option("--filter", o->filter, "only the rows whose case or invariant contains TEXT")->type_name("TEXT");
    s->footer(kHardcasesAbout);
    s->callback([o, &status] { status = run_hardcases(*o); });
}

}  // namespace oph::cli

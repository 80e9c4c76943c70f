// Every row of the hard-case catalogue (app/hardcases/hard_cases.hpp) holds: one test per row,
// named after it, so a failing row names itself. The catalogue took over the engine's
// parameter-extreme cases that tests/test_hard_cases.cpp held (the same runs and limits).
#include <gtest/gtest.h>

#include <cctype>
#include <cmath>
#include <set>
#include <string>

#include "app/hardcases/hard_cases.hpp"

namespace oph::hardcases {
namespace {

class HardCaseCatalogue : public ::testing::TestWithParam<std::size_t> {};

TEST_P(HardCaseCatalogue, RowHolds) {
    const HardCase& row = catalogue().at(GetParam());
    const Result r = run_case(row);
    EXPECT_TRUE(r.pass) << row.name << ": " << row.invariant << ": worst " << r.measured.worst << " " << row.unit
                        << " in " << r.measured.where << ", limit " << (row.sense == Sense::AtMost ? "<= " : ">= ")
                        << row.limit << " (" << row.limit_why << ")";
}

std::string row_name(const ::testing::TestParamInfo<std::size_t>& info) {
    const HardCase& row = catalogue().at(info.param);
    std::string s = std::to_string(info.param) + "_";
    for (const char ch : row.name + " " + row.invariant)
        s += std::isalnum(static_cast<unsigned char>(ch)) ? ch : '_';
    return s;
}

INSTANTIATE_TEST_SUITE_P(Rows, HardCaseCatalogue, ::testing::Range<std::size_t>(0, catalogue().size()), row_name);

TEST(HardCaseCatalogueTable, RowsAreNamedUniqueAndBounded) {
    std::set<std::string> seen;
    for (const HardCase& row : catalogue()) {
        EXPECT_FALSE(row.name.empty());
        EXPECT_FALSE(row.invariant.empty());
        EXPECT_FALSE(row.limit_why.empty()) << row.name;
        EXPECT_TRUE(row.run) << row.name;
        EXPECT_TRUE(seen.insert(row.name + " / " + row.invariant + " / " + row.unit).second) << row.name;
    }
    // a value that is not finite never passes
    HardCase r{"x", "finite", "", 0.0, Sense::AtMost, "why", {}};
    EXPECT_FALSE(passes(r, std::nan("")));
    EXPECT_TRUE(passes(r, 0.0));
    r.sense = Sense::AtLeast;
    EXPECT_FALSE(passes(r, -1e-12));
}

}  // namespace
}  // namespace oph::hardcases

// The fuzz targets' committed corpora (fuzz/corpus/<name>/: seeds and the reproducers of
// every finding) run through the same checks libFuzzer runs (fuzz/fuzz_checks.hpp), so each
// finding stays fixed in the normal build, with gcc and without sanitizers (docs/fuzzing.md).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "fuzz/fuzz_checks.hpp"

namespace fs = std::filesystem;

namespace {

std::vector<std::uint8_t> bytes_of(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace

TEST(Fuzz, CorpusReplays) {
    for (const oph::fuzz::Target& t : oph::fuzz::targets()) {
        const fs::path dir = fs::path(OPH_FUZZ_CORPUS_DIR) / t.name;
        ASSERT_TRUE(fs::is_directory(dir)) << dir << ": every fuzz target has a committed corpus";
        int files = 0;
        for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
            if (!e.is_regular_file()) continue;
            const std::vector<std::uint8_t> input = bytes_of(e.path());
            EXPECT_EQ(oph::fuzz::run_check(t.check, input), "") << e.path();
            ++files;
        }
        EXPECT_GE(files, 6) << dir << ": a few valid and a few malformed seeds";
    }
}

TEST(Fuzz, ChecksCatchWhatTheyShould) {
    // run_check turns an escaping exception into a finding naming its type
    const oph::fuzz::Check throws = [](oph::fuzz::Bytes) -> std::string { throw std::out_of_range("boom"); };
    const std::string f = oph::fuzz::run_check(throws, {});
    EXPECT_NE(f.find("threw"), std::string::npos) << f;
    EXPECT_NE(f.find("boom"), std::string::npos) << f;
    // empty input is a documented error for every reader, never a finding
    for (const oph::fuzz::Target& t : oph::fuzz::targets()) EXPECT_EQ(oph::fuzz::run_check(t.check, {}), "") << t.name;
}

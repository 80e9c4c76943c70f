// A session's trials.csv as the tests read it: its rows after the header, split at commas.
#pragma once

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "app/trials/run/session_files.hpp"

namespace oph::test {

inline std::vector<std::vector<std::string>> trial_rows(const std::filesystem::path& csv) {
    std::ifstream in(csv);
    std::vector<std::vector<std::string>> out;
    std::string line;
    std::getline(in, line);  // the header
    while (std::getline(in, line)) out.push_back(trials::split_csv(line));
    return out;
}

}  // namespace oph::test

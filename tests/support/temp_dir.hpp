// A fresh folder under the system's temporary directory, named per test and per process (so
// runs by different users or in parallel never share one), removed with its contents.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>

namespace oph::test {

struct TempDir {
    std::filesystem::path path;
    explicit TempDir(const std::string& name)
        : path(std::filesystem::temp_directory_path() / ("oph_" + name + "_" + std::to_string(::getpid()))) {
        std::filesystem::remove_all(path);
        std::filesystem::create_directories(path);
    }
    ~TempDir() { std::filesystem::remove_all(path); }
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;
};

}  // namespace oph::test

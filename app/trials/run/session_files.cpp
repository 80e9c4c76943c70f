#include "app/trials/run/session_files.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace oph::trials {

namespace fs = std::filesystem;

std::string session_dir(const std::string& out_dir, const std::string& study, const std::string& participant, int session) {
    return (fs::path(out_dir) / study / ("sub-" + participant) / ("ses-" + std::to_string(session))).string();
}

namespace {

[[noreturn]] void fail(const std::string& what, const std::string& path) {
    throw std::runtime_error("cannot " + what + " " + path + ": " + std::strerror(errno));
}

void fsync_dir(const fs::path& dir) {
    const int d = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
    if (d >= 0) {
        ::fsync(d);
        ::close(d);
    }
}

void write_all(int fd, const std::string& text, const std::string& path) {
    std::size_t done = 0;
    while (done < text.size()) {
        const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
        if (n < 0) {
            if (errno == EINTR) continue;
            fail("write", path);
        }
        done += static_cast<std::size_t>(n);
    }
}

}  // namespace

void write_file_atomically(const std::string& path, const std::string& text) {
    const std::string tmp = path + ".tmp";
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) fail("write", tmp);
    try {
        write_all(fd, text, tmp);
        if (::fsync(fd) != 0) fail("fsync", tmp);
    } catch (...) {
        ::close(fd);
        throw;
    }
    ::close(fd);
    if (std::rename(tmp.c_str(), path.c_str()) != 0) fail("rename " + tmp + " to", path);
    fsync_dir(fs::path(path).parent_path());
}

LineFile::LineFile(const std::string& path) : path_(path) {
    fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) fail("open", path);
    std::string all;
    char buf[65536];
    for (ssize_t n; (n = ::read(fd_, buf, sizeof buf)) != 0;) {
        if (n < 0) {
            if (errno == EINTR) continue;
            fail("read", path);
        }
        all.append(buf, static_cast<std::size_t>(n));
    }
    const std::size_t keep = all.rfind('\n') == std::string::npos ? 0 : all.rfind('\n') + 1;
    if (keep != all.size() && ::ftruncate(fd_, static_cast<off_t>(keep)) != 0) fail("truncate the cut line of", path);
    std::istringstream in(all.substr(0, keep));
    for (std::string line; std::getline(in, line);) existing_.push_back(line);
    if (::lseek(fd_, 0, SEEK_END) < 0) fail("seek", path);
}

LineFile::~LineFile() {
    if (fd_ >= 0) ::close(fd_);
}

void LineFile::append(const std::string& line) {
    const off_t before = ::lseek(fd_, 0, SEEK_END);
    try {
        write_all(fd_, line + "\n", path_);
        if (::fsync(fd_) != 0) fail("fsync", path_);
    } catch (...) {
        // no partial line stays behind for the next append to run into
        if (before >= 0 && ::ftruncate(fd_, before) == 0) ::lseek(fd_, before, SEEK_SET);
        throw;
    }
}

std::vector<std::string> split_csv(const std::string& line) {
    std::vector<std::string> out;
    std::string field;
    for (char c : line) {
        if (c == ',') {
            out.push_back(field);
            field.clear();
        } else {
            field += c;
        }
    }
    out.push_back(field);
    return out;
}

}  // namespace oph::trials

#include "app/shell/recent_scenes.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>

namespace oph::app {

namespace fs = std::filesystem;

std::string RecentScenes::default_path() {
    if (const char* x = std::getenv("XDG_CONFIG_HOME"); x && *x) return (fs::path(x) / "op-haptics" / "recent-scenes.txt").string();
    if (const char* h = std::getenv("HOME"); h && *h) return (fs::path(h) / ".config" / "op-haptics" / "recent-scenes.txt").string();
    return "";
}

RecentScenes::RecentScenes(std::string path) : path_(path.empty() ? default_path() : std::move(path)) {
    std::ifstream in(path_);
    for (std::string line; std::getline(in, line) && list_.size() < kMax;)
        if (!line.empty() && std::find(list_.begin(), list_.end(), line) == list_.end()) list_.push_back(line);
}

std::string RecentScenes::add(const std::string& scene) {
    if (scene.empty() || scene.find('\n') != std::string::npos) return "";
    list_.erase(std::remove(list_.begin(), list_.end(), scene), list_.end());
    list_.insert(list_.begin(), scene);
    if (list_.size() > kMax) list_.resize(kMax);
    if (path_.empty()) return "recent scenes: neither XDG_CONFIG_HOME nor HOME is set: the list is not kept";
    std::error_code ec;
    fs::create_directories(fs::path(path_).parent_path(), ec);
    const std::string tmp = path_ + ".tmp";
    {
        std::ofstream out(tmp, std::ios::trunc);
        for (const std::string& s : list_) out << s << '\n';
        if (!out.flush()) return "recent scenes: cannot write " + tmp + ": " + std::strerror(errno);
    }
    fs::rename(tmp, path_, ec);
    return ec ? "recent scenes: cannot write " + path_ + ": " + ec.message() : "";
}

}  // namespace oph::app

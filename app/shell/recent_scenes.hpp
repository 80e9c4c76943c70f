// The window's recent scenes (issue 15's habits): the scene files and names last loaded,
// newest first, at most 8, kept in a text file (one per line) between runs:
// $XDG_CONFIG_HOME/op-haptics/recent-scenes.txt, else ~/.config/op-haptics/. A file that
// cannot be read is an empty list; one that cannot be written is said once and the list
// lives on in memory. No GL, no ImGui.
#pragma once

#include <string>
#include <vector>

namespace oph::app {

class RecentScenes {
public:
    static constexpr std::size_t kMax = 8;
    /// Reads `path` ("" = the default place); missing or unreadable: empty.
    explicit RecentScenes(std::string path = "");

    /// `scene` to the front (once), the oldest beyond kMax dropped, then saved. "" when saved,
    /// else why not (naming the file).
    std::string add(const std::string& scene);
    const std::vector<std::string>& list() const { return list_; }
    const std::string& path() const { return path_; }

    /// The default file: $XDG_CONFIG_HOME/op-haptics/recent-scenes.txt or
    /// $HOME/.config/op-haptics/recent-scenes.txt ("" with neither set).
    static std::string default_path();

private:
    std::string path_;
    std::vector<std::string> list_;
};

}  // namespace oph::app

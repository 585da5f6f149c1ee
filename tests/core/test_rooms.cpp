// The rooms of core/ depend one way: files → capture → model (core/CMakeLists.txt), and so do
// the rooms of ui/ (ui/CMakeLists.txt, docs/architecture.md). A header or source that includes
// a room it may not use fails here, naming the file and the line.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <string>

namespace {

const std::map<std::string, int> kRoomLevel = {{"model", 0}, {"capture", 1}, {"files", 2}};

TEST(Rooms, IncludesPointOnlyDownward) {
  namespace fs = std::filesystem;
  const fs::path core = fs::path(ICOCAL_SOURCE_DIR) / "core";
  int files_checked = 0;
  for (const auto& [room, level] : kRoomLevel) {
    for (const auto& entry : fs::recursive_directory_iterator(core / room)) {
      if (!entry.is_regular_file()) continue;
      std::ifstream in(entry.path());
      std::string line;
      for (int number = 1; std::getline(in, line); ++number) {
        const std::string prefix = "#include \"core/";
        if (line.rfind(prefix, 0) != 0) continue;
        const std::string target =
            line.substr(prefix.size(), line.find('/', prefix.size()) - prefix.size());
        const auto it = kRoomLevel.find(target);
        ASSERT_NE(it, kRoomLevel.end())
            << entry.path() << ":" << number << " includes a header outside the rooms: " << line;
        EXPECT_LE(it->second, level) << entry.path() << ":" << number << " (room " << room
                                     << ") includes the room above it: " << line;
      }
      ++files_checked;
    }
  }
  EXPECT_GT(files_checked, 20);
}

// Which rooms of ui/ each room may include (its own always). app.cpp, the window, uses them all.
const std::map<std::string, std::set<std::string>> kUiRoomUses = {
    {"scene", {}},
    {"desktop", {"scene"}},
    {"render", {"scene"}},
    {"control", {"desktop", "scene"}},
    {"panels", {"control", "desktop", "render", "scene"}},
};

TEST(Rooms, UiRoomsIncludeOnlyTheRoomsTheyUse) {
  namespace fs = std::filesystem;
  const fs::path ui = fs::path(ICOCAL_SOURCE_DIR) / "ui";
  int files_checked = 0;
  for (const auto& entry : fs::directory_iterator(ui)) {
    if (entry.is_directory()) {
      EXPECT_TRUE(kUiRoomUses.count(entry.path().filename().string()))
          << entry.path() << " is a room of ui/ this test does not know: add it to kUiRoomUses";
    }
  }
  for (const auto& [room, uses] : kUiRoomUses) {
    for (const auto& entry : fs::recursive_directory_iterator(ui / room)) {
      if (!entry.is_regular_file()) continue;
      std::ifstream in(entry.path());
      std::string line;
      for (int number = 1; std::getline(in, line); ++number) {
        const std::string prefix = "#include \"ui/";
        if (line.rfind(prefix, 0) != 0) continue;
        const std::size_t slash = line.find('/', prefix.size());
        ASSERT_NE(slash, std::string::npos)
            << entry.path() << ":" << number << " includes a file outside the rooms: " << line;
        const std::string target = line.substr(prefix.size(), slash - prefix.size());
        EXPECT_TRUE(target == room || uses.count(target))
            << entry.path() << ":" << number << " (room " << room << ") includes room " << target
            << ", which it may not use: " << line;
      }
      ++files_checked;
    }
  }
  EXPECT_GT(files_checked, 40);
}

}  // namespace

// The rooms of core/ depend one way: files → capture → model (core/CMakeLists.txt). A header
// or source that includes a room above its own fails here, naming the file and the line.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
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

}  // namespace

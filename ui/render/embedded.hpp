// Files embedded into the app at build time (ui/render/embed_files.cmake): GLSL shaders from
// shaders/ and meshes from assets/meshes/, so the app runs from any directory.
#pragma once

#include <optional>
#include <string_view>
#include <vector>

namespace icocal::ui {

/// Contents of an embedded file by its repository path ("shaders/sphere.frag"), or nullopt.
std::optional<std::string_view> embeddedFile(std::string_view name);

/// Repository paths of all embedded files.
std::vector<std::string_view> embeddedFileNames();

}  // namespace icocal::ui

// 2D drawing that is baked into a cached 3D image instead of being drawn every frame.
//
// The sphere view's markers, observation dots, axis labels and legend change only when a pose
// is captured or the camera moves, yet drawing them with ImGui every frame cost 3.4 ms of the
// 12 ms frame on Mesa's llvmpipe. The view records them into an Overlay each frame (cheap, on
// the CPU); the renderer rasterises it into the view's image, and only when its fingerprint
// differs from the one the image was drawn with.
#pragma once

#include <cstdint>

#include <imgui.h>

namespace icocal::ui {

class Overlay {
 public:
  Overlay();
  Overlay(const Overlay&) = delete;
  Overlay& operator=(const Overlay&) = delete;

  /// Empties the overlay and returns a draw list for the rectangle at `origin` of `size`
  /// (screen coordinates, as the window's own draw list uses), clipped to it. Needs a current
  /// ImGui frame (for the font).
  ImDrawList* begin(ImVec2 origin, ImVec2 size);

  /// A 64-bit fingerprint of everything drawn (vertices, indices, clip rectangles, textures):
  /// equal fingerprints draw the same picture.
  std::uint64_t fingerprint() const;

  /// The overlay as draw data for ImGui's renderer backend, mapping the rectangle onto a
  /// framebuffer of size × scale pixels.
  ImDrawData* drawData(ImVec2 framebuffer_scale);

  bool empty() const { return list_.VtxBuffer.Size == 0; }

 private:
  ImDrawList list_;
  ImDrawList* lists_[1];
  ImDrawData data_;
  ImVec2 origin_{0, 0}, size_{0, 0};
};

}  // namespace icocal::ui

#include "ui/render/overlay.hpp"

#include <cstddef>

namespace icocal::ui {

namespace {

/// FNV-1a, 64-bit.
class Fingerprint {
 public:
  void add(const void* data, std::size_t size) {
    const auto* bytes = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < size; ++i) {
      hash_ ^= bytes[i];
      hash_ *= 0x100000001b3ull;
    }
  }
  template <typename T>
  void add(const T& value) {
    add(&value, sizeof value);
  }
  std::uint64_t value() const { return hash_; }

 private:
  std::uint64_t hash_ = 0xcbf29ce484222325ull;
};

}  // namespace

Overlay::Overlay() : list_(nullptr), lists_{&list_} {}

ImDrawList* Overlay::begin(ImVec2 origin, ImVec2 size) {
  origin_ = origin;
  size_ = size;
  list_._Data = ImGui::GetDrawListSharedData();
  list_._ResetForNewFrame();
  list_.PushTextureID(ImGui::GetIO().Fonts->TexID);
  list_.PushClipRect(origin, ImVec2(origin.x + size.x, origin.y + size.y));
  return &list_;
}

std::uint64_t Overlay::fingerprint() const {
  Fingerprint f;
  f.add(origin_);
  f.add(size_);
  // ImDrawVert and ImDrawIdx have no padding; ImDrawCmd's fields are hashed one by one.
  f.add(list_.VtxBuffer.Data, sizeof(ImDrawVert) * static_cast<std::size_t>(list_.VtxBuffer.Size));
  f.add(list_.IdxBuffer.Data, sizeof(ImDrawIdx) * static_cast<std::size_t>(list_.IdxBuffer.Size));
  for (const ImDrawCmd& cmd : list_.CmdBuffer) {
    f.add(cmd.ClipRect);
    f.add(cmd.TextureId);
    f.add(cmd.VtxOffset);
    f.add(cmd.IdxOffset);
    f.add(cmd.ElemCount);
  }
  return f.value();
}

ImDrawData* Overlay::drawData(ImVec2 framebuffer_scale) {
  data_.Clear();
  data_.Valid = true;
  data_.CmdLists = lists_;
  data_.CmdListsCount = 1;
  data_.TotalVtxCount = list_.VtxBuffer.Size;
  data_.TotalIdxCount = list_.IdxBuffer.Size;
  data_.DisplayPos = origin_;
  data_.DisplaySize = size_;
  data_.FramebufferScale = framebuffer_scale;
  return &data_;
}

}  // namespace icocal::ui

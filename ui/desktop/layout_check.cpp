#include "ui/desktop/layout_check.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

#include <map>
#include <utility>

#include <imgui.h>

namespace icocal::ui {

namespace {

float overlapArea(const Rect& a, const Rect& b) {
  const float w = std::min(a.x + a.w, b.x + b.w) - std::max(a.x, b.x);
  const float h = std::min(a.y + a.h, b.y + b.h) - std::max(a.y, b.y);
  return w > 0 && h > 0 ? w * h : 0.0f;
}

bool inside(const Rect& inner, const Rect& outer, float slack) {
  return inner.x >= outer.x - slack && inner.y >= outer.y - slack &&
         inner.x + inner.w <= outer.x + outer.w + slack &&
         inner.y + inner.h <= outer.y + outer.h + slack;
}

std::string where(const Rect& r) {
  char text[64];
  std::snprintf(text, sizeof text, "(%.0f, %.0f)", r.x, r.y);
  return text;
}

}  // namespace

std::vector<std::string> checkLayout(const FrameLayout& f) {
  std::vector<std::string> problems;
  for (const PanelBox& p : f.panels) {
    if (p.hidden_x > 0.5f)
      problems.push_back(p.name + ": " + std::to_string(static_cast<int>(p.hidden_x)) +
                         " px of content cut at the right edge");
    if (p.hidden_y > 0.5f)
      problems.push_back(p.name + ": " + std::to_string(static_cast<int>(p.hidden_y)) +
                         " px of content below the bottom edge");
    if (p.rect.x < -0.5f || p.rect.y < -0.5f || p.rect.x + p.rect.w > f.width + 0.5f ||
        p.rect.y + p.rect.h > f.height + 0.5f)
      problems.push_back(p.name + ": outside the window");
  }
  std::size_t out = 0, overlaps = 0, cut = 0;
  for (std::size_t i = 0; i < f.glyphs.size(); ++i) {
    const GlyphBox& g = f.glyphs[i];
    if (g.cut && cut++ < 5)
      problems.push_back(
          (g.panel >= 0 ? f.panels[static_cast<std::size_t>(g.panel)].name : "the menu bar") +
          ": text cut at " + where(g.rect));
    if (g.panel >= 0 && !inside(g.rect, f.panels[static_cast<std::size_t>(g.panel)].rect, 1.0f)) {
      if (out++ < 5)
        problems.push_back(f.panels[static_cast<std::size_t>(g.panel)].name +
                           ": text leaves the panel at " + where(g.rect));
    }
    for (std::size_t j = i + 1; j < f.glyphs.size(); ++j) {
      const GlyphBox& h = f.glyphs[j];
      if (g.panel == h.panel && std::abs(g.sequence - h.sequence) <= 1) continue;  // neighbours
      const float a = overlapArea(g.rect, h.rect);
      if (a <= 0.0f) continue;
      const float smaller = std::min(g.rect.w * g.rect.h, h.rect.w * h.rect.h);
      if (a > 0.3f * smaller && overlaps++ < 5) {
        const std::string in =
            g.panel >= 0 ? f.panels[static_cast<std::size_t>(g.panel)].name : "the menu bar";
        problems.push_back(in + ": two texts overlap at " + where(g.rect) + " (glyph " +
                           std::to_string(g.sequence) + ", " + std::to_string(g.rect.w) + "x" +
                           std::to_string(g.rect.h) + ") and " + where(h.rect) + " (glyph " +
                           std::to_string(h.sequence) + ")");
      }
    }
  }
  if (cut > 5) problems.push_back(std::to_string(cut - 5) + " more glyphs cut");
  if (out > 5) problems.push_back(std::to_string(out - 5) + " more glyphs leave their panel");
  if (overlaps > 5) problems.push_back(std::to_string(overlaps - 5) + " more overlapping glyphs");
  return problems;
}

namespace {

// Where the font atlas keeps what is not a glyph (its white pixel, its band of baked lines) and
// which character each glyph is, by its top-left UV.
struct AtlasIndex {
  ImVec2 white_uv;
  float lines_u0 = 2.0f, lines_u1 = -1.0f, lines_v0 = 2.0f, lines_v1 = -1.0f;
  std::map<std::pair<float, float>, unsigned> glyph_at;

  bool inLines(const ImVec2& uv) const {
    return uv.x >= lines_u0 - 1e-6f && uv.x <= lines_u1 + 1e-6f && uv.y >= lines_v0 - 1e-6f &&
           uv.y <= lines_v1 + 1e-6f;
  }
};

AtlasIndex atlasIndex(const ImGuiIO& io) {
  AtlasIndex atlas;
  atlas.white_uv = ImGui::GetFontTexUvWhitePixel();
  for (const ImVec4& l : io.Fonts->TexUvLines) {
    atlas.lines_u0 = std::min({atlas.lines_u0, l.x, l.z});
    atlas.lines_u1 = std::max({atlas.lines_u1, l.x, l.z});
    atlas.lines_v0 = std::min({atlas.lines_v0, l.y, l.w});
    atlas.lines_v1 = std::max({atlas.lines_v1, l.y, l.w});
  }
  for (const ImFont* f : io.Fonts->Fonts)
    for (const ImFontGlyph& g : f->Glyphs)
      if (g.Visible) atlas.glyph_at.emplace(std::make_pair(g.U0, g.V0), g.Codepoint);
  return atlas;
}

// The panel a draw list belongs to: its own list, or one of its child windows ("Capture/poses_…":
// a scrolling table, whose rows are clipped at its edges by design, `child`). -1: none.
int ownerPanel(const ImDrawList* list, const std::vector<PanelBox>& panels, bool& child) {
  int panel = -1;
  child = false;
  for (std::size_t p = 0; p < panels.size() && list->_OwnerName; ++p) {
    const std::string& name = panels[p].name;
    if (std::strcmp(list->_OwnerName, name.c_str()) == 0) panel = static_cast<int>(p);
    if (std::strncmp(list->_OwnerName, name.c_str(), name.size()) == 0 &&
        list->_OwnerName[name.size()] == '/')
      panel = static_cast<int>(p), child = true;
  }
  return panel;
}

// Tooltips and popups cover the panels by design: not checked.
bool coversByDesign(const ImDrawList* list) {
  return list->_OwnerName && (std::strncmp(list->_OwnerName, "##Tooltip", 9) == 0 ||
                              std::strncmp(list->_OwnerName, "##Popup", 7) == 0 ||
                              std::strncmp(list->_OwnerName, "##Menu_", 7) == 0);
}

// The glyphs one draw command of `list` draws, into f.glyphs.
void collectGlyphs(const ImDrawList* list, const ImDrawCmd& cmd, const AtlasIndex& atlas, int panel,
                   bool child, int& sequence, FrameLayout& f) {
  // Glyphs are textured quads: four consecutive vertices indexed (a, a+1, a+2, a, a+2,
  // a+3), their UVs off the atlas' white pixel. Other shapes (rounded frames, lines) have
  // other index counts, so the scan steps one triangle at a time until a quad starts.
  for (unsigned k = 0; k + 5 < cmd.ElemCount;) {
    const ImDrawIdx* idx = list->IdxBuffer.Data + cmd.IdxOffset + k;
    const unsigned a = idx[0];
    const bool quad =
        idx[1] == a + 1 && idx[2] == a + 2 && idx[3] == a && idx[4] == a + 2 && idx[5] == a + 3;
    if (!quad) {
      k += 3;
      continue;
    }
    k += 6;
    const ImDrawVert& v0 = list->VtxBuffer[static_cast<int>(cmd.VtxOffset + a)];
    const ImDrawVert& v2 = list->VtxBuffer[static_cast<int>(cmd.VtxOffset + a + 2)];
    const bool white = std::abs(v0.uv.x - atlas.white_uv.x) < 1e-6f &&
                       std::abs(v0.uv.y - atlas.white_uv.y) < 1e-6f;
    if (white || (v0.uv.x == v2.uv.x && v0.uv.y == v2.uv.y)) continue;
    // Thick anti-aliased lines are textured quads too, from the atlas' baked line band.
    if (atlas.inLines(v0.uv) && atlas.inLines(v2.uv)) continue;
    float x0 = 1e9f, y0 = 1e9f, x1 = -1e9f, y1 = -1e9f;
    for (unsigned c = 0; c < 4; ++c) {
      const ImDrawVert& v = list->VtxBuffer[static_cast<int>(cmd.VtxOffset + a + c)];
      x0 = std::min(x0, v.pos.x), y0 = std::min(y0, v.pos.y);
      x1 = std::max(x1, v.pos.x), y1 = std::max(y1, v.pos.y);
    }
    // Only what is visible: ImGui's GPU clip rectangle hides the rest, and a glyph it
    // hides in part is text cut at an edge.
    const bool cut = !child && (x0 < cmd.ClipRect.x - 1 || y0 < cmd.ClipRect.y - 1 ||
                                x1 > cmd.ClipRect.z + 1 || y1 > cmd.ClipRect.w + 1);
    x0 = std::max(x0, cmd.ClipRect.x), y0 = std::max(y0, cmd.ClipRect.y);
    x1 = std::min(x1, cmd.ClipRect.z), y1 = std::min(y1, cmd.ClipRect.w);
    if (x1 <= x0 || y1 <= y0) continue;
    const auto g = atlas.glyph_at.find({std::min(v0.uv.x, v2.uv.x), std::min(v0.uv.y, v2.uv.y)});
    f.glyphs.push_back({Rect{x0, y0, x1 - x0, y1 - y0}, panel, sequence++, cut,
                        g == atlas.glyph_at.end() ? 0u : g->second});
  }
}

}  // namespace

FrameLayout collectLayout(const std::vector<PanelBox>& panels) {
  FrameLayout f;
  const ImGuiIO& io = ImGui::GetIO();
  f.width = io.DisplaySize.x;
  f.height = io.DisplaySize.y;
  f.panels = panels;
  const ImDrawData* data = ImGui::GetDrawData();
  if (!data) return f;
  const AtlasIndex atlas = atlasIndex(io);
  const ImTextureID font = io.Fonts->TexID;
  for (int l = 0; l < data->CmdListsCount; ++l) {
    const ImDrawList* list = data->CmdLists[l];
    bool child = false;
    const int panel = ownerPanel(list, panels, child);
    if (coversByDesign(list)) continue;
    int sequence = 0;
    for (const ImDrawCmd& cmd : list->CmdBuffer) {
      if (cmd.UserCallback || cmd.TextureId != font) continue;
      collectGlyphs(list, cmd, atlas, panel, child, sequence, f);
    }
  }
  return f;
}

std::vector<std::string> panelText(const FrameLayout& frame, int panel) {
  std::vector<const GlyphBox*> glyphs;
  for (const GlyphBox& g : frame.glyphs)
    if (g.panel == panel) glyphs.push_back(&g);
  std::stable_sort(glyphs.begin(), glyphs.end(),
                   [](const GlyphBox* a, const GlyphBox* b) { return a->sequence < b->sequence; });
  std::vector<std::string> lines;
  const GlyphBox* last = nullptr;
  const auto utf8 = [](std::string& out, unsigned c) {
    if (c == 0) c = '?';
    if (c < 0x80) {
      out += static_cast<char>(c);
    } else if (c < 0x800) {
      out += static_cast<char>(0xC0 | (c >> 6));
      out += static_cast<char>(0x80 | (c & 0x3F));
    } else {
      out += static_cast<char>(0xE0 | (c >> 12));
      out += static_cast<char>(0x80 | ((c >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (c & 0x3F));
    }
  };
  for (const GlyphBox* g : glyphs) {
    const float size = std::max(g->rect.h, last ? last->rect.h : 0.0f);
    const bool new_line =
        !last || g->rect.x < last->rect.x - 0.5f ||
        std::abs((g->rect.y + g->rect.h) - (last->rect.y + last->rect.h)) > 0.5f * size + 2.0f;
    if (new_line) {
      lines.emplace_back();
    } else if (g->rect.x - (last->rect.x + last->rect.w) > size / 3.0f) {
      lines.back() += ' ';
    }
    utf8(lines.back(), g->codepoint);
    last = g;
  }
  return lines;
}

}  // namespace icocal::ui

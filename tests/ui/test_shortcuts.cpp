#include <gtest/gtest.h>

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include "ui/control/shortcuts.hpp"
#include "ui/desktop/layout.hpp"
#include "ui/render/frame_stats.hpp"

namespace icocal::ui {
namespace {

TEST(Shortcuts, SpaceCapturesAndBackspaceUndoes) {
  EXPECT_EQ(actionForKey({GLFW_KEY_SPACE}, false), Action::kCapture);
  EXPECT_EQ(actionForKey({GLFW_KEY_BACKSPACE}, false), Action::kUndo);
  EXPECT_EQ(actionForKey({GLFW_KEY_Z, true}, false), Action::kUndo);
  EXPECT_EQ(actionForKey({GLFW_KEY_A}, false), Action::kToggleAutoCapture);
  EXPECT_EQ(actionForKey({GLFW_KEY_R}, false), Action::kResetView);
  EXPECT_EQ(actionForKey({GLFW_KEY_S, true}, false), Action::kSaveCalibration);
  EXPECT_EQ(actionForKey({GLFW_KEY_F1}, false), Action::kToggleHelp);
  EXPECT_EQ(actionForKey({GLFW_KEY_SLASH, false, true}, false), Action::kToggleHelp);
  EXPECT_EQ(actionForKey({GLFW_KEY_Q, true}, false), Action::kQuit);
}

TEST(Shortcuts, TypingIntoAFieldNeverCapturesOrUndoes) {
  EXPECT_FALSE(actionForKey({GLFW_KEY_SPACE}, true));
  EXPECT_FALSE(actionForKey({GLFW_KEY_BACKSPACE}, true));
  EXPECT_FALSE(actionForKey({GLFW_KEY_A}, true));
  EXPECT_EQ(actionForKey({GLFW_KEY_S, true}, true), Action::kSaveCalibration);
}

TEST(Shortcuts, ModifiersMatter) {
  EXPECT_FALSE(actionForKey({GLFW_KEY_S}, false));                   // plain S does nothing
  EXPECT_FALSE(actionForKey({GLFW_KEY_SLASH}, false));               // '/' is not '?'
  EXPECT_FALSE(actionForKey({GLFW_KEY_SPACE, false, true}, false));  // Shift+Space
  EXPECT_FALSE(actionForKey({GLFW_KEY_Q}, false));
}

TEST(Shortcuts, ActionsKeepTheOrderOfTheKeys) {
  const KeyPress keys[] = {{GLFW_KEY_BACKSPACE}, {GLFW_KEY_X}, {GLFW_KEY_SPACE}};
  const auto actions = actionsForKeys(keys, false);
  ASSERT_EQ(actions.size(), 2u);
  EXPECT_EQ(actions[0], Action::kUndo);
  EXPECT_EQ(actions[1], Action::kCapture);
}

TEST(Shortcuts, EveryRowIsDocumented) {
  for (const Shortcut& s : shortcuts()) {
    EXPECT_NE(std::string(s.keys), "");
    EXPECT_NE(std::string(s.description), "");
    EXPECT_EQ(actionForKey(s.press, false), s.action) << s.keys;
  }
}

TEST(FrameStats, MeanP95AndMax) {
  FrameStats stats;
  for (int i = 1; i <= 100; ++i) stats.add(i);
  EXPECT_DOUBLE_EQ(stats.meanMs(), 50.5);
  EXPECT_DOUBLE_EQ(stats.p95Ms(), 95.0);
  EXPECT_DOUBLE_EQ(stats.maxMs(), 100.0);
  EXPECT_NE(stats.summary().find("p95 95.00 ms"), std::string::npos);
  EXPECT_DOUBLE_EQ(FrameStats{}.p95Ms(), 0.0);
}

TEST(Layout, PanelsTileTheWindowWithoutOverlap) {
  for (const auto& [w, h] : {std::pair{1280.f, 800.f}, {1920.f, 1080.f}, {800.f, 600.f}}) {
    const Layout l = computeLayout(w, h, 24.0f, 1.0f, Settings{});
    const Rect rects[] = {l.device_panel, l.capture_panel, l.sphere_view,
                          l.device_view,  l.results_panel, l.export_panel};
    for (const Rect& r : rects) {
      EXPECT_GT(r.w, 50);
      EXPECT_GT(r.h, 50);
      EXPECT_GE(r.x, 0);
      EXPECT_GE(r.y, 24);
      EXPECT_LE(r.x + r.w, w + 0.5f);
      EXPECT_LE(r.y + r.h, h + 0.5f);
    }
    for (std::size_t i = 0; i < 6; ++i)
      for (std::size_t j = i + 1; j < 6; ++j) {
        const Rect& a = rects[i];
        const Rect& b = rects[j];
        const bool apart =
            a.x + a.w <= b.x || b.x + b.w <= a.x || a.y + a.h <= b.y || b.y + b.h <= a.y;
        EXPECT_TRUE(apart) << "panels " << i << " and " << j << " overlap at " << w << "x" << h;
      }
    EXPECT_GE(l.sphere_view.w, 0.39f * w);  // the sphere keeps at least 40 % of the width
  }
}

}  // namespace
}  // namespace icocal::ui

// The app's panels and views, each a unit with its own state and a draw(); makePanels() is
// the one place that lists them all, in drawing order.
#pragma once

#include <memory>
#include <vector>

namespace icocal::ui {

struct AppState;
class Renderer;

/// A panel or view of the app.
class Panel {
 public:
  virtual ~Panel() = default;
  /// Title shown in its window bar (and in the View menu).
  virtual const char* title() const = 0;
  /// Draws one frame of the panel from the state, recording what the user asked for.
  virtual void draw(AppState& state) = 0;
};

std::unique_ptr<Panel> makeMenuBar();
std::unique_ptr<Panel> makeDevicePanel();
std::unique_ptr<Panel> makeCapturePanel();
std::unique_ptr<Panel> makeSphereView(Renderer& renderer);
std::unique_ptr<Panel> makeDeviceView(Renderer& renderer);
std::unique_ptr<Panel> makeResultsPanel();
std::unique_ptr<Panel> makeExportPanel();
std::unique_ptr<Panel> makeGravityDialog();
std::unique_ptr<Panel> makeGuideOverlay();

/// Every panel, in the order they are drawn.
std::vector<std::unique_ptr<Panel>> makePanels(Renderer& renderer);

}  // namespace icocal::ui

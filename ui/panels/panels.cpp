// The one list of the app's panels and views, in drawing order.
#include "ui/panels/panels.hpp"

namespace icocal::ui {

std::vector<std::unique_ptr<Panel>> makePanels(Renderer& renderer) {
  std::vector<std::unique_ptr<Panel>> panels;
  panels.push_back(makeMenuBar());
  panels.push_back(makeDevicePanel());
  panels.push_back(makeCapturePanel());
  panels.push_back(makeSphereView(renderer));
  panels.push_back(makeDeviceView(renderer));
  panels.push_back(makeResultsPanel());
  panels.push_back(makeExportPanel());
  panels.push_back(makeGravityDialog());
  panels.push_back(makeGuideOverlay());  // last: modal over the rest
  return panels;
}

}  // namespace icocal::ui

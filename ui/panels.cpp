// The one list of the app's panels and views, in drawing order.
#include "ui/panels.hpp"

namespace icocal::ui {

std::vector<std::unique_ptr<Panel>> makePanels(Renderer& renderer) {
  std::vector<std::unique_ptr<Panel>> panels;
  panels.push_back(makeMenuBar());
  panels.push_back(makeSphereView(renderer));
  return panels;
}

}  // namespace icocal::ui

// The XDG desktop portal's file chooser (org.freedesktop.portal.FileChooser over the D-Bus
// session bus): the desktop's own dialog on GNOME, KDE and others, and the only one inside a
// Flatpak sandbox. ui/desktop/file_dialog.hpp prefers it to zenity and kdialog when a portal is on
// the bus.
#pragma once

#include <string>

#include "core/model/result.hpp"
#include "ui/desktop/file_dialog.hpp"

namespace icocal::ui {

/// True when the session bus has, or can start, org.freedesktop.portal.Desktop.
bool portalAvailable();

/// Shows `request` through the portal and waits for the person's answer: the chosen path, ""
/// when they cancelled, or an error when the portal could not be asked or answered with
/// something other than a local file. Blocks: call it beside the UI thread.
Result<std::string> runPortalDialog(const DialogRequest& request);

}  // namespace icocal::ui

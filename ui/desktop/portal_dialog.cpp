#include "ui/desktop/portal_dialog.hpp"

#include <gio/gio.h>

#include <filesystem>
#include <memory>
#include <random>

namespace icocal::ui {

namespace {

constexpr const char* kPortalName = "org.freedesktop.portal.Desktop";
constexpr const char* kPortalPath = "/org/freedesktop/portal/desktop";
constexpr const char* kFileChooser = "org.freedesktop.portal.FileChooser";
constexpr const char* kRequest = "org.freedesktop.portal.Request";

struct GObjectUnref {
  void operator()(gpointer p) const { g_object_unref(p); }
};
struct GVariantUnref {
  void operator()(GVariant* v) const { g_variant_unref(v); }
};
struct GErrorFree {
  void operator()(GError* e) const { g_error_free(e); }
};
using Connection = std::unique_ptr<GDBusConnection, GObjectUnref>;
using Variant = std::unique_ptr<GVariant, GVariantUnref>;
using ErrorPtr = std::unique_ptr<GError, GErrorFree>;

/// A connection of this call's own to the session bus (not GIO's shared one, whose signals
/// would go to whichever thread first used it), or null.
Connection sessionBus(std::string* why) {
  GError* error = nullptr;
  gchar* address = g_dbus_address_get_for_bus_sync(G_BUS_TYPE_SESSION, nullptr, &error);
  if (!address) {
    if (why) *why = error ? error->message : "no session bus";
    if (error) g_error_free(error);
    return nullptr;
  }
  GDBusConnection* c = g_dbus_connection_new_for_address_sync(
      address,
      static_cast<GDBusConnectionFlags>(G_DBUS_CONNECTION_FLAGS_AUTHENTICATION_CLIENT |
                                        G_DBUS_CONNECTION_FLAGS_MESSAGE_BUS_CONNECTION),
      nullptr, nullptr, &error);
  g_free(address);
  if (!c) {
    if (why) *why = error ? error->message : "cannot connect to the session bus";
    if (error) g_error_free(error);
    return nullptr;
  }
  return Connection(c);
}

/// Calls a method of the bus itself that answers one value.
Variant busCall(GDBusConnection* c, const char* method, GVariant* parameters, const char* reply) {
  GVariant* r = g_dbus_connection_call_sync(
      c, "org.freedesktop.DBus", "/org/freedesktop/DBus", "org.freedesktop.DBus", method,
      parameters, G_VARIANT_TYPE(reply), G_DBUS_CALL_FLAGS_NONE, 2000, nullptr, nullptr);
  return Variant(r);
}

bool nameOnBus(GDBusConnection* c, const char* name) {
  if (Variant owner = busCall(c, "NameHasOwner", g_variant_new("(s)", name), "(b)")) {
    gboolean has = FALSE;
    g_variant_get(owner.get(), "(b)", &has);
    if (has) return true;
  }
  Variant names = busCall(c, "ListActivatableNames", nullptr, "(as)");
  if (!names) return false;
  GVariantIter* iter = nullptr;
  g_variant_get(names.get(), "(as)", &iter);
  bool found = false;
  const gchar* n = nullptr;
  while (g_variant_iter_loop(iter, "&s", &n))
    if (std::string(n) == name) found = true;
  g_variant_iter_free(iter);
  return found;
}

/// "/org/freedesktop/portal/desktop/request/SENDER/TOKEN", the path the portal's Request for
/// this call will have (the sender's unique name without ':' and with '.' as '_').
std::string requestPath(GDBusConnection* c, const std::string& token) {
  std::string sender = g_dbus_connection_get_unique_name(c);
  if (!sender.empty() && sender[0] == ':') sender.erase(0, 1);
  for (char& ch : sender)
    if (ch == '.') ch = '_';
  return std::string(kPortalPath) + "/request/" + sender + "/" + token;
}

GVariant* bytestring(const std::string& s) {
  return g_variant_new_bytestring(s.c_str());
}

/// The call's options (a{sv}) for `request`.
GVariant* options(const DialogRequest& r, const std::string& token) {
  GVariantBuilder b;
  g_variant_builder_init(&b, G_VARIANT_TYPE_VARDICT);
  g_variant_builder_add(&b, "{sv}", "handle_token", g_variant_new_string(token.c_str()));
  g_variant_builder_add(&b, "{sv}", "modal", g_variant_new_boolean(TRUE));
  if (!r.filter_glob.empty()) {
    // a(sa(us)): each filter a name and its patterns; 0 = a glob.
    GVariantBuilder filters;
    g_variant_builder_init(&filters, G_VARIANT_TYPE("a(sa(us))"));
    GVariantBuilder ours;
    g_variant_builder_init(&ours, G_VARIANT_TYPE("a(us)"));
    g_variant_builder_add(&ours, "(us)", 0u, r.filter_glob.c_str());
    g_variant_builder_add(&filters, "(s@a(us))", r.filter_name.c_str(),
                          g_variant_builder_end(&ours));
    GVariantBuilder all;
    g_variant_builder_init(&all, G_VARIANT_TYPE("a(us)"));
    g_variant_builder_add(&all, "(us)", 0u, "*");
    g_variant_builder_add(&filters, "(s@a(us))", "All files", g_variant_builder_end(&all));
    g_variant_builder_add(&b, "{sv}", "filters", g_variant_builder_end(&filters));
  }
  if (!r.initial_path.empty()) {
    const std::filesystem::path p(r.initial_path);
    if (r.kind == DialogKind::kSave) {
      if (p.has_filename())
        g_variant_builder_add(&b, "{sv}", "current_name",
                              g_variant_new_string(p.filename().c_str()));
      if (p.has_parent_path())
        g_variant_builder_add(&b, "{sv}", "current_folder", bytestring(p.parent_path()));
    } else {
      g_variant_builder_add(&b, "{sv}", "current_folder", bytestring(p.string()));
    }
  }
  return g_variant_builder_end(&b);
}

struct Answer {
  bool done = false;
  guint32 response = 2;
  Variant results;
};

void onResponse(GDBusConnection*, const gchar*, const gchar*, const gchar*, const gchar*,
                GVariant* parameters, gpointer data) {
  auto* a = static_cast<Answer*>(data);
  GVariant* results = nullptr;
  g_variant_get(parameters, "(u@a{sv})", &a->response, &results);
  a->results.reset(results);
  a->done = true;
}

}  // namespace

bool portalAvailable() {
  Connection c = sessionBus(nullptr);
  return c && nameOnBus(c.get(), kPortalName);
}

Result<std::string> runPortalDialog(const DialogRequest& request) {
  // Signals are dispatched in the context that is the thread's default when subscribing:
  // this call's own, iterated below until the answer comes.
  GMainContext* context = g_main_context_new();
  g_main_context_push_thread_default(context);
  struct PopContext {
    GMainContext* c;
    ~PopContext() {
      g_main_context_pop_thread_default(c);
      g_main_context_unref(c);
    }
  } pop{context};

  std::string why;
  Connection c = sessionBus(&why);
  if (!c) return Error{"the desktop's file dialog is not reachable (" + why + ")"};
  std::mt19937 random(std::random_device{}());
  const std::string token = "icocal" + std::to_string(random() % 1000000000u);
  const std::string path = requestPath(c.get(), token);
  Answer answer;
  // Subscribed before the call (the bus gets the match rule first), so that an answer sent
  // at once is not missed. Any sender: the path holds this call's own token.
  const guint subscription = g_dbus_connection_signal_subscribe(
      c.get(), nullptr, kRequest, "Response", path.c_str(), nullptr, G_DBUS_SIGNAL_FLAGS_NONE,
      onResponse, &answer, nullptr);

  const char* method = request.kind == DialogKind::kSave ? "SaveFile" : "OpenFile";
  GError* error = nullptr;
  Variant handle(g_dbus_connection_call_sync(
      c.get(), kPortalName, kPortalPath, kFileChooser, method,
      g_variant_new("(ss@a{sv})", "", request.title.c_str(), options(request, token)),
      G_VARIANT_TYPE("(o)"), G_DBUS_CALL_FLAGS_NONE, 30000, nullptr, &error));
  if (!handle) {
    ErrorPtr e(error);
    g_dbus_connection_signal_unsubscribe(c.get(), subscription);
    return Error{std::string("the desktop's file dialog did not open (") +
                 (e ? e->message : "no answer") + ")"};
  }
  // The person may take as long as they like: wait until the portal answers, or the
  // connection closes (the portal or the bus went away).
  while (!answer.done && !g_dbus_connection_is_closed(c.get()))
    g_main_context_iteration(context, TRUE);
  g_dbus_connection_signal_unsubscribe(c.get(), subscription);
  if (!answer.done) return Error{"the desktop's file dialog went away without an answer"};
  if (answer.response == 1) return std::string();  // cancelled
  if (answer.response != 0)
    return Error{"the desktop's file dialog ended without a choice (response " +
                 std::to_string(answer.response) + ")"};
  const gchar** uris = nullptr;
  if (!answer.results || !g_variant_lookup(answer.results.get(), "uris", "^a&s", &uris) || !uris ||
      !uris[0]) {
    g_free(uris);
    return Error{"the desktop's file dialog answered without a file"};
  }
  gchar* file = g_filename_from_uri(uris[0], nullptr, nullptr);
  const std::string uri = uris[0];
  g_free(uris);
  if (!file) return Error{"the desktop's file dialog chose " + uri + ", which is not a local file"};
  std::string chosen = file;
  g_free(file);
  return chosen;
}

}  // namespace icocal::ui

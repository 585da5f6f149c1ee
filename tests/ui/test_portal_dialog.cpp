// The desktop portal's file chooser over a real D-Bus session bus (a dbus-daemon of the
// test's own): a stand-in portal owns org.freedesktop.portal.Desktop on it, records what the
// app asked, and answers as the person would (a file, a cancel, a non-local URI). The app's
// side is the code that runs on a desktop.
#include <gio/gio.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <signal.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "tests/ui/x_server.hpp"
#include "ui/desktop/file_dialog.hpp"
#include "ui/desktop/portal_dialog.hpp"

namespace icocal::ui {
namespace {

using namespace std::chrono_literals;

/// A session bus of the test's own; DBUS_SESSION_BUS_ADDRESS points to it while it lives.
class SessionBus {
 public:
  SessionBus() {
    int fds[2];
    if (pipe(fds) != 0) return;
    pid_ = testing::spawnProcess({"dbus-daemon", "--session", "--nofork", "--nopidfile",
                                  "--print-address=" + std::to_string(fds[1])},
                                 {}, -1);
    close(fds[1]);
    char buffer[512];
    std::string line;
    const auto end = std::chrono::steady_clock::now() + 20s;
    while (line.find('\n') == std::string::npos && std::chrono::steady_clock::now() < end) {
      const ssize_t n = read(fds[0], buffer, sizeof buffer);
      if (n <= 0) break;
      line.append(buffer, static_cast<std::size_t>(n));
    }
    close(fds[0]);
    if (const auto nl = line.find('\n'); nl != std::string::npos) address_ = line.substr(0, nl);
    const char* old = std::getenv("DBUS_SESSION_BUS_ADDRESS");
    if (old) old_ = old;
    had_old_ = old != nullptr;
    setenv("DBUS_SESSION_BUS_ADDRESS", address_.c_str(), 1);
  }
  ~SessionBus() {
    if (had_old_)
      setenv("DBUS_SESSION_BUS_ADDRESS", old_.c_str(), 1);
    else
      unsetenv("DBUS_SESSION_BUS_ADDRESS");
    if (pid_ > 0) {
      kill(pid_, SIGTERM);
      testing::waitForExit(pid_);
    }
  }
  const std::string& address() const { return address_; }

 private:
  pid_t pid_ = -1;
  std::string address_, old_;
  bool had_old_ = false;
};

constexpr const char* kIntrospection = R"(<node>
  <interface name="org.freedesktop.portal.FileChooser">
    <method name="OpenFile">
      <arg type="s" name="parent_window" direction="in"/>
      <arg type="s" name="title" direction="in"/>
      <arg type="a{sv}" name="options" direction="in"/>
      <arg type="o" name="handle" direction="out"/>
    </method>
    <method name="SaveFile">
      <arg type="s" name="parent_window" direction="in"/>
      <arg type="s" name="title" direction="in"/>
      <arg type="a{sv}" name="options" direction="in"/>
      <arg type="o" name="handle" direction="out"/>
    </method>
  </interface>
</node>)";

/// What the stand-in portal was asked, and how it answers.
struct Asked {
  std::string method, title, current_name, current_folder, filter_name, filter_glob;
  bool modal = false;
};

/// The stand-in portal: owns org.freedesktop.portal.Desktop on the test's bus and answers
/// each request with `response` and `uri` (after `delay`, as a person takes time).
class StandInPortal {
 public:
  StandInPortal(const std::string& address, guint32 response, std::string uri)
      : response_(response), uri_(std::move(uri)) {
    thread_ = std::thread([this, address] { run(address); });
    std::unique_lock lock(mutex_);
    ready_cv_.wait_for(lock, 20s, [this] { return ready_; });
  }
  ~StandInPortal() {
    if (loop_) g_main_loop_quit(loop_);
    thread_.join();
  }
  bool owned() const { return owned_; }
  std::vector<Asked> asked() {
    std::lock_guard lock(mutex_);
    return asked_;
  }

 private:
  static void onCall(GDBusConnection* c, const gchar* sender, const gchar*, const gchar*,
                     const gchar* method, GVariant* parameters, GDBusMethodInvocation* invocation,
                     gpointer data) {
    auto* self = static_cast<StandInPortal*>(data);
    const gchar* parent = nullptr;
    const gchar* title = nullptr;
    GVariant* options = nullptr;
    g_variant_get(parameters, "(&s&s@a{sv})", &parent, &title, &options);
    Asked a;
    a.method = method;
    a.title = title;
    const gchar* token = "t";
    g_variant_lookup(options, "handle_token", "&s", &token);
    const gchar* name = nullptr;
    if (g_variant_lookup(options, "current_name", "&s", &name)) a.current_name = name;
    if (GVariant* folder =
            g_variant_lookup_value(options, "current_folder", G_VARIANT_TYPE("ay"))) {
      a.current_folder = g_variant_get_bytestring(folder);
      g_variant_unref(folder);
    }
    gboolean modal = FALSE;
    if (g_variant_lookup(options, "modal", "b", &modal)) a.modal = modal;
    if (GVariant* filters =
            g_variant_lookup_value(options, "filters", G_VARIANT_TYPE("a(sa(us))"))) {
      if (g_variant_n_children(filters) > 0) {
        GVariant* first = g_variant_get_child_value(filters, 0);
        const gchar* fname = nullptr;
        GVariant* patterns = nullptr;
        g_variant_get(first, "(&s@a(us))", &fname, &patterns);
        a.filter_name = fname;
        if (g_variant_n_children(patterns) > 0) {
          guint32 kind = 9;
          const gchar* glob = nullptr;
          g_variant_get_child(patterns, 0, "(u&s)", &kind, &glob);
          if (kind == 0) a.filter_glob = glob;
        }
        g_variant_unref(patterns);
        g_variant_unref(first);
      }
      g_variant_unref(filters);
    }
    std::string s = sender;
    s.erase(0, 1);
    for (char& ch : s)
      if (ch == '.') ch = '_';
    const std::string path = "/org/freedesktop/portal/desktop/request/" + s + "/" + token;
    g_variant_unref(options);
    {
      std::lock_guard lock(self->mutex_);
      self->asked_.push_back(a);
    }
    g_dbus_method_invocation_return_value(invocation, g_variant_new("(o)", path.c_str()));
    // The person answers a moment later, from the portal's own main loop.
    auto* answer = new std::pair<StandInPortal*, std::string>(self, path);
    g_object_ref(c);
    self->pending_ = c;
    // (g_timeout_add would attach to the global default context, which nothing iterates.)
    GSource* later = g_timeout_source_new(50);
    g_source_set_callback(
        later,
        [](gpointer p) -> gboolean {
          auto* ans = static_cast<std::pair<StandInPortal*, std::string>*>(p);
          ans->first->respond(ans->second);
          delete ans;
          return G_SOURCE_REMOVE;
        },
        answer, nullptr);
    g_source_attach(later, g_main_context_get_thread_default());
    g_source_unref(later);
  }

  void respond(const std::string& path) {
    GVariantBuilder results;
    g_variant_builder_init(&results, G_VARIANT_TYPE_VARDICT);
    if (response_ == 0) {
      const gchar* uris[] = {uri_.c_str(), nullptr};
      g_variant_builder_add(&results, "{sv}", "uris", g_variant_new_strv(uris, -1));
    }
    g_dbus_connection_emit_signal(
        pending_, nullptr, path.c_str(), "org.freedesktop.portal.Request", "Response",
        g_variant_new("(u@a{sv})", response_, g_variant_builder_end(&results)), nullptr);
    g_dbus_connection_flush_sync(pending_, nullptr, nullptr);
    g_object_unref(pending_);
    pending_ = nullptr;
  }

  void run(const std::string& address) {
    GMainContext* context = g_main_context_new();
    g_main_context_push_thread_default(context);
    GDBusConnection* c = g_dbus_connection_new_for_address_sync(
        address.c_str(),
        static_cast<GDBusConnectionFlags>(G_DBUS_CONNECTION_FLAGS_AUTHENTICATION_CLIENT |
                                          G_DBUS_CONNECTION_FLAGS_MESSAGE_BUS_CONNECTION),
        nullptr, nullptr, nullptr);
    GDBusNodeInfo* node = g_dbus_node_info_new_for_xml(kIntrospection, nullptr);
    static const GDBusInterfaceVTable vtable{onCall, nullptr, nullptr, {}};
    if (c && node) {
      g_dbus_connection_register_object(c, "/org/freedesktop/portal/desktop", node->interfaces[0],
                                        &vtable, this, nullptr, nullptr);
      GVariant* r = g_dbus_connection_call_sync(
          c, "org.freedesktop.DBus", "/org/freedesktop/DBus", "org.freedesktop.DBus", "RequestName",
          g_variant_new("(su)", "org.freedesktop.portal.Desktop", 4u), G_VARIANT_TYPE("(u)"),
          G_DBUS_CALL_FLAGS_NONE, 5000, nullptr, nullptr);
      if (r) {
        guint32 reply = 0;
        g_variant_get(r, "(u)", &reply);
        owned_ = reply == 1;  // DBUS_REQUEST_NAME_REPLY_PRIMARY_OWNER
        g_variant_unref(r);
      }
    }
    loop_ = g_main_loop_new(context, FALSE);
    {
      std::lock_guard lock(mutex_);
      ready_ = true;
    }
    ready_cv_.notify_all();
    g_main_loop_run(loop_);
    g_main_loop_unref(loop_);
    if (node) g_dbus_node_info_unref(node);
    if (c) {
      g_dbus_connection_close_sync(c, nullptr, nullptr);
      g_object_unref(c);
    }
    g_main_context_pop_thread_default(context);
    g_main_context_unref(context);
  }

  guint32 response_;
  std::string uri_;
  std::thread thread_;
  std::mutex mutex_;
  std::condition_variable ready_cv_;
  bool ready_ = false;
  std::atomic<bool> owned_{false};
  GMainLoop* loop_ = nullptr;
  GDBusConnection* pending_ = nullptr;
  std::vector<Asked> asked_;
};

DialogRequest saveRequest() {
  DialogRequest r;
  r.kind = DialogKind::kSave;
  r.title = "Save the calibration";
  r.initial_path = "/home/clinic/Documents/icocal/calibration.icocal.json";
  r.filter_name = "Calibration files";
  r.filter_glob = "*.icocal.json";
  return r;
}

TEST(PortalDialog, SaveAsksThePortalWithTheNameFolderAndFilterAndGetsThePath) {
  SessionBus bus;
  ASSERT_FALSE(bus.address().empty()) << "dbus-daemon did not start";
  EXPECT_FALSE(portalAvailable()) << "no portal on a fresh bus";
  StandInPortal portal(bus.address(), 0, "file:///home/clinic/Desktop/knee%20sensor.icocal.json");
  ASSERT_TRUE(portal.owned());
  EXPECT_TRUE(portalAvailable());
  auto chosen = runPortalDialog(saveRequest());
  ASSERT_TRUE(chosen) << chosen.error().message;
  EXPECT_EQ(*chosen, "/home/clinic/Desktop/knee sensor.icocal.json");
  const auto asked = portal.asked();
  ASSERT_EQ(asked.size(), 1u);
  EXPECT_EQ(asked[0].method, "SaveFile");
  EXPECT_EQ(asked[0].title, "Save the calibration");
  EXPECT_EQ(asked[0].current_name, "calibration.icocal.json");
  EXPECT_EQ(asked[0].current_folder, "/home/clinic/Documents/icocal");
  EXPECT_EQ(asked[0].filter_name, "Calibration files");
  EXPECT_EQ(asked[0].filter_glob, "*.icocal.json");
  EXPECT_TRUE(asked[0].modal);
}

TEST(PortalDialog, OpenStartsInTheFolderAndACancelIsAnEmptyAnswer) {
  SessionBus bus;
  ASSERT_FALSE(bus.address().empty());
  StandInPortal portal(bus.address(), 1, "");
  ASSERT_TRUE(portal.owned());
  DialogRequest r;
  r.kind = DialogKind::kOpen;
  r.title = "Open a session";
  r.initial_path = "/home/clinic/sessions";
  auto chosen = runPortalDialog(r);
  ASSERT_TRUE(chosen) << chosen.error().message;
  EXPECT_EQ(*chosen, "");
  const auto asked = portal.asked();
  ASSERT_EQ(asked.size(), 1u);
  EXPECT_EQ(asked[0].method, "OpenFile");
  EXPECT_EQ(asked[0].current_folder, "/home/clinic/sessions");
  EXPECT_EQ(asked[0].current_name, "");
}

TEST(PortalDialog, ANonLocalChoiceIsAnErrorThatSaysSo) {
  SessionBus bus;
  ASSERT_FALSE(bus.address().empty());
  StandInPortal portal(bus.address(), 0, "sftp://server/calibration.icocal.json");
  auto chosen = runPortalDialog(saveRequest());
  ASSERT_FALSE(chosen);
  EXPECT_NE(chosen.error().message.find("not a local file"), std::string::npos)
      << chosen.error().message;
}

TEST(PortalDialog, NoPortalOnTheBusIsAClearErrorAndTheAppUsesAnotherDialog) {
  SessionBus bus;
  ASSERT_FALSE(bus.address().empty());
  EXPECT_FALSE(portalAvailable());
  auto chosen = runPortalDialog(saveRequest());
  ASSERT_FALSE(chosen);
  EXPECT_NE(chosen.error().message.find("did not open"), std::string::npos)
      << chosen.error().message;
  // The app's choice of dialog: the portal only when one is there.
  setenv("ICOCAL_FILE_DIALOG", "portal", 1);
  EXPECT_EQ(desktopFileDialog(), "");
  {
    StandInPortal portal(bus.address(), 1, "");
    EXPECT_EQ(desktopFileDialog(), "portal");
  }
  unsetenv("ICOCAL_FILE_DIALOG");
}

TEST(PortalDialog, TheFileDialogGoesThroughThePortalBesideTheUiThread) {
  SessionBus bus;
  ASSERT_FALSE(bus.address().empty());
  StandInPortal portal(bus.address(), 0, "file:///tmp/chosen.icocal.json");
  setenv("ICOCAL_FILE_DIALOG", "portal", 1);
  FileDialog dialog;
  ASSERT_TRUE(dialog.start(saveRequest()));
  std::optional<Result<std::string>> answer;
  for (int i = 0; i < 200 && !answer; ++i) {
    answer = dialog.poll();
    if (!answer) std::this_thread::sleep_for(25ms);
  }
  unsetenv("ICOCAL_FILE_DIALOG");
  ASSERT_TRUE(answer.has_value()) << "no answer in 5 s";
  ASSERT_TRUE(*answer) << answer->error().message;
  EXPECT_EQ(**answer, "/tmp/chosen.icocal.json");
}

}  // namespace
}  // namespace icocal::ui

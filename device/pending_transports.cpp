// Transports not built yet in this revision: opening them says so.
#include "device/factories.hpp"

namespace icocal::detail {
namespace {
class UnavailableSource final : public ImuSource {
 public:
  UnavailableSource(std::string what, const SourceOptions& o)
      : ImuSource(o), what_(std::move(what)) {}
  ~UnavailableSource() override { stop(); }
  Status open() override { return Error{what_ + " sources are not available in this build yet"}; }

 protected:
  void readerLoop(std::stop_token) override {}

 private:
  std::string what_;
};
}  // namespace
std::unique_ptr<ImuSource> makeUsbSource(std::uint16_t, std::uint16_t, const SourceOptions& o) {
  return std::make_unique<UnavailableSource>("usb", o);
}
void enumerateUsb(const SourceOptions&, std::vector<SourceEntry>&) {}
}  // namespace icocal::detail

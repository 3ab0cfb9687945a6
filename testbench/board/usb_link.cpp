#include "testbench/board/usb_link.h"

#include <libusb.h>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "sim/error.h"

namespace vpsim::board {
namespace {

[[noreturn]] void usb_fail(const char* what, int rc) {
  fail("UsbError", "{}: libusb {} ({})", what, libusb_error_name(rc),
       libusb_strerror(static_cast<libusb_error>(rc)));
}

// One libusb context and device list for the duration of a call.
struct Context {
  libusb_context* ctx = nullptr;
  libusb_device** list = nullptr;
  ssize_t n = 0;
  Context() {
    const int rc = libusb_init(&ctx);
    if (rc < 0) usb_fail("libusb_init", rc);
    n = libusb_get_device_list(ctx, &list);
    if (n < 0) {
      const int e = static_cast<int>(n);
      libusb_exit(ctx);
      usb_fail("libusb_get_device_list", e);
    }
  }
  ~Context() {
    if (list) libusb_free_device_list(list, 1);
    libusb_exit(ctx);
  }
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;
};

std::string location_of(libusb_device* d) {
  std::uint8_t ports[8];
  const int n = libusb_get_port_numbers(d, ports, 8);
  std::string s = fmt::format("{}", libusb_get_bus_number(d));
  for (int i = 0; i < n; ++i) s += fmt::format("{}{}", i == 0 ? '-' : '.', ports[i]);
  return s;
}

bool matches(libusb_device* d, std::uint16_t vid, std::uint16_t pid) {
  libusb_device_descriptor desc;
  if (libusb_get_device_descriptor(d, &desc) < 0) return false;
  return desc.idVendor == vid && desc.idProduct == pid;
}

// The bulk endpoints of an open, claimed board.
class UsbTransport final : public link::Transport {
 public:
  UsbTransport(std::unique_ptr<Context> c, libusb_device_handle* h, std::string location)
      : c_(std::move(c)), h_(h), location_(std::move(location)) {}
  ~UsbTransport() override {
    libusb_release_interface(h_, 0);
    libusb_close(h_);
  }
  void send(const std::vector<std::uint8_t>& bytes) override {
    std::size_t done = 0;
    while (done < bytes.size()) {
      int n = 0;
      const int len = static_cast<int>(std::min<std::size_t>(bytes.size() - done, 1 << 20));
      const int rc = libusb_bulk_transfer(
          h_, kEndpointOut, const_cast<std::uint8_t*>(bytes.data() + done), len, &n, kTimeoutMs);
      if (rc < 0) usb_fail(("bulk OUT to " + name()).c_str(), rc);
      done += static_cast<std::size_t>(n);
    }
  }
  std::size_t receive(std::uint8_t* buf, std::size_t max) override {
    if (max == 0) return 0;
    int n = 0;
    const int rc =
        libusb_bulk_transfer(h_, kEndpointIn, buf,
                             static_cast<int>(std::min<std::size_t>(max, 1 << 16)), &n, kTimeoutMs);
    if (rc == LIBUSB_ERROR_TIMEOUT) return static_cast<std::size_t>(n);
    if (rc < 0) usb_fail(("bulk IN from " + name()).c_str(), rc);
    return static_cast<std::size_t>(n);
  }
  std::string name() const override { return "USB " + location_; }

 private:
  static constexpr unsigned kTimeoutMs = 5000;
  std::unique_ptr<Context> c_;
  libusb_device_handle* h_;
  std::string location_;
};

}  // namespace

std::string vid_pid(std::uint16_t vid, std::uint16_t pid) {
  return fmt::format("{:04x}:{:04x}", vid, pid);
}

Enumeration list_boards(std::uint16_t vid, std::uint16_t pid) {
  Context c;
  Enumeration e;
  e.devices_seen = static_cast<std::size_t>(c.n);
  for (ssize_t i = 0; i < c.n; ++i)
    if (matches(c.list[i], vid, pid)) e.boards.push_back({location_of(c.list[i]), vid, pid});
  return e;
}

std::unique_ptr<link::Transport> open_board(const std::string& spec, std::uint16_t vid,
                                            std::uint16_t pid) {
  std::string want;
  if (spec == "usb")
    want = "";
  else if (spec.rfind("usb:", 0) == 0 && spec.size() > 4)
    want = spec.substr(4);
  else
    fail("BadOption", "--board {}: expected usb or usb:BUS-PORT (e.g. usb:3-1.2)", spec);
  auto c = std::make_unique<Context>();
  std::vector<libusb_device*> found;
  std::vector<std::string> where;
  for (ssize_t i = 0; i < c->n; ++i)
    if (matches(c->list[i], vid, pid)) {
      where.push_back(location_of(c->list[i]));
      if (want.empty() || where.back() == want) found.push_back(c->list[i]);
    }
  if (where.empty())
    fail("NoBoard",
         "no USB device with VID:PID {} found ({} USB devices seen; set the "
         "prototype's ids with --vid/--pid)",
         vid_pid(vid, pid), c->n);
  if (found.empty())
    fail("NoBoard", "no USB device with VID:PID {} at {} (boards at: {})", vid_pid(vid, pid), want,
         fmt::join(where, ", "));
  if (found.size() > 1)
    fail("AmbiguousBoard",
         "{} USB devices with VID:PID {} ({}): choose one with --board usb:BUS-PORT", found.size(),
         vid_pid(vid, pid), fmt::join(where, ", "));
  libusb_device_handle* h = nullptr;
  const std::string loc = location_of(found[0]);
  int rc = libusb_open(found[0], &h);
  if (rc < 0) usb_fail(("opening the board at " + loc).c_str(), rc);
  rc = libusb_claim_interface(h, 0);
  if (rc < 0) {
    libusb_close(h);
    usb_fail(("claiming interface 0 of the board at " + loc).c_str(), rc);
  }
  return std::make_unique<UsbTransport>(std::move(c), h, loc);
}

}  // namespace vpsim::board

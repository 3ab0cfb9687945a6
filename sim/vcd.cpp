#include "sim/vcd.h"

#include <algorithm>
#include <map>

#include "sim/error.h"

namespace vpsim {

VcdWriter::VcdWriter(const std::string& path)
    : file_(std::make_unique<std::ofstream>(path)), os_(file_.get()) {
  if (!*file_) fail("CantWrite", "cannot write VCD '{}'", path);
}

VcdWriter::VcdWriter(std::ostream& os) : os_(&os) {}

VcdWriter::~VcdWriter() {
  if (!header_done_ && !signals_.empty()) write_header();
  os_->flush();
}

int VcdWriter::add_signal(const std::string& scope, const std::string& name, int width) {
  if (header_done_) fail("VcdLate", "VCD signal '{}.{}' added after the first change", scope, name);
  if (width < 1 || width > 64)
    fail("BadParam", "VCD signal '{}' width {} not in 1..64", name, width);
  // Identifier codes: printable ASCII 33..126, base 94.
  std::string code;
  std::size_t n = signals_.size();
  do {
    code += static_cast<char>(33 + n % 94);
    n /= 94;
  } while (n);
  signals_.push_back({scope, name, code, width});
  return static_cast<int>(signals_.size() - 1);
}

void VcdWriter::write_header() {
  *os_ << "$timescale 1ps $end\n";
  // Group signals by scope; dotted scopes become nested modules, shared prefixes opened once.
  std::map<std::string, std::vector<const Signal*>> by_scope;
  for (const auto& s : signals_) by_scope[s.scope].push_back(&s);
  auto split = [](const std::string& scope) {
    std::vector<std::string> parts;
    std::size_t pos = 0;
    while (!scope.empty() && pos <= scope.size()) {
      std::size_t dot = std::min(scope.find('.', pos), scope.size());
      parts.push_back(scope.substr(pos, dot - pos));
      pos = dot + 1;
    }
    return parts;
  };
  std::vector<std::string> open;
  for (const auto& [scope, sigs] : by_scope) {
    std::vector<std::string> want = split(scope);
    std::size_t common = 0;
    while (common < open.size() && common < want.size() && open[common] == want[common]) ++common;
    for (std::size_t i = open.size(); i > common; --i) *os_ << "$upscope $end\n";
    for (std::size_t i = common; i < want.size(); ++i)
      *os_ << "$scope module " << want[i] << " $end\n";
    open = want;
    for (const Signal* s : sigs)
      *os_ << "$var wire " << s->width << " " << s->code << " " << s->name << " $end\n";
  }
  for (std::size_t i = open.size(); i > 0; --i) *os_ << "$upscope $end\n";
  *os_ << "$enddefinitions $end\n#0\n$dumpvars\n";
  for (auto& s : signals_) {
    write_value(s);
    s.written = true;
  }
  *os_ << "$end\n";
  header_done_ = true;
  time_written_ = true;
}

void VcdWriter::write_value(const Signal& s) {
  if (s.width == 1) {
    *os_ << (s.value & 1) << s.code << "\n";
    return;
  }
  std::string bits;
  for (int i = s.width - 1; i >= 0; --i) bits += ((s.value >> i) & 1) ? '1' : '0';
  auto first = bits.find('1');
  *os_ << "b" << (first == std::string::npos ? "0" : bits.substr(first)) << " " << s.code << "\n";
}

void VcdWriter::change(int signal, Tick t, std::uint64_t value) {
  if (signal < 0 || static_cast<std::size_t>(signal) >= signals_.size())
    fail("BadParam", "VCD signal handle {} unknown", signal);
  if (!header_done_) write_header();
  if (t < now_) fail("VcdTime", "VCD time went backwards ({} < {} ps)", t, now_);
  Signal& s = signals_[static_cast<std::size_t>(signal)];
  if (s.width < 64) value &= (std::uint64_t{1} << s.width) - 1;
  if (s.value == value) return;
  if (t != now_ || !time_written_) {
    *os_ << "#" << t << "\n";
    now_ = t;
    time_written_ = true;
  }
  s.value = value;
  write_value(s);
}

void VcdWriter::flush() {
  os_->flush();
}

}  // namespace vpsim

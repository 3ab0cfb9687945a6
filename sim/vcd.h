// vpsim VCD (IEEE 1364 value change dump) writer, for GTKWave.
//
// Declare signals first (a dotted scope, a name, a bit width), then report values with
// their time in picoseconds; only changes are written. Time must not go backwards.
#pragma once

#include <cstdint>
#include <fstream>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include "sim/clock.h"

namespace vpsim {

class VcdWriter {
 public:
  explicit VcdWriter(const std::string& path);  // writes to a file
  explicit VcdWriter(std::ostream& os);         // writes to a stream the caller owns
  ~VcdWriter();
  VcdWriter(const VcdWriter&) = delete;
  VcdWriter& operator=(const VcdWriter&) = delete;

  // Returns a signal handle. Only before the first change().
  int add_signal(const std::string& scope, const std::string& name, int width);
  void change(int signal, Tick t_ps, std::uint64_t value);
  void flush();

 private:
  struct Signal {
    std::string scope, name, code;
    int width;
    std::uint64_t value = 0;
    bool written = false;
  };
  void write_header();
  void write_value(const Signal& s);
  std::unique_ptr<std::ofstream> file_;
  std::ostream* os_;
  std::vector<Signal> signals_;
  bool header_done_ = false;
  Tick now_ = 0;
  bool time_written_ = false;
};

}  // namespace vpsim

// RowPolicy — whether a bank stays open after a column access.
//
// Swappable by name ("memory.row_policy"): "open" keeps the row open until a conflicting
// request needs the bank (or refresh); "closed" closes it with auto-precharge (RDA/WRA)
// on the last queued access to that row.
#pragma once

#include <memory>
#include <string>

namespace vpsim::memory {

class RowPolicy {
 public:
  virtual ~RowPolicy() = default;
  virtual const char* name() const = 0;
  // After this access, `more_hits` other queued requests still hit the row.
  virtual bool auto_precharge(int more_hits) const = 0;
};

class OpenRowPolicy final : public RowPolicy {
 public:
  static constexpr const char* kName = "open";
  const char* name() const override { return kName; }
  bool auto_precharge(int) const override { return false; }
};

class ClosedRowPolicy final : public RowPolicy {
 public:
  static constexpr const char* kName = "closed";
  const char* name() const override { return kName; }
  bool auto_precharge(int more_hits) const override { return more_hits == 0; }
};

std::unique_ptr<RowPolicy> make_row_policy(const std::string& name);

}  // namespace vpsim::memory

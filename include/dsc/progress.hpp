#pragma once
// Progress reporting from library code without printing: long operations take a callback and
// the CLI draws the bar.
#include <cstddef>
#include <functional>
#include <string>

namespace dsc {

// done of total units finished; status is a short free text ("loss 0.31", "12.3 frames/s").
using ProgressFn = std::function<void(std::size_t done, std::size_t total, const std::string& status)>;

inline void report(const ProgressFn& fn, std::size_t done, std::size_t total,
                   const std::string& status = {}) {
  if (fn) fn(done, total, status);
}

}  // namespace dsc

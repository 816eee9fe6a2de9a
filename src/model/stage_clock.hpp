#pragma once
// Internal to src/model: the calling thread's CPU time per named stage of one describe, for the
// per-stage benchmark (bench/bench_describe_stages.cpp): CPU time, so that a machine shared with
// other work inflates it less than wall time. A lap costs one clock_gettime (~0.3 us); a null
// StageClock* costs one branch a stage.
#include <time.h>

#include <cstring>
#include <string>
#include <utility>
#include <vector>

namespace dsc::model {

class StageClock {
 public:
  // Starts the next lap now.
  void start() { last_ = now_ns(); }
  // Adds the time since the last start() or lap() to `stage` (a string literal) and starts the next.
  void lap(const char* stage) {
    const double now = now_ns();
    const double ns = now - last_;
    last_ = now;
    for (auto& t : totals_)
      if (t.first == stage || std::strcmp(t.first, stage) == 0) {
        t.second += ns;
        return;
      }
    totals_.emplace_back(stage, ns);
  }
  // Stages in the order first seen, with their summed nanoseconds.
  const std::vector<std::pair<const char*, double>>& totals() const { return totals_; }

 private:
  static double now_ns() {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return static_cast<double>(t.tv_sec) * 1e9 + static_cast<double>(t.tv_nsec);
  }
  double last_ = 0;
  std::vector<std::pair<const char*, double>> totals_;
};

inline void lap(StageClock* clock, const char* stage) {
  if (clock) clock->lap(stage);
}

}  // namespace dsc::model

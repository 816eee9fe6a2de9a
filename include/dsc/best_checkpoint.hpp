#pragma once
// The checkpoints of the Locus, SGPR and OverlapNet trainers: each model scored by a validation
// callback, the best one kept (ties: the earlier).
#include <cstddef>
#include <functional>
#include <utility>
#include <vector>

namespace dsc::train {

struct ScoredCheckpoint {
  int step = 0;
  double seconds = 0;     // training time so far (validation excluded)
  double loss = 0;        // mean loss of the round
  double validation = 0;  // the validation callback's score (higher is better)
};

template <class Model>
struct BestCheckpoint {
  explicit BestCheckpoint(Model initial) : best_model(std::move(initial)) {}

  std::vector<ScoredCheckpoint> checkpoints;  // the untrained network first (step 0)
  std::size_t best = 0;                       // highest validation; ties: the earlier
  Model best_model;

  // Scores m by validate (0 without one), records it, keeps it when it is the best so far, and
  // tells on_checkpoint.
  void add(Model m, int step, double seconds, double loss, const std::function<double(const Model&)>& validate,
           const std::function<void(const ScoredCheckpoint&)>& on_checkpoint) {
    const ScoredCheckpoint c{step, seconds, loss, validate ? validate(m) : 0.0};
    checkpoints.push_back(c);
    if (checkpoints.size() == 1 || c.validation > checkpoints[best].validation) {
      best = checkpoints.size() - 1;
      best_model = std::move(m);
    }
    if (on_checkpoint) on_checkpoint(c);
  }
};

}  // namespace dsc::train

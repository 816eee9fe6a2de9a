#pragma once
// The checkpoint schedule the Locus and SGPR trainers share (internal header of src/train).
#include <chrono>
#include <functional>

namespace dsc::train {

// Rounds of `steps` calls of step() (each returns its loss), each round followed by
// checkpoint(steps so far, training seconds so far, the round's mean loss): at most `rounds`
// rounds, and no round after the first starts that would end past budget_s (by the last
// round's time). Validation inside checkpoint() is not counted.
inline void train_in_rounds(int rounds, int steps, double budget_s, const std::function<double()>& step,
                            const std::function<void(int, double, double)>& checkpoint) {
  double seconds = 0, last_round = 0;
  int done = 0;
  for (int round = 0; round < rounds; ++round) {
    if (round > 0 && seconds + last_round > budget_s) break;
    const auto t0 = std::chrono::steady_clock::now();
    double loss_sum = 0;
    for (int s = 0; s < steps; ++s, ++done) loss_sum += step();
    last_round = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    seconds += last_round;
    checkpoint(done, seconds, loss_sum / steps);
  }
}

}  // namespace dsc::train

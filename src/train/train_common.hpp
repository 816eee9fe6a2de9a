#pragma once
// What the DSC trainer and the PointNetVLAD trainer share (internal torch header of src/train):
// the schedule, the epoch's queries, hard negative mining, the tuple layout and loss, the log.
#include <chrono>
#include <functional>
#include <vector>

#include <torch/torch.h>

#include "dsc/train.hpp"

namespace dsc::train {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t);

// Cosine from lr to lr * final over the whole run, as a function of the global step alone.
double scheduled_lr(const TrainConfig& c, std::int64_t step, std::int64_t total);
void set_lr(torch::optim::Adam& opt, double lr);

// The epoch's queries: a seeded shuffle of all queries, the first `count`.
std::vector<std::size_t> epoch_queries(const TrainConfig& config, const TrainingSet& set, int epoch, int count);
// The epoch's random mining pool of config.mining_pool frames (global indices).
std::vector<std::size_t> mining_pool(const TrainConfig& config, const TrainingSet& set, int epoch);
// For each query of `order`, up to 2 x hard_negatives negatives of the pool closest to it in
// descriptor space, closest first; desc: the queries' descriptors, then the pool's.
std::vector<std::vector<std::size_t>> hardest_negatives(const TrainConfig& config, const TrainingSet& set,
                                                        const std::vector<std::size_t>& order,
                                                        const std::vector<std::size_t>& pool,
                                                        const std::vector<std::vector<float>>& desc);
// Whether to stop before `epoch` (stop_after_epochs reached, or the time budget would be passed
// by another epoch as long as the last one).
bool stop_before_epoch(const TrainConfig& config, int epoch, int first_epoch, Clock::time_point run_start,
                       double last_epoch_seconds);
// The epoch's hard negatives (hardest_negatives over mining_pool; empty lists before
// hard_from_epoch or without hard negatives). describe: descriptors of the queries, then the
// pool, with the network as it is. seconds: the time it took.
std::vector<std::vector<std::size_t>> mine_hard_negatives(
    const TrainConfig& config, const TrainingSet& set, int epoch, const std::vector<std::size_t>& order,
    const std::function<std::vector<std::vector<float>>(const std::vector<FrameRef>&)>& describe, double& seconds);
// query, positives, negatives, other negative: the order of a tuple's rows in a batch.
std::vector<FrameRef> tuple_frames(const Tuple& t);
// Per-tuple lazy quadruplet losses [tuples] of descriptors [tuples * (P + N + 2), D] in that order.
torch::Tensor tuple_loss(const torch::Tensor& descriptors, int tuples, const TrainConfig& config);

// One optimiser step on the mean of the per-tuple `losses` (computed since forward_start): the
// forward and backward times go to st, the losses to tally and step_losses; throws on a
// non-finite loss.
struct StepTally {
  double loss_sum = 0;
  int active = 0;  // tuples with a non-zero loss
  int tuples = 0;
};
void optimise(torch::optim::Adam& opt, const torch::Tensor& losses, Clock::time_point forward_start, EpochStats& st,
              StepTally& tally, std::vector<float>& step_losses);
// The progress line "epoch e/E loss x n tuples/s".
void report_step(const ProgressFn& progress, const TrainConfig& config, int epoch, std::int64_t global_step,
                 std::int64_t total_steps, const StepTally& tally, Clock::time_point train_start);
// The epoch's train time, mean loss, active fraction and tuples per second.
void close_epoch(EpochStats& st, const StepTally& tally, Clock::time_point train_start);

// The epoch's end: the network is saved (save(path)) as the best model when there is no
// validation or its validation F1max beats best_f1 (best_f1 and best_epoch then take the
// epoch's), and as the last model every epoch; st.seconds and last_epoch_seconds take the
// epoch's time since epoch_start.
void keep_best_and_last(EpochStats& st, bool validated, double& best_f1, int& best_epoch, const fs::path& best,
                        const fs::path& last, const std::function<void(const fs::path&)>& save,
                        Clock::time_point epoch_start, double& last_epoch_seconds);

void write_log_csv(const fs::path& path, const std::vector<EpochStats>& epochs);

}  // namespace dsc::train

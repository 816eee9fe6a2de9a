// The DSC trainer: Adam + cosine schedule, per-epoch hard negative mining, checkpoints, resume,
// validation F1max with the best model kept, CSV log and PNG curve.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <numeric>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "dsc/atomic_file.hpp"
#include "dsc/error.hpp"
#include "dsc/train.hpp"
#include "loss.hpp"
#include "network.hpp"
#include "plot.hpp"
#include "train_forward.hpp"
#include "train_common.hpp"

namespace dsc::train {

namespace {
constexpr double kPi = 3.14159265358979323846;
}  // namespace

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

double scheduled_lr(const TrainConfig& c, std::int64_t step, std::int64_t total) {
  const double t = total > 1 ? static_cast<double>(step) / static_cast<double>(total - 1) : 0.0;
  const double f = c.final_lr_fraction;
  return c.learning_rate * (f + (1.0 - f) * 0.5 * (1.0 + std::cos(kPi * t)));
}

void set_lr(torch::optim::Adam& opt, double lr) {
  for (auto& g : opt.param_groups()) static_cast<torch::optim::AdamOptions&>(g.options()).lr(lr);
}

std::vector<std::size_t> epoch_queries(const TrainConfig& config, const TrainingSet& set, int epoch, int count) {
  std::vector<std::size_t> order = set.queries();
  std::mt19937_64 rng(mix_seed(config.seed, static_cast<std::uint64_t>(epoch), 11));
  std::shuffle(order.begin(), order.end(), rng);
  order.resize(static_cast<std::size_t>(count));
  return order;
}

std::vector<std::size_t> mining_pool(const TrainConfig& config, const TrainingSet& set, int epoch) {
  std::vector<std::size_t> pool(set.num_frames());
  std::iota(pool.begin(), pool.end(), std::size_t{0});
  std::mt19937_64 rng(mix_seed(config.seed, static_cast<std::uint64_t>(epoch), 14));
  std::shuffle(pool.begin(), pool.end(), rng);
  pool.resize(std::min<std::size_t>(pool.size(), static_cast<std::size_t>(config.mining_pool)));
  return pool;
}

std::vector<std::vector<std::size_t>> hardest_negatives(const TrainConfig& config, const TrainingSet& set,
                                                        const std::vector<std::size_t>& order,
                                                        const std::vector<std::size_t>& pool,
                                                        const std::vector<std::vector<float>>& desc) {
  std::vector<std::vector<std::size_t>> hard(order.size());
  for (std::size_t i = 0; i < order.size(); ++i) {
    const FrameRef q = set.frame(order[i]);
    std::vector<std::pair<float, std::size_t>> cand;
    for (std::size_t k = 0; k < pool.size(); ++k) {
      if (!set.is_negative(q, set.frame(pool[k]))) continue;
      const auto& a = desc[i];
      const auto& b = desc[order.size() + k];
      float d = 0;
      for (std::size_t c = 0; c < a.size(); ++c) d += (a[c] - b[c]) * (a[c] - b[c]);
      cand.emplace_back(d, pool[k]);
    }
    const std::size_t keep = std::min<std::size_t>(cand.size(), static_cast<std::size_t>(2 * config.tuples.hard_negatives));
    std::partial_sort(cand.begin(), cand.begin() + static_cast<std::ptrdiff_t>(keep), cand.end());
    for (std::size_t k = 0; k < keep; ++k) hard[i].push_back(cand[k].second);
  }
  return hard;
}

void optimise(torch::optim::Adam& opt, const torch::Tensor& losses, Clock::time_point forward_start, EpochStats& st,
              StepTally& tally, std::vector<float>& step_losses) {
  const torch::Tensor loss = losses.mean();
  const auto backward_start = Clock::now();
  st.forward_seconds += std::chrono::duration<double>(backward_start - forward_start).count();
  opt.zero_grad();
  loss.backward();
  opt.step();
  st.backward_seconds += seconds_since(backward_start);
  const double l = loss.item<double>();
  if (!std::isfinite(l)) throw Error("training diverged: loss is " + std::to_string(l), Error::Kind::Internal);
  tally.loss_sum += losses.sum().item<double>();
  tally.active += static_cast<int>((losses > 0).sum().item<std::int64_t>());
  tally.tuples += static_cast<int>(losses.size(0));
  step_losses.push_back(static_cast<float>(l));
}

void report_step(const ProgressFn& progress, const TrainConfig& config, int epoch, std::int64_t global_step,
                 std::int64_t total_steps, const StepTally& tally, Clock::time_point train_start) {
  char status[160];
  std::snprintf(status, sizeof status, "epoch %d/%d loss %.3f %.2f tuples/s", epoch + 1, config.epochs,
                tally.loss_sum / tally.tuples, tally.tuples / std::max(1e-9, seconds_since(train_start)));
  report(progress, static_cast<std::size_t>(global_step + 1), static_cast<std::size_t>(total_steps), status);
}

void close_epoch(EpochStats& st, const StepTally& tally, Clock::time_point train_start) {
  st.train_seconds = seconds_since(train_start);
  st.loss = tally.loss_sum / std::max(1, tally.tuples);
  st.active = static_cast<double>(tally.active) / std::max(1, tally.tuples);
  st.tuples_per_s = tally.tuples / std::max(1e-9, st.train_seconds);
}

void keep_best_and_last(EpochStats& st, bool validated, double& best_f1, int& best_epoch, const fs::path& best,
                        const fs::path& last, const std::function<void(const fs::path&)>& save,
                        Clock::time_point epoch_start, double& last_epoch_seconds) {
  if (!validated || st.val_f1 > best_f1) {
    best_f1 = st.val_f1;
    best_epoch = st.epoch;
    save(best);
  }
  save(last);
  st.seconds = seconds_since(epoch_start);
  last_epoch_seconds = st.seconds;
}

bool stop_before_epoch(const TrainConfig& config, int epoch, int first_epoch, Clock::time_point run_start,
                       double last_epoch_seconds) {
  if (config.stop_after_epochs > 0 && epoch - first_epoch >= config.stop_after_epochs) return true;
  return config.time_budget_s > 0 && epoch > first_epoch &&
         seconds_since(run_start) + last_epoch_seconds > config.time_budget_s;
}

std::vector<std::vector<std::size_t>> mine_hard_negatives(
    const TrainConfig& config, const TrainingSet& set, int epoch, const std::vector<std::size_t>& order,
    const std::function<std::vector<std::vector<float>>(const std::vector<FrameRef>&)>& describe, double& seconds) {
  const auto start = Clock::now();
  std::vector<std::vector<std::size_t>> hard(order.size());
  if (epoch >= config.hard_from_epoch && config.tuples.hard_negatives > 0 && config.mining_pool > 0) {
    const std::vector<std::size_t> pool = mining_pool(config, set, epoch);
    std::vector<FrameRef> refs;
    for (std::size_t q : order) refs.push_back(set.frame(q));
    for (std::size_t p : pool) refs.push_back(set.frame(p));
    hard = hardest_negatives(config, set, order, pool, describe(refs));
  }
  seconds = seconds_since(start);
  return hard;
}

std::vector<FrameRef> tuple_frames(const Tuple& t) {
  std::vector<FrameRef> refs{t.query};
  refs.insert(refs.end(), t.positives.begin(), t.positives.end());
  refs.insert(refs.end(), t.negatives.begin(), t.negatives.end());
  refs.push_back(t.other);
  return refs;
}

torch::Tensor tuple_loss(const torch::Tensor& descriptors, int tuples, const TrainConfig& config) {
  const int P = config.tuples.num_positives, N = config.tuples.num_negatives;
  const int per_tuple = P + N + 2;
  const torch::Tensor d = descriptors.view({tuples, per_tuple, -1});
  return lazy_quadruplet_loss(d.select(1, 0), d.slice(1, 1, 1 + P), d.slice(1, 1 + P, 1 + P + N),
                              d.select(1, per_tuple - 1), config.loss);
}

namespace {

// Everything that must match for a checkpoint to be resumed.
std::string run_fingerprint(const TrainConfig& c, const std::vector<SequenceFeatures>& training) {
  std::ostringstream os;
  os.precision(17);
  os << model::config_to_json(c.network) << "|P" << c.tuples.num_positives << "N" << c.tuples.num_negatives
     << "H" << c.tuples.hard_negatives << "pd" << c.tuples.positive_distance << "nd"
     << c.tuples.negative_distance << "g" << c.tuples.min_positive_gap << "x" << c.tuples.cross_sequence_negatives
     << "|a" << c.augment.yaw_probability << "," << c.augment.occlusion_probability << ","
     << c.augment.occlusion_width_deg << "," << c.augment.jitter_sigma << "|l" << c.loss.alpha << ","
     << c.loss.beta << "," << to_string(c.loss.positive) << "|E" << c.epochs << "T" << c.tuples_per_epoch
     << "B" << c.tuples_per_step << "lr" << c.learning_rate << "," << c.final_lr_fraction << ","
     << c.weight_decay << "|m" << c.mining_pool << "," << c.hard_from_epoch << "|s" << c.seed << "|t"
     << c.threads;
  // Appended only when set, so checkpoints made before the option existed still resume.
  if (c.tuples.positive_min_time_s > 0) os << "|mt" << c.tuples.positive_min_time_s;
  if (c.augment.yaw_max_deg != 180.0) os << "|ym" << c.augment.yaw_max_deg;
  if (c.augment.dropout_probability > 0)
    os << "|do" << c.augment.dropout_probability << "," << c.augment.dropout_max;
  if (c.average_last > 0) os << "|av" << c.average_last;
  if (c.tuples.near_negatives > 0) os << "|nn" << c.tuples.near_negatives << "," << c.tuples.near_negative_max;
  for (const auto& s : training) os << "|" << s.name << ":" << s.size();
  return os.str();
}

nlohmann::json stats_to_json(const EpochStats& e) {
  return {{"epoch", e.epoch}, {"lr", e.learning_rate}, {"loss", e.loss}, {"active", e.active},
          {"val_f1", e.val_f1}, {"val_ep", e.val_ep}, {"seconds", e.seconds},
          {"train_seconds", e.train_seconds}, {"mining_seconds", e.mining_seconds},
          {"val_seconds", e.val_seconds}, {"tuples_per_s", e.tuples_per_s},
          {"prep_seconds", e.prep_seconds}, {"forward_seconds", e.forward_seconds},
          {"backward_seconds", e.backward_seconds}, {"nodes", e.mean_nodes},
          {"average_val_f1", e.average_val_f1}, {"averaged", e.averaged}};
}
EpochStats stats_from_json(const nlohmann::json& j) {
  EpochStats e;
  e.epoch = j.at("epoch").get<int>();
  e.learning_rate = j.at("lr").get<double>();
  e.loss = j.at("loss").get<double>();
  e.active = j.at("active").get<double>();
  e.val_f1 = j.at("val_f1").get<double>();
  e.val_ep = j.at("val_ep").get<double>();
  e.seconds = j.at("seconds").get<double>();
  e.train_seconds = j.at("train_seconds").get<double>();
  e.mining_seconds = j.at("mining_seconds").get<double>();
  e.val_seconds = j.at("val_seconds").get<double>();
  e.tuples_per_s = j.at("tuples_per_s").get<double>();
  e.prep_seconds = j.at("prep_seconds").get<double>();
  e.forward_seconds = j.at("forward_seconds").get<double>();
  e.backward_seconds = j.at("backward_seconds").get<double>();
  e.mean_nodes = j.at("nodes").get<double>();
  e.average_val_f1 = j.value("average_val_f1", -1.0);  // absent in checkpoints before averaging
  e.averaged = j.value("averaged", 0);
  return e;
}

}  // namespace

void write_log_csv(const fs::path& path, const std::vector<EpochStats>& epochs) {
  std::ostringstream os;
  os << "epoch,lr,loss,active,val_f1,val_ep,seconds,train_seconds,mining_seconds,val_seconds,tuples_per_s,"
        "prep_seconds,forward_seconds,backward_seconds,mean_nodes,average_val_f1,averaged\n";
  char line[512];
  for (const auto& e : epochs) {
    std::snprintf(line, sizeof line,
                  "%d,%.6g,%.6f,%.4f,%.4f,%.4f,%.1f,%.1f,%.1f,%.1f,%.3f,%.1f,%.1f,%.1f,%.0f,%.4f,%d\n",
                  e.epoch, e.learning_rate, e.loss, e.active, e.val_f1, e.val_ep, e.seconds, e.train_seconds,
                  e.mining_seconds, e.val_seconds, e.tuples_per_s, e.prep_seconds, e.forward_seconds,
                  e.backward_seconds, e.mean_nodes, e.average_val_f1, e.averaged);
    os << line;
  }
  write_file_atomic(path, os.str());
}

namespace {

std::string optimizer_bytes(torch::optim::Adam& opt) {
  torch::serialize::OutputArchive ar;
  opt.save(ar);
  std::ostringstream os;
  ar.save_to(os);
  return os.str();
}
void load_optimizer(torch::optim::Adam& opt, const fs::path& path) {
  const std::string bytes = read_file(path);
  std::istringstream is(bytes);
  torch::serialize::InputArchive ar;
  try {
    ar.load_from(is);
    opt.load(ar);
  } catch (const c10::Error& e) {
    throw file_error(path.string(), std::string("cannot read optimizer state: ") + e.what_without_backtrace());
  }
}

void copy_parameters(model::DscNetImpl& dst, model::DscNetImpl& src) {
  torch::NoGradGuard guard;
  auto from = src.named_parameters();
  for (auto& p : dst.named_parameters()) {
    const torch::Tensor* s = from.find(p.key());
    if (!s || s->sizes() != p.value().sizes())
      throw Error("resume: checkpoint parameter " + p.key() + " missing or of another shape");
    p.value().copy_(*s);
  }
}

struct Checkpoint {
  int epochs_done = 0;
  std::vector<EpochStats> epochs;
  std::vector<float> step_losses;
  int best_epoch = 0;
  double best_f1 = -1;
  int averaged = 0;  // epochs in the weight average
};

}  // namespace

const char* to_string(PositiveChoice c) {
  switch (c) {
    case PositiveChoice::Closest: return "closest";
    case PositiveChoice::Mean: return "mean";
    case PositiveChoice::First: return "first";
    case PositiveChoice::Farthest: return "farthest";
  }
  return "closest";
}
PositiveChoice positive_choice_from_string(const std::string& s) {
  if (s == "closest") return PositiveChoice::Closest;
  if (s == "mean") return PositiveChoice::Mean;
  if (s == "first") return PositiveChoice::First;
  if (s == "farthest") return PositiveChoice::Farthest;
  throw Error("unknown positive choice '" + s + "' (closest | mean | first | farthest)");
}

std::vector<std::vector<float>> describe_features(const DscMethod& method,
                                                  const std::vector<const SegmentFeatures*>& frames,
                                                  int threads) {
  std::vector<std::vector<float>> out(frames.size());
  std::atomic<std::size_t> next{0};
  std::mutex mutex;
  std::string failure;
  auto work = [&] {
    for (;;) {
      const std::size_t i = next.fetch_add(1);
      if (i >= frames.size()) return;
      try {
        out[i] = method.describe_features(*frames[i]).values;
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(mutex);
        if (failure.empty()) failure = e.what();
        next = frames.size();
      }
    }
  };
  std::vector<std::thread> pool;
  for (int k = 1; k < std::max(1, threads); ++k) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  if (!failure.empty()) throw Error(failure);
  return out;
}

TrainResult train(const TrainConfig& config, const std::vector<SequenceFeatures>& training,
                  const ValidationSet* validation, const ProgressFn& progress) {
  config.network.validate();
  if (config.epochs < 1 || config.tuples_per_epoch < 1 || config.tuples_per_step < 1)
    throw Error("training: epochs, tuples per epoch and tuples per step must be positive");
  if (config.out_dir.empty()) throw Error("training: no output folder");
  if (!(config.augment.yaw_max_deg >= 0.0 && config.augment.yaw_max_deg <= 180.0))
    throw Error("training: the yaw augmentation's half-width must be in [0, 180] degrees");
  if (config.average_last < 0 || config.average_last > config.epochs)
    throw Error("training: --average-last must be in [0, epochs]");
  if (!(config.augment.dropout_probability >= 0.0 && config.augment.dropout_probability <= 1.0 &&
        config.augment.dropout_max >= 0.0 && config.augment.dropout_max <= 1.0))
    throw Error("training: segment dropout probability and maximum rate must be in [0, 1]");
  for (const auto& s : training)
    for (const auto& f : s.frames)
      if (f.num_sectors != config.network.features.segmentation.num_sectors ||
          f.num_rings != config.network.features.segmentation.num_rings)
        throw Error("training: features of " + s.name + " are not " +
                    std::to_string(config.network.features.segmentation.num_sectors) + " x " +
                    std::to_string(config.network.features.segmentation.num_rings) + " segments");
  set_num_threads(config.threads);

  const TrainingSet set(&training, config.tuples);
  const auto& queries = set.queries();
  const int tuples_per_epoch = std::min<int>(config.tuples_per_epoch, static_cast<int>(queries.size()));
  const int steps_per_epoch = (tuples_per_epoch + config.tuples_per_step - 1) / config.tuples_per_step;
  const std::int64_t total_steps = static_cast<std::int64_t>(steps_per_epoch) * config.epochs;
  const int per_tuple = config.tuples.num_positives + config.tuples.num_negatives + 2;

  fs::create_directories(config.out_dir / "checkpoint");
  const fs::path state_path = config.out_dir / "checkpoint" / "state.json";
  const std::string fingerprint = run_fingerprint(config, training);

  model::DscNet net(config.network);
  net->reset_parameters(config.seed);
  model::DscNet average{nullptr};  // the weight average, only when config.average_last > 0
  if (config.average_last > 0) average = model::DscNet(config.network);
  torch::optim::Adam opt(net->parameters(),
                         torch::optim::AdamOptions(config.learning_rate).weight_decay(config.weight_decay));

  Checkpoint ck;
  if (config.resume && fs::exists(state_path)) {
    const auto j = nlohmann::json::parse(read_file(state_path));
    if (j.at("fingerprint").get<std::string>() != fingerprint)
      throw file_error(state_path.string(), "checkpoint was made with another configuration or data; "
                                            "use another --out or drop --resume");
    ck.epochs_done = j.at("epochs_done").get<int>();
    ck.best_epoch = j.at("best_epoch").get<int>();
    ck.best_f1 = j.at("best_f1").get<double>();
    for (const auto& e : j.at("epochs")) ck.epochs.push_back(stats_from_json(e));
    ck.step_losses = j.at("step_losses").get<std::vector<float>>();
    const fs::path dir = config.out_dir / "checkpoint";
    model::DscNet loaded = model::load_network(dir / j.at("model").get<std::string>());
    copy_parameters(*net, *loaded);
    load_optimizer(opt, dir / j.at("optimizer").get<std::string>());
    ck.averaged = j.value("averaged", 0);
    if (ck.averaged > 0) copy_parameters(*average, *model::load_network(dir / j.at("average").get<std::string>()));
  }

  TrainResult result;
  result.best_model = config.out_dir / "best.dscm";
  result.last_model = config.out_dir / "last.dscm";
  if (config.average_last > 0) result.average_model = config.out_dir / "average.dscm";
  const auto run_start = Clock::now();
  double last_epoch_seconds = 0;

  const int first_epoch = ck.epochs_done;
  for (int epoch = first_epoch; epoch < config.epochs; ++epoch) {
    if (stop_before_epoch(config, epoch, first_epoch, run_start, last_epoch_seconds)) break;
    const auto epoch_start = Clock::now();
    EpochStats st;
    st.epoch = epoch + 1;
    const auto E = static_cast<std::uint64_t>(epoch);

    // The epoch's queries: a seeded shuffle of all queries, the first tuples_per_epoch.
    const std::vector<std::size_t> order = epoch_queries(config, set, epoch, tuples_per_epoch);

    // Hard negative mining with the network as it is at the start of the epoch.
    const auto hard = mine_hard_negatives(config, set, epoch, order, [&](const std::vector<FrameRef>& refs) {
      std::vector<const SegmentFeatures*> frames;
      for (const FrameRef& r : refs) frames.push_back(&set.features(r));
      return describe_features(model::make_method(*net), frames, config.threads);
    }, st.mining_seconds);


    // Steps.
    net->train();
    const auto train_start = Clock::now();
    StepTally tally;
    double node_sum = 0;
    std::size_t graph_count = 0;
    for (int step = 0; step < steps_per_epoch; ++step) {
      const std::int64_t global_step = static_cast<std::int64_t>(epoch) * steps_per_epoch + step;
      st.learning_rate = scheduled_lr(config, global_step, total_steps);
      set_lr(opt, st.learning_rate);
      const auto step_start = Clock::now();
      const int b0 = step * config.tuples_per_step;
      const int b1 = std::min(tuples_per_epoch, b0 + config.tuples_per_step);
      std::vector<model::GraphInput> graphs;
      graphs.reserve(static_cast<std::size_t>((b1 - b0) * per_tuple));
      for (int b = b0; b < b1; ++b) {
        const auto ub = static_cast<std::size_t>(b);
        std::mt19937_64 rng(mix_seed(config.seed, E, 12, ub));
        const std::vector<FrameRef> refs = tuple_frames(set.make_tuple(order[ub], hard[ub], rng));
        for (std::size_t slot = 0; slot < refs.size(); ++slot) {
          SegmentFeatures f = set.features(refs[slot]);
          augment(f, config.augment, mix_seed(config.seed, E, 13, ub * 64 + slot));
          graphs.push_back(model::build_graph(f, config.network));
        }
      }
      const model::GraphBatch batch = model::collate(graphs);
      const auto forward_start = Clock::now();
      st.prep_seconds += std::chrono::duration<double>(forward_start - step_start).count();
      optimise(opt, tuple_loss(train_forward(*net, batch), b1 - b0, config), forward_start, st, tally, ck.step_losses);
      for (const auto& g : graphs) node_sum += g.num_nodes;
      graph_count += graphs.size();
      report_step(progress, config, epoch, global_step, total_steps, tally, train_start);
    }
    close_epoch(st, tally, train_start);
    st.mean_nodes = node_sum / static_cast<double>(std::max<std::size_t>(1, graph_count));

    // Validation and the best model.
    const auto val_start = Clock::now();
    const DscMethod snapshot = model::make_method(*net);
    if (validation && !validation->pairs.empty()) {
      const eval::PairMetrics m = validate(snapshot, *validation, config.threads);
      st.val_f1 = m.f1_max;
      st.val_ep = m.ep;
    }
    // Weight averaging over the last average_last epochs: avg_k = avg_{k-1} + (w - avg_{k-1}) / k.
    if (config.average_last > 0 && epoch + 1 > config.epochs - config.average_last) {
      ++ck.averaged;
      {
        torch::NoGradGuard guard;
        auto now = net->named_parameters();
        for (auto& p : average->named_parameters()) {
          const torch::Tensor& w = *now.find(p.key());
          if (ck.averaged == 1)
            p.value().copy_(w);
          else
            p.value().add_((w - p.value()) / static_cast<double>(ck.averaged));
        }
      }
      model::save_network(result.average_model, *average);
      if (validation && !validation->pairs.empty())
        st.average_val_f1 = validate(model::make_method(*average), *validation, config.threads).f1_max;
    }
    st.averaged = ck.averaged;
    st.val_seconds = seconds_since(val_start);
    keep_best_and_last(st, validation != nullptr, ck.best_f1, ck.best_epoch, result.best_model, result.last_model,
                       [&](const fs::path& p) { model::save_network(p, *net); }, epoch_start, last_epoch_seconds);
    ck.epochs.push_back(st);
    ck.epochs_done = epoch + 1;

    // Checkpoint: files named by epoch, then the state that names them (written last).
    const fs::path dir = config.out_dir / "checkpoint";
    char model_name[64], opt_name[64];
    std::snprintf(model_name, sizeof model_name, "model-%03d.pt", ck.epochs_done);
    std::snprintf(opt_name, sizeof opt_name, "optimizer-%03d.pt", ck.epochs_done);
    char average_name[64];
    std::snprintf(average_name, sizeof average_name, "average-%03d.pt", ck.epochs_done);
    model::save_network(dir / model_name, *net);
    write_file_atomic(dir / opt_name, optimizer_bytes(opt));
    if (ck.averaged > 0) model::save_network(dir / average_name, *average);
    nlohmann::json j;
    j["fingerprint"] = fingerprint;
    j["epochs_done"] = ck.epochs_done;
    j["best_epoch"] = ck.best_epoch;
    j["best_f1"] = ck.best_f1;
    j["model"] = model_name;
    j["optimizer"] = opt_name;
    j["averaged"] = ck.averaged;
    if (ck.averaged > 0) j["average"] = average_name;
    j["epochs"] = nlohmann::json::array();
    for (const auto& e : ck.epochs) j["epochs"].push_back(stats_to_json(e));
    j["step_losses"] = ck.step_losses;
    write_file_atomic(state_path, j.dump(1));
    // Older checkpoint files are no longer named by the state.
    for (const auto& entry : fs::directory_iterator(dir)) {
      const std::string n = entry.path().filename().string();
      if ((n.rfind("model-", 0) == 0 || n.rfind("optimizer-", 0) == 0 || n.rfind("average-", 0) == 0) &&
          n != model_name && n != opt_name && n != average_name)
        fs::remove(entry.path());
    }
    write_log_csv(config.out_dir / "train_log.csv", ck.epochs);
    write_curve_png(config.out_dir / "train_curve.png", ck.epochs, ck.step_losses);
  }

  result.epochs = ck.epochs;
  result.best_epoch = ck.best_epoch;
  result.best_val_f1 = ck.best_f1;
  return result;
}

}  // namespace dsc::train

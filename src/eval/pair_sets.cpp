#include "dsc/eval/sources.hpp"

#include <algorithm>
#include <cctype>
#include <unordered_map>

#include "dsc/error.hpp"

namespace dsc::eval {

std::vector<Pair> to_local_pairs(const std::vector<Pair>& pairs, const std::vector<std::size_t>& original_index) {
  if (original_index.empty()) return pairs;
  std::unordered_map<std::size_t, std::uint32_t> local;
  for (std::size_t i = 0; i < original_index.size(); ++i) local[original_index[i]] = static_cast<std::uint32_t>(i);
  std::vector<Pair> out;
  for (const auto& p : pairs) {
    auto q = local.find(p.query), d = local.find(p.database);
    if (q != local.end() && d != local.end()) out.push_back({q->second, d->second, p.label});
  }
  return out;
}

std::vector<std::uint32_t> subsample_frames(std::size_t size, std::size_t stride, std::size_t max_frames) {
  if (stride == 0) throw Error("stride must be >= 1");
  std::vector<std::uint32_t> f;
  const std::size_t n = max_frames ? std::min(size, max_frames) : size;
  for (std::size_t i = 0; i < n; i += stride) f.push_back(static_cast<std::uint32_t>(i));
  return f;
}

std::vector<Pair> to_original_pairs(const std::vector<Pair>& pairs, const std::vector<std::size_t>& original_index) {
  if (original_index.empty()) return pairs;
  std::vector<Pair> out;
  out.reserve(pairs.size());
  for (const auto& p : pairs) {
    if (p.query >= original_index.size() || p.database >= original_index.size())
      throw Error("pair " + std::to_string(p.query) + " " + std::to_string(p.database) + " is beyond the " +
                  std::to_string(original_index.size()) + " frames of the source");
    out.push_back({static_cast<std::uint32_t>(original_index[p.query]),
                   static_cast<std::uint32_t>(original_index[p.database]), p.label});
  }
  return out;
}

namespace {

// "00".."21": the KITTI odometry sequences SSC's lists are named after.
bool is_kitti_sequence_id(const std::string& id) {
  return id.size() == 2 && std::isdigit(static_cast<unsigned char>(id[0])) &&
         std::isdigit(static_cast<unsigned char>(id[1])) && std::stoi(id) <= 21;
}

// A pair file in frame numbers -> local pairs of `source`, checked against its frames.
std::vector<Pair> read_local_pairs(const std::filesystem::path& file, const OpenedSource& source) {
  auto pairs = to_local_pairs(read_pairs(file), source.original_index);
  const std::size_t n = source.source->size();
  for (const auto& p : pairs)
    if (p.query >= n || p.database >= n)
      throw file_error(file.string(), "pair " + std::to_string(p.query) + " " + std::to_string(p.database) +
                                          " is beyond the " + std::to_string(n) + " frames of " + source.label);
  return pairs;
}

}  // namespace

std::vector<Pair> build_pairs(const OpenedSource& source, const PairSpec& spec, PairSetInfo* info) {
  PairSetInfo inf;
  const Trajectory& traj = source.source->trajectory();
  if (traj.size() != source.source->size())
    throw Error("source '" + source.label + "' has " + std::to_string(source.source->size()) + " frames but " +
                std::to_string(traj.size()) + " poses: the evaluation needs a pose per frame (give --poses FILE)");
  const bool subsampled = spec.stride > 1 || (spec.max_frames && spec.max_frames < traj.size());
  const auto frames = subsample_frames(traj.size(), spec.stride, spec.max_frames);
  GroundTruthConfig gt = spec.gt;
  std::vector<Pair> pairs;
  bool generate = spec.file.empty() && spec.kind == "generated";
  if (!spec.file.empty()) {
    pairs = read_local_pairs(spec.file, source);
    if (subsampled) pairs = restrict_pairs(pairs, frames);
    inf.origin = "pair file " + spec.file.string();
  } else if (!generate) {
    if (spec.kind.rfind("neg_", 0) != 0)
      throw Error("--pairs must be neg_K (an SSC list, e.g. neg_100) or generated, not '" + spec.kind + "'");
    try {
      gt.negatives_per_positive = std::stoi(spec.kind.substr(4));
    } catch (const std::exception&) {
      throw Error("--pairs " + spec.kind + ": K of neg_K must be a number");
    }
    const std::string id = spec.sequence_id.empty() ? source.label : spec.sequence_id;
    const auto file = spec.root / spec.kind / (id + ".txt");
    if (std::filesystem::exists(file)) {
      pairs = read_local_pairs(file, source);
      if (subsampled) pairs = restrict_pairs(pairs, frames);
      inf.origin = "SSC list " + file.string() + (spec.sequence_id.empty() ? "" : " (sequence id " + id + ")");
    } else {
      generate = true;
      if (!is_kitti_sequence_id(id))
        inf.notice = "'" + id + "' is not a KITTI sequence number and there is no " + file.string() +
                     ": its pairs are GENERATED with SSC's rule. Give --sequence-id NN to use KITTI NN's list, "
                     "--pairs-file FILE for your own, or --pairs generated to ask for this.";
      else if (!std::filesystem::is_directory(spec.root / spec.kind))
        inf.notice = "no SSC pair lists under " + (spec.root / spec.kind).string() + ": the pairs of " + id +
                     " are GENERATED with SSC's rule (see --pairs-root).";
    }
  }
  if (generate) {
    pairs = generate_pairs(traj, gt, subsampled ? frames : std::vector<std::uint32_t>{}, source.original_index);
    inf.origin = "generated (SSC rule, " + std::to_string(gt.negatives_per_positive) + " negatives/positive, seed " +
                 std::to_string(gt.seed) + ")";
  }
  inf.before = count_pairs(pairs);
  pairs = apply_time_rule(pairs, traj, gt, &inf.dropped);
  inf.after = count_pairs(pairs);
  if (info) *info = inf;
  return pairs;
}

}  // namespace dsc::eval

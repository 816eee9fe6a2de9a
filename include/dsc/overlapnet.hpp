#pragma once
// OverlapNet (Chen et al., "OverlapNet: Loop Closing for LiDAR-based SLAM", RSS 2020): a siamese
// network on range images that predicts the overlap of two scans and their relative yaw.
//
//   range image   the scan projected by azimuth and elevation (64 x 900 for the HDL-64E), nearest
//                 point per pixel; channels depth, normal (x, y, z) and intensity    range_image()
//   leg           convolutions that shrink the image to one row of feature columns (1 x 90 x 32
//                 here), padded circularly in azimuth: turning the scan by one column stride of
//                 the leg (4 degrees) rolls the features by one column                 leg()
//   delta head    |f_a(i) - f_b(j)| for every pair of columns, convolutions, FC, sigmoid: the
//                 predicted overlap in [0, 1]                                     overlap_head()
//   correlation   the circular cross-correlation of the two feature rows over every column shift:
//   head          its peak is the relative yaw                                   correlation()
//
// OverlapNetMethod ("overlapnet") is a pairwise method: its descriptor is the leg's feature
// volume, and similarity() runs the delta head on the pair. The key (the features' mean over the
// columns) only indexes a map: every candidate is scored by the head. Inference is plain C++ with
// OpenBLAS (no LibTorch). Every function is deterministic and thread-safe. docs/baselines.md says
// what differs from the original (narrower layers, circular padding).
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "dsc/method.hpp"
#include "dsc/point_cloud.hpp"

namespace dsc::overlapnet {

// The projection (OverlapNet's range_projection): column 0.5 (1 - atan2(y, x) / pi) cols, row
// (1 - (elevation - fov_down) / (fov_up - fov_down)) rows, both floored and clamped to the image;
// points beyond max_range or at the origin are dropped; the nearest point of a pixel wins.
struct RangeConfig {
  int rows = 64, cols = 900;
  double fov_up_deg = 3.0, fov_down_deg = -25.0;
  double max_range = 50.0;  // m; also the depth channel's scale
  bool intensity = true;    // the fifth channel
  void validate() const;    // throws dsc::Error (BadInput) naming the bad field
};

struct RangeImage {
  int rows = 0, cols = 0;
  std::vector<float> range;      // rows x cols, row-major; -1: no point
  std::vector<float> vertex;     // rows x cols x 3: the pixel's point (zeros where none)
  std::vector<float> intensity;  // rows x cols
  bool valid(int r, int c) const { return range[static_cast<std::size_t>(r) * cols + c] > 0.f; }
  std::size_t valid_count() const;
};

RangeImage range_image(const PointCloud& cloud, const RangeConfig& config = {});
// points (sensor frame) as range_image projects them; intensity 0.
RangeImage range_image(const std::vector<Eigen::Vector3f>& points, const RangeConfig& config);

// The network's input: channels x rows x cols (channel-major): depth / max_range (-1 where no
// point), the normal (OverlapNet's: the cross product of the steps to the next pixel down and the
// next pixel right, wrapping in azimuth; zero where either neighbour is empty and on the last
// row), intensity (when config.intensity).
std::vector<float> network_input(const RangeImage& image, const RangeConfig& config);
int input_channels(const RangeConfig& config);

// The ground-truth overlap of scan a with scan b, as OverlapNet trains on: a's pixels' points
// moved into b's sensor frame (b_from_a) and projected; the share of a's valid pixels whose
// projection lands on a valid pixel of b with a range within `tolerance` (m) of b's.
double ground_truth_overlap(const RangeImage& a, const RangeImage& b, const Eigen::Isometry3d& b_from_a,
                            const RangeConfig& config, double tolerance = 1.0);

// One layer of the leg: `out` filters of kh x kw, stride (sh, sw), ReLU. Rows are not padded;
// columns are padded circularly by kw / 2 on each side (kw odd, cols divisible by sw).
struct LegLayer {
  int out = 0, kh = 1, kw = 1, sh = 1, sw = 1;
};

struct OverlapNetConfig {
  static constexpr std::uint32_t kFormatVersion = 1;
  RangeConfig range;
  std::vector<LegLayer> leg{{8, 5, 15, 2, 2},  {32, 3, 15, 2, 5}, {32, 3, 9, 2, 1}, {32, 3, 9, 2, 1},
                            {32, 2, 9, 1, 1},  {32, 1, 9, 1, 1},  {32, 1, 5, 1, 1}, {32, 1, 3, 1, 1}};
  int block = 15;                          // the delta head's 1 x block and block x 1 convolutions
  int head1 = 32, head2 = 64, head3 = 64;  // their filters, then the 3 x 3 convolution's

  void validate() const;  // throws dsc::Error (BadInput): the leg must end in one row
  int feature_channels() const { return leg.back().out; }
  int feature_columns() const;  // range.cols over the product of the column strides
  int blocks() const { return feature_columns() / block; }
};

struct OverlapNetTensor {
  std::string name;
  std::vector<std::int64_t> shape;
  std::vector<float> data;
};
// In file order: leg1..legN .weight (out x in x kh x kw) / .bias, head1 (head1 x C x 1 x block),
// head2 (head2 x head1 x block x 1), head3 (head3 x head2 x 3 x 3), each with .bias, fc.weight
// (1 x head3 (blocks-2)^2) / fc.bias.
std::vector<std::pair<std::string, std::vector<std::int64_t>>> overlapnet_tensor_shapes(const OverlapNetConfig& config);

// A feature volume: channels x columns (channel-major), the leg's one output row.
struct Features {
  int channels = 0, columns = 0;
  std::vector<float> values;
  float at(int c, int i) const { return values[static_cast<std::size_t>(c) * columns + i]; }
};

// 2-D convolution of in (cin x H x W) by w (cout x cin x kh x kw) + b, stride (sh, sw), rows
// unpadded, columns padded circularly by kw / 2, ReLU when relu: cout x H' x W'.
std::vector<float> circular_conv(const std::vector<float>& in, int cin, int H, int W, const std::vector<float>& w,
                                 const std::vector<float>& b, const LegLayer& layer, bool relu, int* out_h, int* out_w);

// corr[s] = sum over columns i and channels c of a(c, i) b(c, (i + s) mod columns), / columns.
std::vector<float> correlation(const Features& a, const Features& b);

class OverlapNetMethod : public Method {
 public:
  // Throws dsc::Error when the tensors do not fit the configuration.
  OverlapNetMethod(OverlapNetConfig config, std::vector<OverlapNetTensor> tensors);
  // Kaiming-uniform weights (fan-in), zero biases, from `seed` (SplitMix64): an untrained network.
  static OverlapNetMethod random_init(std::uint64_t seed, const OverlapNetConfig& config = {});
  // The model file (magic "DSCOVLP1", the tensor container of docs/model.md): throws dsc::Error
  // naming the file when it is missing, truncated, corrupt or does not fit its configuration.
  static OverlapNetMethod load(const std::filesystem::path& path);
  void save(const std::filesystem::path& path) const;
  // $DSC_OVERLAPNET_MODEL when set, else models/overlapnet.dscm as dsc::model_path finds it.
  static std::filesystem::path default_model_path();

  std::string name() const override { return "overlapnet"; }
  // values: the leg's feature volume (rows: channels, cols: columns); key: its mean over the
  // columns (indexes a map only); aux: {share of valid pixels}.
  Descriptor describe(const PointCloud& cloud) const override;
  // The predicted overlap of a with b (this order: a is the query), in [0, 1].
  double similarity(const Descriptor& a, const Descriptor& b) const override;
  RetrievalTraits retrieval() const override { return {false, RetrievalTraits::kAllCandidates}; }
  // The correlation head's peak shift s: yaw 2 pi s / columns, in (-pi, pi].
  std::optional<double> relative_yaw(const Descriptor& a, const Descriptor& b) const override;

  // The leg on a network input (input_channels x rows x cols).
  Features leg(const std::vector<float>& input) const;
  // The delta head: the predicted overlap of a with b in [0, 1].
  double overlap_head(const Features& a, const Features& b) const;

  const OverlapNetConfig& config() const noexcept { return config_; }
  const std::vector<OverlapNetTensor>& tensors() const noexcept { return tensors_; }

 private:
  Features features_of(const Descriptor& d) const;
  OverlapNetConfig config_;
  std::vector<OverlapNetTensor> tensors_;
};

}  // namespace dsc::overlapnet

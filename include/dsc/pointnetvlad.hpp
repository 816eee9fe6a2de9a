#pragma once
// PointNetVLAD (Uy & Lee, CVPR 2018) as a learned baseline beside DSC: ground removal and
// sampling to a fixed number of points, a shared per-point MLP (PointNet), NetVLAD over the point
// features, an FC layer and L2 normalisation. docs/baselines.md, PointNetVLAD.
//
//   dsc::PointNetVladMethod m = dsc::PointNetVladMethod::load("models/pointnetvlad.dscm");
//   dsc::Descriptor d = m.describe(cloud);          // 1 x 256, unit norm
//
// Inference is torch-free in every build: describe() runs the network on a fast path (OpenBLAS
// sgemm and plain loops, src/model/fast_pnv.hpp) that computes the LibTorch network's function
// (tested to 1e-5 per value), so a build without LibTorch loads and runs model files. Training
// and random_init need LibTorch (the full build).
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "dsc/method.hpp"
#include "dsc/point_cloud.hpp"

namespace dsc {

// How a scan becomes the network's input: num_points x 3 floats.
struct PointNetVladInput {
  int num_points = 4096;      // the paper's 4096
  float max_range = 60.f;     // m: points farther than this horizontally are dropped ...
  float min_range = 2.f;      // m: ... and those nearer (the vehicle itself)
  // Ground removal: the ground level g is the median, over the cells of a ground_cell x
  // ground_cell metre grid that hold points, of each cell's lowest z; points below
  // g + ground_clearance are dropped (a flat-ground plane fitted without RANSAC: the paper removes
  // the ground plane before sampling).
  float ground_cell = 2.f;       // m
  float ground_clearance = 0.3f; // m
  // Sampling: of the n points that remain, num_points distinct ones drawn uniformly (n >=
  // num_points), or all n followed by num_points - n drawn uniformly with replacement (0 < n <
  // num_points); all at the origin when none remains. Every draw is a function of this seed and
  // the cloud alone.
  std::uint64_t seed = 1;
  // Coordinates are multiplied by 1 / max_range: the points lie in [-1, 1] horizontally (the paper
  // scales its submaps to [-1, 1]).

  // Throws dsc::Error naming the bad field.
  void validate() const;
};

// The ground level g of the rule above (0 for a cloud without a point in range).
float pointnetvlad_ground_level(const PointCloud& cloud, const PointNetVladInput& input);
// num_points x 3 floats (x, y, z) / max_range, row-major.
std::vector<float> pointnetvlad_input(const PointCloud& cloud, const PointNetVladInput& input = {});

// The network's shape.
struct PointNetVladConfig {
  static constexpr std::uint32_t kFormatVersion = 1;
  PointNetVladInput input;
  // Output widths of the shared per-point MLP (input width 3), each followed by ReLU. The paper:
  // 64, 64, 64, 128, 1024.
  std::vector<int> mlp_widths = {64, 64, 64, 128, 1024};
  int netvlad_clusters = 64;  // the paper's 64
  int output_dim = 256;       // the paper's 256

  void validate() const;
  int point_feature_dim() const { return mlp_widths.empty() ? 3 : mlp_widths.back(); }
};

class PointNetVladMethod : public Method {
 public:
  struct Impl;  // the weights and their fast inference path (src/model)

  // Deterministic random weights from `seed` (the LibTorch network's initialisation; a build
  // without LibTorch throws dsc::Error saying so).
  static PointNetVladMethod random_init(std::uint64_t seed, const PointNetVladConfig& config = {});
  // Reads a file written by save() (magic "DSCPNVLD"): throws dsc::Error naming the file when it
  // is missing, truncated, corrupt (checksum), of another format version, or its weights do not
  // fit its configuration.
  static PointNetVladMethod load(const std::filesystem::path& path);
  void save(const std::filesystem::path& path) const;
  // $DSC_POINTNETVLAD_MODEL when set, else models/pointnetvlad.dscm as dsc::model_path finds it.
  static std::filesystem::path default_model_path();

  explicit PointNetVladMethod(std::shared_ptr<const Impl> impl);

  std::string name() const override { return "pointnetvlad"; }
  // 1 x output_dim unit vector; key == values. Thread-safe.
  Descriptor describe(const PointCloud& cloud) const override;
  // The same from a prepared input (pointnetvlad_input's num_points x 3 floats).
  std::vector<float> describe_input(const std::vector<float>& input) const;
  // Several prepared inputs, one after another on the calling thread (rows in order).
  std::vector<std::vector<float>> describe_inputs(const std::vector<const float*>& inputs) const;
  // -L2 distance between the unit vectors.
  double similarity(const Descriptor& a, const Descriptor& b) const override;

  const PointNetVladConfig& config() const;
  std::int64_t num_parameters() const;
  const std::shared_ptr<const Impl>& impl() const { return impl_; }

 private:
  std::shared_ptr<const Impl> impl_;
};

}  // namespace dsc

#include "dsc/dsc_method.hpp"

#include <algorithm>
#include <cmath>
#include <malloc.h>
#include <cstdlib>

#include <cblas.h>

#include "dsc/atomic_file.hpp"
#include "dsc/error.hpp"
#include "method_impl.hpp"
#include "network.hpp"

namespace dsc {

void set_num_threads(int n) {
  if (n < 1) throw Error("set_num_threads: need at least 1 thread");
  openblas_set_num_threads(1);
  torch::set_num_threads(n);
}

void tune_malloc_for_tensors(std::size_t bytes) {
  const int b = static_cast<int>(std::min<std::size_t>(bytes, static_cast<std::size_t>(1) << 30));
  mallopt(M_MMAP_THRESHOLD, b);
  mallopt(M_TRIM_THRESHOLD, b);
}

DscMethod::DscMethod(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {
  if (!impl_ || !impl_->fast) throw Error("DscMethod: empty implementation", Error::Kind::Internal);
}

DscMethod DscMethod::random_init(std::uint64_t seed, const NetworkConfig& config) {
  model::DscNet net(config);
  net->reset_parameters(seed);
  return model::make_method(*net);
}

DscMethod DscMethod::load(const std::filesystem::path& path) {
  auto net = model::load_network(path);
  return model::make_method(*net);
}

void DscMethod::save(const std::filesystem::path& path) const {
  write_file_atomic(path, model::encode_model(impl_->blob));
}

std::filesystem::path DscMethod::default_model_path() {
  if (const char* env = std::getenv("DSC_MODEL"); env && *env) return env;
  const std::filesystem::path rel = "models/dsc-default.pt";
  if (std::filesystem::exists(rel)) return rel;
  return std::filesystem::path(DSC_MODEL_SOURCE_DIR) / rel;
}

const NetworkConfig& DscMethod::config() const { return impl_->blob.config; }

Descriptor DscMethod::describe_features(const SegmentFeatures& features) const {
  const model::GraphInput g = model::build_graph(features, config());
  Descriptor d;
  d.rows = 1;
  d.cols = static_cast<std::uint32_t>(config().output_dim);
  d.values = impl_->fast->forward(g);
  d.key = d.values;
  return d;
}

Descriptor DscMethod::describe(const PointCloud& cloud) const {
  return describe_features(compute_segment_features(cloud, config().features));
}

double DscMethod::similarity(const Descriptor& a, const Descriptor& b) const {
  if (a.values.size() != b.values.size())
    throw Error("dsc similarity: descriptors of different sizes (" + std::to_string(a.values.size()) + " and " +
                std::to_string(b.values.size()) + ")");
  double s = 0;
  for (std::size_t i = 0; i < a.values.size(); ++i) {
    const double d = static_cast<double>(a.values[i]) - b.values[i];
    s += d * d;
  }
  return -std::sqrt(s);
}

}  // namespace dsc

// The PointNetVLAD model file (PointNetVladMethod::load: the container, its JSON configuration and
// the weights' names and shapes). Contract: a clean refusal naming the file, or a method whose
// weights are finite, whose saved file loads back with the same weights, and which describes a
// scan as a finite unit vector.
#include <cmath>
#include <optional>
#include <string>

#include "dsc/pointnetvlad.hpp"
#include "fast_pnv.hpp"
#include "fuzz_util.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace dsc;
  const auto path = fuzz::write_input("pnv.dscm", data, size);
  std::optional<PointNetVladMethod> method;
  if (!fuzz::accepts(path.string(), [&] { method.emplace(PointNetVladMethod::load(path)); })) return 0;
  const auto& tensors = model::pointnetvlad_tensors(*method);
  for (const auto& t : tensors)
    for (float v : t.data)
      if (!std::isfinite(v)) fuzz::finding("PointNetVladMethod::load accepted a non-finite weight");
  const auto again_path = fuzz::scratch("pnv-again.dscm");
  method->save(again_path);
  const auto again = PointNetVladMethod::load(again_path);
  const auto& back = model::pointnetvlad_tensors(again);
  if (back.size() != tensors.size()) fuzz::finding("PointNetVLAD model file does not round-trip");
  for (std::size_t i = 0; i < back.size(); ++i)
    if (back[i].name != tensors[i].name || back[i].shape != tensors[i].shape || back[i].data != tensors[i].data)
      fuzz::finding("PointNetVLAD model file does not round-trip: tensor " + tensors[i].name);
  // Describing costs num_points x the MLP: only small networks, as the seeds are.
  if (method->config().input.num_points > 4096) return 0;
  PointCloud cloud;
  for (int i = 0; i < 300; ++i) {
    const float a = 0.05f * static_cast<float>(i);
    cloud.points.push_back({(5.f + 0.1f * static_cast<float>(i % 7)) * std::cos(a), 5.f * std::sin(a),
                            0.02f * static_cast<float>(i % 50), 0.f});
  }
  const auto d = method->describe(cloud);
  double norm = 0;
  for (float v : d.values) {
    if (!std::isfinite(v)) fuzz::finding("a loaded PointNetVLAD model described a scan with a non-finite value");
    norm += static_cast<double>(v) * v;
  }
  if (d.values.empty() || std::abs(norm - 1.0) > 1e-3) fuzz::finding("a PointNetVLAD descriptor is not a unit vector");
  return 0;
}

// The vectorised fast path of PolarGrid (polar.hpp).
#include "polar.hpp"

namespace dsc::baselines_detail {

DSC_VECTOR_CLONES
void PolarGrid::fast_codes(const Point* p, int m, int* code) const {
  const float limit_r = static_cast<float>(rings_ + 1), limit_s = static_cast<float>(sectors_);
  for (int i = 0; i < m; ++i) {  // branch-free: vectorised
    const float x = p[i].x, y = p[i].y;
    const float r = std::sqrt(x * x + y * y);
    // Clamped so that the int casts are defined: limit first, so a NaN (a NaN or infinite point)
    // becomes the limit too (std::min returns its first argument unless the second is less).
    const float tr = std::min(limit_r, r * ring_scale_);
    const float ts = std::min(limit_s, fast_azimuth(x, y) * sector_scale_);
    const int ir = static_cast<int>(tr), is = static_cast<int>(ts);
    const float fr = tr - static_cast<float>(ir), fs = ts - static_cast<float>(is);
    const int near = (fr < kEdge) | (fr > 1.f - kEdge) | (fs < kEdge) | (fs > 1.f - kEdge);
    // Not near an edge: ceil(t) = trunc(t) + 1 and t > 0, so only the upper clamp remains.
    const int ring = std::min(ir + 1, rings_), sector = std::min(is + 1, sectors_);
    const int bin = (ring - 1) * sectors_ + (sector - 1);
    const int inside = r <= max_radius_f_;  // NaN: out
    code[i] = near ? kNearEdge : (inside ? bin : kOut);
  }
}

}  // namespace dsc::baselines_detail

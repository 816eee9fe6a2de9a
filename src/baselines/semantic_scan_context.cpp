// Semantic Scan Context (Li et al., IROS 2021), written from the paper and the behaviour of its
// public code (lilin-hitcrt/SSC, MIT): descriptor, two-step global ICP, similarity. See
// docs/baselines.md for where and why this differs.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <unordered_map>
#include <vector>

#include "dsc/baselines.hpp"
#include "dsc/semantic.hpp"
#include "polar.hpp"

namespace dsc {

using namespace baselines_detail;

namespace {

// SSC's order_vec: the class a bin shows is the one of highest priority among its points.
constexpr int kPriority[semantic::kTrainClasses] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 10,
                                                    11, 12, 13, 15, 16, 14, 17, 9, 18, 19};
constexpr int kFirstStatic = semantic::kTRoad;  // road .. traffic-sign: the key's classes
constexpr int kStaticClasses = semantic::kTrainClasses - kFirstStatic;

// The structure classes whose points make the range signature.
bool structure_class(std::uint8_t c) {
  return c == semantic::kTBuilding || c == semantic::kTFence || c == semantic::kTTrunk || c == semantic::kTPole ||
         c == semantic::kTTrafficSign;
}

// SSC's sector: floor((pi + atan2(y, x)) / (2 pi / S)); S (out of the grid) at exactly +pi.
int exact_sector(float x, float y, int S) {
  const double angle = kPi + std::atan2(static_cast<double>(y), static_cast<double>(x));
  return static_cast<int>(std::floor(angle / (2.0 * kPi / S)));
}

// Bins points (x, y, class triples) moved by (cos, sin, dx, dy) into `image` (R x S), keeping
// the class of highest priority. Ring = floor(float range / ring step), points at or beyond
// max_radius dropped. Sector from the polynomial azimuth, or from exact_sector() for points
// within 1e-3 sector of an edge.
void bin_points(const float* pts, std::size_t n, float cs, float sn, float dx, float dy, int R, int S,
                double max_radius, std::vector<std::uint8_t>& image) {
  image.assign(static_cast<std::size_t>(R) * S, 0);
  const double ring_step = max_radius / R;
  const float sector_scale = static_cast<float>(S / (2.0 * kPi));
  constexpr float kEdge = 1e-3f;
  for (std::size_t k = 0; k < n; ++k) {
    const float x0 = pts[3 * k], y0 = pts[3 * k + 1];
    const auto c = static_cast<std::uint8_t>(pts[3 * k + 2]);
    const float x = cs * x0 - sn * y0 + dx;
    const float y = sn * x0 + cs * y0 + dy;
    const double r = static_cast<double>(std::sqrt(x * x + y * y));
    if (r >= max_radius) continue;
    const int ring = static_cast<int>(std::floor(r / ring_step));
    if (ring >= R) continue;
    // pi + atan2(y, x) is the azimuth of (-x, -y) in [0, 2 pi).
    const float t = fast_azimuth(-x, -y) * sector_scale;
    int sector = static_cast<int>(t);
    const float frac = t - static_cast<float>(sector);
    if (frac < kEdge || frac > 1.f - kEdge) sector = exact_sector(x, y, S);
    if (sector < 0 || sector >= S) continue;
    std::uint8_t& bin = image[static_cast<std::size_t>(ring) * S + sector];
    if (kPriority[c] > kPriority[bin]) bin = c;
  }
}

}  // namespace

SemanticScanContext::SemanticScanContext(SemanticScanContextConfig config) : config_(config) {
  const auto& c = config_;
  if (c.num_rings < 1 || c.num_sectors < 1 || !(c.max_radius > 0.0) || c.icp_iterations < 0 || c.icp_window < 0 ||
      !(c.icp_max_offset > 0.0) || !(c.max_translation >= 0.0) || !(c.point_cell >= 0.0) || c.key_ring_group < 1 ||
      c.num_rings % c.key_ring_group != 0 || c.candidates < 1)
    throw Error("SemanticScanContextConfig: num_rings, num_sectors, max_radius, icp_max_offset, key_ring_group "
                "(a divisor of num_rings) and candidates must be > 0, the other counts and distances >= 0");
}

int SemanticScanContext::priority(std::uint8_t train_class) {
  return train_class < semantic::kTrainClasses ? kPriority[train_class] : 0;
}

Descriptor SemanticScanContext::describe(const PointCloud& cloud) const {
  const int R = config_.num_rings, S = config_.num_sectors;
  if (!cloud.empty() && !cloud.labelled())
    throw Error("ssc needs a SemanticKITTI label per point (labels/NNNNNN.label next to velodyne/, or simulated "
                "scans); this scan has " + std::to_string(cloud.size()) + " points and " +
                std::to_string(cloud.labels.size()) + " labels");
  std::vector<float> signature(3 * static_cast<std::size_t>(S), 0.f);
  const double keep_radius = config_.max_radius + std::sqrt(2.0) * config_.max_translation;
  std::vector<float> kept;
  kept.reserve(3 * cloud.size() / 2);
  std::unordered_map<std::uint64_t, std::size_t> cell_of;  // cell -> index into kept / 3
  const double cell = config_.point_cell;
  if (cell > 0) cell_of.reserve(cloud.size());
  for (std::size_t k = 0; k < cloud.size(); ++k) {
    const Point& p = cloud.points[k];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
    const std::uint8_t c = semantic::train_class(cloud.labels[k]);
    if (kPriority[c] == 0) continue;
    const double r = static_cast<double>(std::sqrt(p.x * p.x + p.y * p.y));
    if (structure_class(c)) {  // the last structure point of a sector (in scan order) stands for it
      const int s = exact_sector(p.x, p.y, S);
      if (s < S) {
        signature[3 * s] = static_cast<float>(r);
        signature[3 * s + 1] = p.x;
        signature[3 * s + 2] = p.y;
      }
    }
    if (r >= keep_radius) continue;
    if (cell > 0) {
      const auto ix = static_cast<std::int64_t>(std::floor(p.x / cell));
      const auto iy = static_cast<std::int64_t>(std::floor(p.y / cell));
      const std::uint64_t key = (static_cast<std::uint64_t>(ix) << 32) ^ static_cast<std::uint32_t>(iy);
      const auto [it, fresh] = cell_of.try_emplace(key, kept.size() / 3);
      if (!fresh) {
        float* q = &kept[3 * it->second];
        if (kPriority[c] > kPriority[static_cast<int>(q[2])]) {
          q[0] = p.x;
          q[1] = p.y;
          q[2] = c;
        }
        continue;
      }
    }
    kept.insert(kept.end(), {p.x, p.y, static_cast<float>(c)});
  }

  std::vector<std::uint8_t> image;
  bin_points(kept.data(), kept.size() / 3, 1.f, 0.f, 0.f, 0.f, R, S, config_.max_radius, image);
  Descriptor d;
  d.rows = static_cast<std::uint32_t>(R);
  d.cols = static_cast<std::uint32_t>(S);
  d.values.assign(image.begin(), image.end());
  const int G = R / config_.key_ring_group;
  d.key.assign(static_cast<std::size_t>(G) * kStaticClasses, 0.f);
  const float unit = 1.f / static_cast<float>(config_.key_ring_group * S);
  for (int r = 0; r < R; ++r)
    for (int s = 0; s < S; ++s) {
      const int c = image[static_cast<std::size_t>(r) * S + s];
      if (c >= kFirstStatic) d.key[static_cast<std::size_t>(r / config_.key_ring_group) * kStaticClasses + (c - kFirstStatic)] += unit;
    }
  d.aux = std::move(signature);
  if (config_.pre_align) d.aux.insert(d.aux.end(), kept.begin(), kept.end());
  return d;
}

namespace {

void check_ssc(const Descriptor& d, const SemanticScanContextConfig& c) {
  const auto R = static_cast<std::size_t>(c.num_rings), S = static_cast<std::size_t>(c.num_sectors);
  const std::size_t key = static_cast<std::size_t>(c.num_rings / c.key_ring_group) * kStaticClasses;
  if (d.rows != R || d.cols != S || d.values.size() != R * S || d.key.size() != key || d.aux.size() < 3 * S ||
      (d.aux.size() - 3 * S) % 3 != 0) {
    throw Error("ssc: descriptor of shape " + std::to_string(d.rows) + "x" + std::to_string(d.cols) + " (values " +
                std::to_string(d.values.size()) + ", key " + std::to_string(d.key.size()) + ", aux " +
                std::to_string(d.aux.size()) + ") does not fit this configuration (expected " + std::to_string(R) +
                "x" + std::to_string(S) + ", values " + std::to_string(R * S) + ", key " + std::to_string(key) +
                ", aux 3 x " + std::to_string(S) + " + 3 per point)");
  }
}

}  // namespace

SemanticScanContext::Alignment SemanticScanContext::align(const Descriptor& a, const Descriptor& b) const {
  check_ssc(a, config_);
  check_ssc(b, config_);
  const int S = config_.num_sectors;
  const float* sa = a.aux.data();
  const float* sb = b.aux.data();
  Alignment out;

  // Step 1: yaw. The shift i minimising sum_j |range_a[j] - range_b[j + i]| (first minimum).
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < S; ++i) {
    float sum = 0.f;
    for (int j = 0; j < S; ++j) {
      const int jb = j + i >= S ? j + i - S : j + i;
      sum += std::fabs(sa[3 * j] - sb[3 * jb]);
    }
    if (sum < best) {
      best = sum;
      out.shift = i;
    }
  }
  const double angle = kPi * (360.0 - out.shift * 360.0 / S) / 180.0;
  out.yaw = shift_to_yaw(-out.shift, S);

  // Step 2: translation. ICP between a's signature points and b's, b rotated by the yaw.
  const double cs = std::cos(angle), sn = std::sin(angle);
  std::vector<float> bx(static_cast<std::size_t>(S)), by(static_cast<std::size_t>(S));
  for (int j = 0; j < S; ++j) {
    bx[j] = static_cast<float>(sb[3 * j + 1] * cs - sb[3 * j + 2] * sn);
    by[j] = static_cast<float>(sb[3 * j + 1] * sn + sb[3 * j + 2] * cs);
  }
  const int W = config_.icp_window;
  const auto max_off = static_cast<float>(config_.icp_max_offset);
  const auto tol = static_cast<float>(config_.icp_tolerance);
  float tx = 0.f, ty = 0.f;
  for (int it = 0; it < config_.icp_iterations; ++it) {
    float dx = 0.f, dy = 0.f;
    int count = 1;  // SSC's damping: the mean is taken over matches + 1
    for (int j = 0; j < S; ++j) {
      if (sa[3 * j] <= 0.f) continue;
      const float ax = sa[3 * j + 1], ay = sa[3 * j + 2];
      int arg = -1;
      float dmin = std::numeric_limits<float>::max();
      for (int k = j + out.shift - W; k < j + out.shift + W; ++k) {
        const int kb = wrap(k, S);
        if (sb[3 * kb] <= 0.f) continue;
        const float ex = ax - bx[kb], ey = ay - by[kb];
        const float d2 = ex * ex + ey * ey;
        if (d2 < dmin) {
          dmin = d2;
          arg = kb;
        }
      }
      if (arg < 0) continue;
      const float ex = ax - bx[arg], ey = ay - by[arg];
      if (std::fabs(ex) < max_off && std::fabs(ey) < max_off) {
        dx += ex;
        dy += ey;
        ++count;
      }
    }
    dx /= static_cast<float>(count);
    dy /= static_cast<float>(count);
    for (int j = 0; j < S; ++j) {
      if (sb[3 * j] != 0.f) {
        bx[j] += dx;
        by[j] += dy;
      }
    }
    tx += dx;
    ty += dy;
    out.iterations = it + 1;
    if (std::fabs(dx) < tol && std::fabs(dy) < tol) break;
  }
  if (std::fabs(tx) > config_.max_translation || std::fabs(ty) > config_.max_translation) tx = ty = 0.f;
  out.x = tx;
  out.y = ty;
  return out;
}

double SemanticScanContext::score_at(const Descriptor& a, const Descriptor& b, const Alignment& pose) const {
  check_ssc(a, config_);
  check_ssc(b, config_);
  const int R = config_.num_rings, S = config_.num_sectors;
  const std::size_t off = 3 * static_cast<std::size_t>(S);
  std::vector<std::uint8_t> image;
  bin_points(b.aux.data() + off, (b.aux.size() - off) / 3, static_cast<float>(std::cos(pose.yaw)),
             static_cast<float>(std::sin(pose.yaw)), static_cast<float>(pose.x), static_cast<float>(pose.y), R, S,
             config_.max_radius, image);
  std::size_t valid = 0, equal = 0;
  for (std::size_t k = 0; k < image.size(); ++k) {
    const auto ca = static_cast<std::uint8_t>(a.values[k]);
    if (ca == 0 && image[k] == 0) continue;
    ++valid;
    equal += ca == image[k] ? 1 : 0;
  }
  return valid ? static_cast<double>(equal) / static_cast<double>(valid) : 0.0;
}

std::pair<double, int> SemanticScanContext::shift_match(const Descriptor& a, const Descriptor& b) const {
  check_ssc(a, config_);
  check_ssc(b, config_);
  const int R = config_.num_rings, S = config_.num_sectors;
  // Per shift i: the bins non-empty in both (overlap) and those of equal class among them; the
  // bins non-empty in either are then |a| + |b| - overlap.
  std::vector<long long> overlap(static_cast<std::size_t>(S), 0), equal(static_cast<std::size_t>(S), 0);
  long long na = 0, nb = 0;
  if (R <= 64) {
    // Each sector's rings as bit masks, one per class and one for any class: a pair of sectors
    // (j of a, j + i of b) costs one popcount per class present in a's sector.
    constexpr int C = semantic::kTrainClasses;  // classes 1..19; slot 0: any class
    std::vector<std::uint64_t> ma(static_cast<std::size_t>(C) * S, 0), mb(static_cast<std::size_t>(C) * S, 0);
    std::vector<std::vector<int>> present(static_cast<std::size_t>(S));
    for (int r = 0; r < R; ++r)
      for (int j = 0; j < S; ++j) {
        const std::size_t k = static_cast<std::size_t>(r) * S + j;
        const std::uint64_t bit = std::uint64_t{1} << r;
        if (const auto ca = static_cast<int>(a.values[k]); ca > 0 && ca < C) {
          ma[j] |= bit;
          std::uint64_t& m = ma[static_cast<std::size_t>(ca) * S + j];
          if (!m) present[j].push_back(ca);
          m |= bit;
          ++na;
        }
        if (const auto cb = static_cast<int>(b.values[k]); cb > 0 && cb < C) {
          mb[j] |= bit;
          mb[static_cast<std::size_t>(cb) * S + j] |= bit;
          ++nb;
        }
      }
    for (int j = 0; j < S; ++j) {
      if (!ma[j]) continue;
      for (int i = 0; i < S; ++i) {
        const int jb = j + i < S ? j + i : j + i - S;
        if (!mb[jb]) continue;
        overlap[i] += __builtin_popcountll(ma[j] & mb[jb]);
        for (const int c : present[j])
          equal[i] += __builtin_popcountll(ma[static_cast<std::size_t>(c) * S + j] & mb[static_cast<std::size_t>(c) * S + jb]);
      }
    }
  } else {
    for (int r = 0; r < R; ++r)
      for (int j = 0; j < S; ++j) {
        na += a.values[static_cast<std::size_t>(r) * S + j] != 0.f;
        nb += b.values[static_cast<std::size_t>(r) * S + j] != 0.f;
      }
    for (int i = 0; i < S; ++i)
      for (int r = 0; r < R; ++r)
        for (int j = 0; j < S; ++j) {
          const float ca = a.values[static_cast<std::size_t>(r) * S + j];
          const float cb = b.values[static_cast<std::size_t>(r) * S + (j + i) % S];
          overlap[i] += ca != 0.f && cb != 0.f;
          equal[i] += ca != 0.f && ca == cb;
        }
  }
  double best = -1.0;
  int best_shift = 0;
  for (int i = 0; i < S; ++i) {
    const long long valid = na + nb - overlap[i];
    const double score = valid ? static_cast<double>(equal[i]) / static_cast<double>(valid) : 0.0;
    if (score > best) {
      best = score;
      best_shift = i;
    }
  }
  return {best, best_shift};
}

double SemanticScanContext::similarity(const Descriptor& a, const Descriptor& b) const {
  if (!config_.pre_align) return shift_match(a, b).first;
  return score_at(a, b, align(a, b));
}

std::optional<double> SemanticScanContext::relative_yaw(const Descriptor& a, const Descriptor& b) const {
  if (!config_.pre_align) return shift_to_yaw(-shift_match(a, b).second, config_.num_sectors);
  return align(a, b).yaw;
}

std::vector<std::uint8_t> SemanticScanContext::class_image(const PointCloud& cloud, const Alignment& pose) const {
  if (!cloud.empty() && !cloud.labelled()) throw Error("ssc: class_image needs a label per point");
  std::vector<float> pts;
  pts.reserve(3 * cloud.size());
  for (std::size_t k = 0; k < cloud.size(); ++k) {
    const std::uint8_t c = semantic::train_class(cloud.labels[k]);
    if (kPriority[c] == 0) continue;
    pts.insert(pts.end(), {cloud.points[k].x, cloud.points[k].y, static_cast<float>(c)});
  }
  std::vector<std::uint8_t> image;
  bin_points(pts.data(), pts.size() / 3, static_cast<float>(std::cos(pose.yaw)), static_cast<float>(std::sin(pose.yaw)),
             static_cast<float>(pose.x), static_cast<float>(pose.y), config_.num_rings, config_.num_sectors,
             config_.max_radius, image);
  return image;
}

}  // namespace dsc

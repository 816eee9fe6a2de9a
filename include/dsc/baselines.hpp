#pragma once
// The four classic place-recognition baselines, each a dsc::Method, written from their papers:
//   ScanContext          "sc"    Kim & Kim, IROS 2018 (+ the sector-key alignment of its public code)
//   IntensityScanContext "isc"   Wang, Wang & Xie, ICRA 2020
//   M2DP                 "m2dp"  He, Wang & Zhang, IROS 2016
//   LidarIris            "iris"  Wang et al., "LiDAR Iris for Loop-Closure Detection", IROS 2020
// and the semantic one, which needs a SemanticKITTI label per point (PointCloud::labels):
//   SemanticScanContext  "ssc"   Li et al., "SSC: Semantic Scan Context for Large-Scale Place
//                                Recognition", IROS 2021 (+ the defaults of its public code)
//                        "ssc-nicp" the same without the global ICP pre-alignment (the DSC
//                                paper's SSC-NICP): class images compared at every sector shift
// Design choices, defaults and measured numbers: docs/baselines.md.
//
// Common behaviour:
//  * describe() of an EMPTY cloud (or one with no point inside the grid) is not an error: it
//    gives a descriptor of the normal shape whose image is all zeros. Such a descriptor matches
//    nothing: SC and Iris give distance 1.0 (similarity -1) and ISC similarity 0 wherever no
//    column / bit is valid in both; M2DP gives the zero vector, far from every real scan.
//  * similarity() of descriptors whose shape does not fit the method's configuration (e.g. one
//    made by another method or another configuration) throws dsc::Error (BadInput).
//  * Every method is stateless after construction: describe/similarity are thread-safe.
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "dsc/method.hpp"

namespace dsc {

// ---------------------------------------------------------------------------------------------
// Scan Context: a rings x sectors polar bird's-eye image, bin = max over the bin's points of
// (z + lidar_height), empty bins 0. Distance = 1 - mean cosine of corresponding columns, columns
// that are all zero in either image skipped, minimised over column shifts.
struct ScanContextConfig {
  int num_rings = 20;            // radial bins over [0, max_radius]
  int num_sectors = 60;          // azimuth bins over [0, 360) degrees (6 degrees each)
  double max_radius = 80.0;      // metres; points farther (in x-y) are dropped
  double lidar_height = 2.0;     // added to z before taking the max (the reference's LIDAR_HEIGHT)
  // Shift search: the sector key (column means) alignment picks an initial shift s0, then the
  // full distance is evaluated at s0 - search_radius .. s0 + search_radius (3 = the reference's
  // SEARCH_RATIO 0.1 of 60 sectors, halved). full_search = true evaluates every shift instead.
  int search_radius = 3;
  bool full_search = false;
  int candidates = 10;           // ring-key candidates re-ranked by the distance (NUM_CANDIDATES_FROM_TREE)
};

// Descriptor layout: rows = num_rings, cols = num_sectors, values = the image (row-major, ring
// r sector c at r * num_sectors + c), key = ring key (row means, num_rings), aux = sector key
// (column means, num_sectors) followed by the column L2 norms (num_sectors).
class ScanContext : public Method {
 public:
  explicit ScanContext(ScanContextConfig config = {});

  std::string name() const override { return "sc"; }
  Descriptor describe(const PointCloud& cloud) const override;
  double similarity(const Descriptor& a, const Descriptor& b) const override;  // -distance
  RetrievalTraits retrieval() const override { return {false, config_.candidates}; }
  // shift * 360 / num_sectors degrees, wrapped to (-pi, pi] (radians).
  std::optional<double> relative_yaw(const Descriptor& a, const Descriptor& b) const override;

  // The distance and the best column shift s: column j of a is compared with column
  // (j - s) mod num_sectors of b; s * 360 / num_sectors degrees is the yaw of b's sensor in a's
  // frame. 1.0 (shift 0) where no column is non-empty in both.
  std::pair<double, int> distance(const Descriptor& a, const Descriptor& b) const;
  // The distance at one given shift (no search).
  double distance_at_shift(const Descriptor& a, const Descriptor& b, int shift) const;

  const ScanContextConfig& config() const noexcept { return config_; }

 private:
  ScanContextConfig config_;
};

// ---------------------------------------------------------------------------------------------
// Intensity Scan Context: the same polar grid, bin = max intensity of its points (the paper's
// choice), plus the binary occupancy image. Coarse-to-fine matching as the paper: the column
// shift maximising the geometric similarity (1 - XOR(occupancy a, shifted occupancy b) / count)
// is searched over ALL shifts (cheap: one popcount per column), then the intensity similarity
// (mean column cosine at that shift, columns empty in either image skipped) is the score.
struct IntensityScanContextConfig {
  int num_rings = 20;            // radial bins over [0, max_radius] (at most 64)
  int num_sectors = 60;          // azimuth bins over [0, 360) degrees
  double max_radius = 80.0;      // metres; points farther are dropped
  bool mean_intensity = false;   // bin = mean instead of max intensity (an option; the paper uses max)
  int candidates = 10;           // ring-key candidates re-ranked by similarity()
};

// Descriptor layout: rows = num_rings, cols = num_sectors, values = max-intensity image
// (row-major), key = ring key (row means of the intensity image), aux = occupancy image
// (0/1, row-major, rows x cols) followed by the column L2 norms of the intensity image.
class IntensityScanContext : public Method {
 public:
  explicit IntensityScanContext(IntensityScanContextConfig config = {});

  std::string name() const override { return "isc"; }
  Descriptor describe(const PointCloud& cloud) const override;
  // Intensity similarity in [0, 1] (for non-negative intensities) at the geometric best shift;
  // 0 where no column is non-empty in both.
  double similarity(const Descriptor& a, const Descriptor& b) const override;
  RetrievalTraits retrieval() const override { return {false, config_.candidates}; }
  std::optional<double> relative_yaw(const Descriptor& a, const Descriptor& b) const override;

  struct Match {
    int shift = 0;                      // same convention as ScanContext::distance
    double geometric_similarity = 0.0;  // 1 - XOR count / ((count a + count b) / 2), in [-1, 1]
    double intensity_similarity = 0.0;  // the score
  };
  Match match(const Descriptor& a, const Descriptor& b) const;

  const IntensityScanContextConfig& config() const noexcept { return config_; }

 private:
  IntensityScanContextConfig config_;
};

// ---------------------------------------------------------------------------------------------
// M2DP: centre + PCA-align the cloud; project it onto p x q planes (normal azimuth i*pi/p,
// elevation j*pi/(2q)); on each plane count points in t concentric rings (radii (k/t)^2 * rho_max,
// rho_max = the farthest point from the centroid) x l sectors (the plane's x-axis = the projected
// first principal axis) -> the (p*q) x (t*l) matrix A; descriptor = [first left singular vector;
// first right singular vector] of A (sign: non-negative sum), 64 + 128 = 192 values, norm sqrt 2.
struct M2dpConfig {
  int num_azimuths = 4;          // p
  int num_elevations = 16;       // q
  int num_rings = 16;            // t
  int num_sectors = 8;           // l
  // PCA axes have arbitrary signs; the paper leaves them so. true (our addition) orients each
  // axis so that the third moment of the projections is >= 0 (and z = x cross y), which makes
  // the descriptor invariant to rotations of the cloud rather than to rotations up to axis flips.
  bool disambiguate_pca_signs = true;
};

// Descriptor layout: rows = 1, cols = 192, values = key = the descriptor; aux empty.
class M2dp : public Method {
 public:
  explicit M2dp(M2dpConfig config = {});

  std::string name() const override { return "m2dp"; }
  Descriptor describe(const PointCloud& cloud) const override;
  double similarity(const Descriptor& a, const Descriptor& b) const override;  // -L2
  RetrievalTraits retrieval() const override { return {true, 1}; }

  const M2dpConfig& config() const noexcept { return config_; }

 private:
  M2dpConfig config_;
};

// ---------------------------------------------------------------------------------------------
// LiDAR-Iris: a num_radial x num_angular polar image whose pixel is the 8-bit code of which of
// num_layers height layers hold a point; each row (along the angle, circularly) is filtered with
// num_scales 1-D Log-Gabor filters (frequency domain, DFT of length num_angular); the signs of
// the real and imaginary responses are the binary feature map, pixels whose response amplitude
// is below mask_threshold are masked. Distance = masked Hamming distance minimised over column
// shifts (coarse-to-fine by default: the shifts aligning the per-column occupancy signatures best
// are refined within +-refine_radius columns; full_search tries all num_angular shifts).
struct LidarIrisConfig {
  int num_radial = 80;           // range bins over [0, max_radius)
  int num_angular = 360;         // azimuth bins over [0, 360) degrees
  double max_radius = 80.0;      // metres; points at or beyond are dropped
  int num_layers = 8;            // height layers (bits of a pixel), at most 8
  double z_min = -3.0;           // metres (sensor frame); layer k covers z_min + k*layer_height ..
  double layer_height = 1.0;     // points outside [z_min, z_min + num_layers*layer_height) clamp into the end layers
  int num_scales = 4;            // Log-Gabor scales
  double min_wavelength = 18.0;  // pixels (angular bins), smallest scale's wavelength
  double wavelength_mult = 1.6;  // wavelength ratio between scales
  double sigma_on_f = 0.75;      // Log-Gabor bandwidth sigma / f0
  double mask_threshold = 1e-4;  // response amplitude below which a bit is masked
  bool full_search = false;      // try every shift (slower, exact minimum)
  int coarse_candidates = 3;     // coarse: how many signature-alignment peaks are refined
  int refine_radius = 4;         // coarse: +- columns searched around each peak
  int candidates = 10;           // key candidates re-ranked by similarity()
};

// Descriptor layout: rows = num_angular, cols = 2 * W with W = ceil(num_radial*num_scales/16):
// row c holds the column's real-part bits then imaginary-part bits, 16 bits per float (exact
// integers 0..65535; bit index radial*num_scales + scale). aux = the mask bits in the same
// packing (num_angular * W), then the per-column occupancy signature (num_angular: set bits of
// the column). key = occupied fraction of each radial row (num_radial).
class LidarIris : public Method {
 public:
  explicit LidarIris(LidarIrisConfig config = {});

  std::string name() const override { return "iris"; }
  Descriptor describe(const PointCloud& cloud) const override;
  double similarity(const Descriptor& a, const Descriptor& b) const override;  // -distance
  RetrievalTraits retrieval() const override { return {false, config_.candidates}; }
  std::optional<double> relative_yaw(const Descriptor& a, const Descriptor& b) const override;

  // Masked Hamming distance in [0, 1] and best shift (same convention as ScanContext::distance,
  // in angular bins); 1.0 (shift 0) where no bit is valid in both.
  std::pair<double, int> distance(const Descriptor& a, const Descriptor& b) const;
  double distance_at_shift(const Descriptor& a, const Descriptor& b, int shift) const;

  // The raw 8-bit code image (num_radial x num_angular, row-major), before filtering.
  std::vector<std::uint8_t> code_image(const PointCloud& cloud) const;

  const LidarIrisConfig& config() const noexcept { return config_; }

 private:
  LidarIrisConfig config_;
  std::vector<double> filters_;  // Log-Gabor transfer functions, num_scales x num_angular
};

// ---------------------------------------------------------------------------------------------
// Semantic Scan Context: a rings x sectors polar bird's-eye image whose bin holds the class of
// highest priority among its points (SemanticKITTI evaluation classes; the dynamic ones - car,
// person, ... - never count). Matching aligns b onto a first with the two-step global ICP on a
// per-sector range signature of the structure classes (building, fence, trunk, pole,
// traffic-sign): (1) the yaw is the sector shift minimising the L1 difference of the two range
// signatures, (2) the translation is found by ICP between the signature points of a and the
// yaw-rotated ones of b, each matched to its nearest neighbour within +-icp_window sectors. b's
// points are then moved by that pose and binned again; the score is the fraction of bins,
// among those non-empty in either image, whose classes agree.
struct SemanticScanContextConfig {
  int num_rings = 50;              // rings of max_radius / num_rings metres (1 m)
  int num_sectors = 360;           // sectors of 1 degree from -180 degrees (SSC: pi + atan2)
  double max_radius = 50.0;        // metres; points at or beyond are not binned
  int icp_iterations = 100;        // translation ICP: at most this many steps ...
  double icp_tolerance = 1e-5;     // ... stopping when both components of a step are below (m)
  int icp_window = 10;             // sectors searched on either side for a nearest neighbour
  double icp_max_offset = 3.0;     // a match counts when |dx| and |dy| are below this (m)
  double max_translation = 5.0;    // a translation with |x| or |y| above this is dropped (m)
  // Our additions. Points are kept for the re-binning at similarity time; point_cell > 0 merges
  // them on a square grid of that size (m), keeping the highest-priority point of each cell
  // (0: every point). key: fraction of bins of each class per group of key_ring_group rings.
  double point_cell = 0.1;
  int key_ring_group = 5;
  int candidates = 10;             // key candidates re-ranked by similarity()
  // false: SSC-NICP ("ssc-nicp"). No two-step global ICP: the score is the bin agreement of the
  // two class images at the sector shift that maximises it (all num_sectors shifts, first
  // maximum), no translation, no re-binning; the descriptor keeps no points (aux = signature).
  bool pre_align = true;
};

// Descriptor layout: rows = num_rings, cols = num_sectors, values = class image (evaluation
// class 0..19 per bin, 0 empty; row-major, ring r sector c at r * num_sectors + c), key = class
// fractions (num_rings / key_ring_group groups x 11 static classes road .. traffic-sign),
// aux = range signature (num_sectors x {range, x, y}; 0 where a sector has no structure point)
// followed by the kept points ({x, y, class} each, within max_radius + sqrt(2) * max_translation).
// The pose that moves b's points onto a's: p_a = R(yaw) p_b + (x, y).
struct SscAlignment {
  int shift = 0;       // sector i: a's sector j is matched with b's sector j + i
  double yaw = 0.0;    // radians, -shift sectors wrapped to (-pi, pi]
  double x = 0.0;      // metres (0 when the ICP result exceeded max_translation)
  double y = 0.0;
  int iterations = 0;  // ICP steps taken
};

class SemanticScanContext : public Method {
 public:
  explicit SemanticScanContext(SemanticScanContextConfig config = {});

  std::string name() const override { return config_.pre_align ? "ssc" : "ssc-nicp"; }
  // Throws dsc::Error (BadInput) for a non-empty cloud without one label per point.
  Descriptor describe(const PointCloud& cloud) const override;
  // The score in [0, 1] (0 where no bin is non-empty in either image): score_at(a, b, align(a, b)),
  // or without pre_align shift_match(a, b).first.
  double similarity(const Descriptor& a, const Descriptor& b) const override;
  RetrievalTraits retrieval() const override { return {false, config_.candidates}; }
  std::optional<double> relative_yaw(const Descriptor& a, const Descriptor& b) const override;

  using Alignment = SscAlignment;
  Alignment align(const Descriptor& a, const Descriptor& b) const;
  // The score of a against b moved by `pose` (no search).
  double score_at(const Descriptor& a, const Descriptor& b, const Alignment& pose) const;
  // SSC-NICP's match: the largest bin agreement of a's class image with b's turned by a whole
  // number of sectors, and that shift i (a's sector j against b's sector j + i, as Alignment).
  std::pair<double, int> shift_match(const Descriptor& a, const Descriptor& b) const;

  // Evaluation class (0..19, dsc/semantic.hpp) of each bin of `cloud` moved by `pose`.
  std::vector<std::uint8_t> class_image(const PointCloud& cloud, const Alignment& pose = {}) const;
  // SSC's priority of an evaluation class when a bin holds several (0: never shown).
  static int priority(std::uint8_t train_class);

  const SemanticScanContextConfig& config() const noexcept { return config_; }

 private:
  SemanticScanContextConfig config_;
};

// The baselines by name ("sc", "isc", "m2dp", "iris", "ssc", "ssc-nicp") with default configurations; throws
// dsc::Error (BadInput) naming the unknown name.
MethodPtr make_baseline(const std::string& name);

}  // namespace dsc

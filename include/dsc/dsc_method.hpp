#pragma once
// Deep Scan Context (paper, Sec. III-C) behind the common Method interface. No torch types here:
// the network lives in src/model (LibTorch); this header only names the configuration and the
// method object.
//
//   auto dsc = dsc::DscMethod::load("models/dsc-default.dscm");   // or random_init(seed)
//   dsc::Descriptor d = dsc.describe(cloud);                     // 1 x 256, unit L2 norm
//
// Pipeline of describe(): segmentation -> segment features -> graph (valid segments are the
// nodes; kNN in Euclidean space and in eigenvalue space) -> two EdgeConv branches -> NetVLAD over
// the valid nodes -> FC -> L2 normalisation. docs/model.md explains every default.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "dsc/features.hpp"
#include "dsc/method.hpp"
#include "dsc/resources.hpp"  // default_model_path() finds the install a program is compiled against
#include "dsc/point_cloud.hpp"

namespace dsc {

// How the three eigenvalues (lambda1 >= lambda2 >= lambda3 >= 0, m^2) of a segment become the
// eigenvalue-branch node features (and the space of the eigenvalue kNN graph).
enum class EigenTransform {
  Raw,     // (lambda1, lambda2, lambda3) as they are (m^2)
  Log,     // ln(lambda_i + eigen_log_epsilon): eigenvalues span orders of magnitude (default)
  Ratios,  // (linearity, planarity, scattering) = ((l1-l2)/l1, (l2-l3)/l1, l3/l1): scale-free
};

const char* to_string(EigenTransform t);
EigenTransform eigen_transform_from_string(const std::string& s);  // "raw" | "log" | "ratios"

// The frame in which the first EdgeConv layer of the Euclidean branch sees the centroids.
enum class EdgeFrame {
  // The paper: the edge feature (p_j - p_i, p_j) in the sensor frame. Turning the sensor about z
  // turns every input, so the descriptor depends on the heading (a reverse revisit differs).
  Sensor,
  // The same edge feature rotated about z into node i's own radial frame (e_r = p_i's horizontal
  // direction, e_t = z x e_r, z): R_i (p_j - p_i), R_i p_j with R_i p_i = (r_i, 0, z_i). The
  // kNN graphs, the eigenvalues and everything after layer 1 are unchanged by a rotation about
  // z, so the descriptor of rotated segment features is exactly the same (yaw-invariant), and no
  // local geometry is lost: only the absolute azimuth of each node. docs/model.md.
  Polar,
};
const char* to_string(EdgeFrame f);
EdgeFrame edge_frame_from_string(const std::string& s);  // "sensor" | "polar"

// How the layout pooling's sectors x rings x width grid enters the FC.
enum class LayoutReadout {
  // The grid itself, anchored at the sensor's x axis: the descriptor depends on the heading.
  Grid,
  // The magnitude of its discrete Fourier transform along the sectors, per ring and channel
  // (frequencies 0 .. sectors / 2), as RING / RING++ and LiDAR-Iris do with their polar images.
  // A turn of the scan by whole layout sectors circularly shifts the grid along the sectors and
  // leaves these magnitudes exactly as they are; with EdgeFrame::Polar node features the whole
  // descriptor is then invariant to such turns, and close to invariant to any other (nodes move
  // between cells only at cell borders). docs/model.md.
  Fourier,
  // The Fourier magnitudes, and the relative phase of neighbouring rings: for frequencies
  // 1 .. sectors / 4 and rings r = 0 .. rings - 2, p = X_r(f) conj(X_r+1(f)) scaled to
  // p / sqrt(|p|) (kPhaseEpsilon, model/graph.hpp), as its real and imaginary parts. A turn by
  // whole sectors multiplies every ring's X(f) by the same unit factor, so p is invariant, as the
  // magnitudes are; unlike them it keeps how the rings' patterns are turned against each other,
  // which magnitudes taken ring by ring discard. docs/model.md.
  FourierPhase,
};
const char* to_string(LayoutReadout r);
LayoutReadout layout_readout_from_string(const std::string& s);  // "grid" | "fourier" | "fourier-phase"

struct NetworkConfig {
  // Version of the model file layout written by DscMethod::save (see docs/model.md).
  static constexpr std::uint32_t kFormatVersion = 1;

  // Segmentation (Ns x Nr to Lmax) and the minimum number of points of a valid segment (node).
  FeatureConfig features;

  // Neighbours of each node in the two static graphs. The node itself is its first neighbour
  // (DGCNN convention), so an isolated node still has a well-defined edge set; when a scan has
  // fewer valid nodes than k the list is padded by repeating the farthest found neighbour, which
  // leaves the max over neighbours unchanged. 12: the whole descriptor of a KITTI scan costs
  // 2.2 / 2.5 / 2.7 / 3.0 ms for k = 8 / 12 / 16 / 20 (docs/model.md); 12 keeps a margin under
  // the 3 ms target on a loaded machine. Training may ablate it.
  int k_euclidean = 12;
  int k_eigen = 12;

  // Output widths of the stacked EdgeConv layers of each branch (input width 3). Each layer is
  // one Linear on the edge feature (f_j - f_i, f_j) + LeakyReLU, max over the k neighbours.
  std::vector<int> euclidean_widths = {32, 64};
  std::vector<int> eigen_widths = {32, 64};
  float leaky_relu_slope = 0.2f;  // DGCNN's slope; 0 gives plain ReLU

  // NetVLAD over the concatenated last-layer features of both branches.
  int netvlad_clusters = 16;

  // Final descriptor dimension (FC from clusters * (last widths summed) to this, then L2 norm).
  int output_dim = 256;

  EigenTransform eigen_transform = EigenTransform::Log;
  // Sensor is the paper's network; Polar is the yaw-invariant variant (see EdgeFrame); it also
  // takes the segment height (a 4th, yaw-invariant input).
  EdgeFrame euclidean_frame = EdgeFrame::Sensor;
  float eigen_log_epsilon = 1e-4f;  // m^2: (1 cm)^2, keeps ln() finite for flat segments

  // Sensor-anchored layout pooling (not in the paper; 0 x 0 = off, the paper's network). NetVLAD
  // sums over the nodes wherever they are, so two places whose segments look alike but lie
  // elsewhere around the sensor get close descriptors. With layout_sectors x layout_rings > 0,
  // each node also falls in one cell of a coarse polar grid over its centroid (layout_sectors
  // equal azimuth sectors from the sensor's x axis, layout_rings equal range bands to Lmax; a
  // centroid beyond Lmax counts in the last band). A Linear (node_feature_dim -> layout_width) +
  // LeakyReLU per node is max-pooled per cell (an empty cell is 0); the cells * layout_width
  // vector, L2-normalised, is concatenated after the normalised NetVLAD vector before the FC.
  // docs/model.md, layout pooling.
  int layout_sectors = 0;
  int layout_rings = 0;
  int layout_width = 16;
  LayoutReadout layout_readout = LayoutReadout::Grid;

  // Segment height (not in the paper; 0 = off, the paper's input). With a unit u > 0 (metres),
  // each node's Euclidean-branch input gets a 4th value, the segment's highest point z / u
  // (SegmentFeatures::max_z, Scan Context's bin value); the kNN graph stays over the centroids.
  // A parked car moves a segment's centroid and eigenvalues, but not the highest point of a
  // segment that also holds a facade behind it (docs/model.md, segment height).
  float max_height_unit = 0.f;
  // Sensor-independent height (0 = off): the height input becomes min(max_z, r tan(e)) with r
  // the centroid's horizontal range and e this elevation (degrees). A sensor sees a facade up to
  // r tan(its highest beam): +2 deg on an HDL-64E, +15 on a VLP-16, +16.6 on an OS1-64, so the
  // raw highest point of one facade differs by metres between sensors; capped at the elevation
  // every common spinning LiDAR covers, it does not. 2 deg = the HDL-64E's top beam.
  float max_height_elevation_deg = 0.f;

  // Canonical heading (not in the paper; off by default): describe() first turns the scan by
  // minus its principal horizontal axis (DscMethod::canonical_heading), so that a scan turned by
  // any angle is segmented on the same sector grid. Meant for the yaw-invariant network (polar
  // frame + Fourier layout), which is exactly invariant only to turns by whole sectors: the
  // canonical turn removes the remaining sub-sector dependence, and two passes along one street
  // (either way) get aligned grids. docs/model.md.
  bool canonical_heading = false;

  // Weight of the yaw signatures in the similarity the model's descriptors are compared with
  // (DscMethod::with_signature_weight; 0 = L2 only, the paper's). Not a layer: the network and its
  // descriptors do not depend on it; it is chosen on validation after training and kept in the
  // file so that the model is used as it was chosen. In [0, kMaxSignatureWeight].
  static constexpr float kMaxSignatureWeight = 10.f;
  float signature_weight = 0.f;

  // Loop verification gate: `dsc loop` registers only candidates whose distance (-similarity,
  // with the signature weight above) is <= this. Like the weight, chosen on validation for the
  // model and kept in its file; infinity (absent from the file): no gate. Finite values are in
  // (0, kMaxLoopThreshold] (the largest distance the similarity can give: L2 of unit vectors 2,
  // plus the largest weight times the largest signature distance 2).
  static constexpr float kMaxLoopThreshold = 2.f + 2.f * kMaxSignatureWeight;
  float loop_threshold = std::numeric_limits<float>::infinity();

  // Throws dsc::Error naming the bad field.
  void validate() const;
  // Width of the per-node feature that enters NetVLAD (sum of the two branches' last widths).
  int node_feature_dim() const;
  bool has_layout() const { return layout_sectors > 0 && layout_rings > 0; }
  bool has_max_height() const { return max_height_unit > 0.f; }
  // Width of the first Euclidean layer's node input: 3 (centroid / Lmax), 4 with the height.
  int euclidean_input_dim() const { return has_max_height() ? 4 : 3; }
  int layout_cells() const { return has_layout() ? layout_sectors * layout_rings : 0; }
  // Width of the layout vector entering the FC: cells * width (Grid), or
  // (sectors / 2 + 1) * rings * width Fourier magnitudes (Fourier), and with FourierPhase
  // 2 * phase_frequencies() * (rings - 1) * width more.
  int layout_output_dim() const;
  bool fourier_readout() const {
    return layout_readout == LayoutReadout::Fourier || layout_readout == LayoutReadout::FourierPhase;
  }
  // Frequencies 1 .. this carry the rings' relative phase (FourierPhase: sectors / 4; else 0).
  int phase_frequencies() const {
    return layout_readout == LayoutReadout::FourierPhase && has_layout() ? layout_sectors / 4 : 0;
  }
  // Width of the vector entering the FC: clusters * node_feature_dim (+ cells * layout_width).
  int fc_input_dim() const;
};

// Torch intra-op threads for this process and OpenBLAS forced to 1 thread (OpenBLAS threads
// fight torch's OpenMP threads). DscMethod::describe itself always runs on the calling thread;
// describe many scans in parallel by calling it from several threads.
void set_num_threads(int n);

// glibc serves every block above its mmap threshold (128 KiB at start) with a fresh mmap and
// returns it on free, so each large tensor costs page faults on every use: the torch forward of
// one scan takes 31-33 ms that way and 2.5 ms after this call (bench_descriptor,
// BM_ForwardTorch). Sets the mmap and trim thresholds to `bytes` (process-wide; call it once at
// the start of training or of anything running the torch path; the fast describe() path does
// not need it).
void tune_malloc_for_tensors(std::size_t bytes = std::size_t{256} << 20);

class DscMethod : public Method {
 public:
  struct Impl;  // defined in src/model (holds the torch module and the fast inference plan)

  // Deterministic random weights from `seed` (own generator, fixed parameter order).
  static DscMethod random_init(std::uint64_t seed, const NetworkConfig& config = {});
  // Reads a model file written by save() (or by the trainer). Throws dsc::Error when the file is
  // missing, truncated, corrupt (checksum), of another format version, or its weights do not
  // match the shapes its configuration implies.
  static DscMethod load(const std::filesystem::path& path);
  // Writes weights + configuration atomically; the configuration says how this method uses the
  // network (its canonical heading and signature weight), so load() gives this method back.
  void save(const std::filesystem::path& path) const;
  // Where the shipped model is looked for: model_path("dsc-default.dscm") (dsc/resources.hpp):
  // $DSC_MODEL when set, else share/dsc/models of the install found from the running code or
  // of the install the program was compiled against. (The file may not exist: callers report
  // that.)
  static std::filesystem::path default_model_path();

  explicit DscMethod(std::shared_ptr<const Impl> impl);

  // The same network describing every scan at `n` headings (yaw hypotheses, n >= 1): the
  // segment features are computed once and their centroids turned about z by 2 pi r / n,
  // r = 0 .. n-1, before the network (cheap: the segmentation is not repeated). The paper's
  // network depends on the heading (a reverse revisit, a rotated query); with n hypotheses two
  // scans of one place whose headings differ by any angle are compared at a relative heading
  // within pi / n of their own. n = 1 is the paper's method. docs/model.md, yaw hypotheses.
  DscMethod with_yaw_hypotheses(int n) const;
  int yaw_hypotheses() const noexcept { return yaw_hypotheses_; }
  // The same network with the canonical heading on or off whatever its file says (method names
  // "dsc-canon" / "dsc-nocanon" where that differs from the file).
  DscMethod with_canonical_heading(bool on) const;
  bool canonical() const noexcept { return canonical_; }
  // The same network whose similarity also weighs the yaw signatures (`aux`, below):
  // similarity = -(|a - b| + w * d_sig), d_sig = 1 - the best column-shift score of the two
  // signatures (Scan Context's distance, on the segments' max-height image the descriptor already
  // carries; no second describe). Retrieval then re-ranks the key search's candidates by it.
  // w = 0 is the plain network. Method name suffix "-sigP", P = 100 w (e.g. "dsc-sig50").
  DscMethod with_signature_weight(double w) const;
  double signature_weight() const noexcept { return signature_weight_; }
  // The verification gate (NetworkConfig::loop_threshold) of this similarity: the file's for
  // the file's similarity; another signature weight, canonical heading or yaw hypotheses than
  // the file's have none (nullopt) until one is given. with_loop_threshold(inf) removes it;
  // save() writes it.
  std::optional<double> loop_threshold() const override;
  DscMethod with_loop_threshold(double t) const;
  // 1 - the best mean sector cosine of the two yaw signatures over all column shifts (in [0, 2]);
  // nullopt when they are not signatures of this model's grid or share no non-empty sector.
  std::optional<double> signature_distance(const Descriptor& a, const Descriptor& b) const;
  // The scan's principal horizontal axis (radians, in (-pi/2, pi/2]): half the angle of
  // sum (x^2 - y^2, 2 x y) over the finite points 3-60 m from the sensor; 0 for a scan without
  // any. A turn of the scan by a adds a (mod pi).
  static double canonical_heading(const PointCloud& cloud);

  // "dsc", or "dsc-yawN" with N yaw hypotheses, then "-sigP" and "-canon" / "-nocanon" where set.
  std::string name() const override;
  // n x 256: row r is the unit descriptor at heading 2 pi r / n; key == row 0 (the scan as it
  // is). Thread-safe.
  Descriptor describe(const PointCloud& cloud) const override;
  // describe() of a cloud holding these `count` points, without copying them first (bit-identical;
  // the canonical-heading variant still turns a copy). The Python binding's zero-copy path.
  Descriptor describe_points(const Point* points, std::size_t count) const;
  Descriptor describe_features(const SegmentFeatures& features) const;
  // -L2 distance between the two unit vectors (in [-2, 0]). With yaw hypotheses: the best over
  // r of -|a_r - b_0| and -|a_0 - b_r| (symmetric in a and b).
  double similarity(const Descriptor& a, const Descriptor& b) const override;
  // Yaw (radians, in (-pi, pi]) of b's sensor in a's frame, from the descriptors' yaw signatures
  // (`aux`, below): the shift of the sectors that best aligns them, as Scan Context's column
  // shift, refined between sectors by a parabola through the best score and its neighbours.
  // nullopt when the descriptors carry no signature of this model's grid or share no sector.
  std::optional<double> relative_yaw(const Descriptor& a, const Descriptor& b) const override;
  // The yaw signature every descriptor carries in `aux` (followed by the canonical heading in
  // radians when that is on): per segment (sector-major, Ns x Nr),
  // max(0, highest point z + kYawSignatureOffset) where the segment holds a point, else 0 - Scan
  // Context's image, a by-product of the segmentation the network already ran (~5 us).
  static constexpr float kYawSignatureOffset = 2.0f;  // metres: the road below the sensor > 0
  static std::vector<float> yaw_signature(const SegmentFeatures& features);
  // Row r of the descriptor for each hypothesis r (row 0 is the key): a stored frame is found at
  // whichever heading it was seen.
  std::vector<std::vector<float>> query_keys(const Descriptor& d) const override;
  // Key search is exact and final with one hypothesis. With several, the candidates found by the
  // query keys are re-ranked by similarity() (which also compares the stored frame's turned rows
  // with the query's row 0).
  RetrievalTraits retrieval() const override {
    RetrievalTraits t;
    t.key_is_final = yaw_hypotheses_ == 1 && signature_weight_ == 0.0;
    t.candidates = t.key_is_final ? 1 : 25;
    return t;
  }

  const NetworkConfig& config() const;
  const std::shared_ptr<const Impl>& impl() const { return impl_; }

 private:
  std::shared_ptr<const Impl> impl_;
  int yaw_hypotheses_ = 1;
  bool canonical_ = false;
  double signature_weight_ = 0.0;
  double loop_threshold_ = std::numeric_limits<double>::infinity();
  // Column-shift scores of two yaw signatures (index k: b turned by +k sectors); empty when they
  // are not signatures of this model's grid.
  std::vector<double> signature_scores(const Descriptor& a, const Descriptor& b) const;
};

}  // namespace dsc

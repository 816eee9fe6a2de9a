// Writes the seed corpus of every fuzz harness: small files made by the product's own writers
// (so they are valid and reach deep into each parser), a few hand-made variants (other PCD
// layouts, edge cases), and, where ../shared/data is present, the first bytes of real files.
//
//   make_seeds OUT_DIR [SHARED_DATA_DIR]    ->  OUT_DIR/<harness>/<seed files>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "dsc/atomic_file.hpp"
#include "dsc/database.hpp"
#include "dsc/descriptor_file.hpp"
#include "dsc/eval/ground_truth.hpp"
#include "dsc/eval/harness.hpp"
#include "dsc/eval/metrics.hpp"
#include "dsc/io.hpp"
#include "fast_pnv.hpp"
#include "method_impl.hpp"

namespace fs = std::filesystem;
using namespace dsc;

namespace {

PointCloud street(std::uint32_t seed, int n) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-30.f, 30.f), h(-1.7f, 2.f);
  PointCloud c;
  for (int i = 0; i < n; ++i) {
    const float x = u(rng), y = i % 3 == 0 ? 8.f : u(rng), z = i % 3 == 0 ? h(rng) : -1.7f;
    c.points.push_back({x, y, z, float(i % 7) / 7.f});
  }
  return c;
}

void raw(const fs::path& path, const std::string& bytes) { write_file_atomic(path, bytes); }

std::string floats(const std::vector<float>& v) { return std::string(reinterpret_cast<const char*>(v.data()), v.size() * 4); }

// The first `bytes` bytes of a real file, when it exists.
void prefix_of(const fs::path& real, const fs::path& out, std::size_t bytes) {
  std::error_code ec;
  if (!fs::is_regular_file(real, ec)) return;
  std::string s = read_file(real);
  if (s.size() > bytes) s.resize(bytes);
  raw(out, s);
}

std::string pcd_header(const std::string& fields, const std::string& size, const std::string& type,
                       const std::string& count, std::size_t width, std::size_t height, const std::string& data) {
  return "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS " + fields + "\nSIZE " + size + "\nTYPE " + type +
         "\nCOUNT " + count + "\nWIDTH " + std::to_string(width) + "\nHEIGHT " + std::to_string(height) +
         "\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + std::to_string(width * height) + "\nDATA " + data + "\n";
}

// A seed of a *_large harness (fuzz_large.hpp): parameters, not a file. `mode` is the first mode
// byte that `fits`; then the limit byte (0: 256 MiB; k: 2^(16 + k % 11)), the size (an exponent,
// a 16-bit mantissa), the repeated unit, the cloud layout or message size, the declared-size byte.
template <typename Fits>
std::string large_seed(Fits fits, std::uint8_t limit, std::uint8_t exp, std::uint16_t mantissa, const std::string& unit,
                       const std::string& rest) {
  int mode = 0;
  while (mode < 255 && !fits(mode)) ++mode;
  std::string b{static_cast<char>(mode), static_cast<char>(limit), static_cast<char>(exp), static_cast<char>(mantissa & 0xff),
                static_cast<char>(mantissa >> 8), static_cast<char>(unit.size() - 1)};
  return b + unit + rest;
}

void large_seeds(const fs::path& out) {
  const std::string one("\0\0\x80\x3f", 4), zero(1, '\0');  // 1.0f, a zero byte
  const std::string f32("\1\2\0", 3), f64("\0\0\3", 3);     // x y z intensity float32 (17-byte points); float64, 4 rows
  const std::string honest(1, '\0'), plus_one(1, '\4');
  const fs::path m = out / "mcap_large", b = out / "rosbag_large", d = out / "ros2_db3_large";
  for (const auto& p : {m, b, d}) fs::create_directories(p);
  // MCAP: where = mode % 3 (zstd chunk, lz4 chunk, zstd message), kind = (mode >> 2) % (4 or 3)
  // (filler, cloud, small cloud then filler, tiny messages), sized = (mode >> 4) % 4 != 0.
  auto mcap = [](int where, int kind, bool sized) {
    return [=](int mode) { return mode % 3 == where && (mode >> 2) % (where == 2 ? 3 : 4) == kind && ((mode >> 4) % 4 != 0) == sized; };
  };
  raw(m / "zstd_cloud_4m", large_seed(mcap(0, 1, true), 9, 22, 0, one, f32 + honest));
  raw(m / "zstd_cloud_unsized_f64", large_seed(mcap(0, 1, false), 9, 21, 0x4000, one, f64 + honest));
  raw(m / "lz4_cloud_4m", large_seed(mcap(1, 1, true), 9, 22, 0, one, f32 + honest));
  raw(m / "message_zstd_cloud_4m", large_seed(mcap(2, 1, true), 9, 22, 0, one, f32 + honest));
  raw(m / "zstd_tiny_messages_8m", large_seed(mcap(0, 3, true), 9, 23, 0, zero, std::string(1, '\0') + honest));
  raw(m / "lz4_small_cloud_then_filler", large_seed(mcap(1, 2, true), 9, 21, 0x1234, one, f32 + honest));
  raw(m / "zstd_zeros_8g", large_seed(mcap(0, 0, true), 0, 33, 0, zero, honest));
  raw(m / "lz4_zeros_3g", large_seed(mcap(1, 0, false), 0, 31, 0x8000, zero, honest));
  raw(m / "zstd_cloud_one_more_declared", large_seed(mcap(0, 1, true), 4, 19, 0, one, f32 + plus_one));
  // ROS 1 bags: bz2 = mode % 2, kind = (mode >> 1) % 3.
  auto bag = [](bool bz2, int kind) { return [=](int mode) { return (mode % 2 == 1) == bz2 && (mode >> 1) % 3 == kind; }; };
  raw(b / "lz4_cloud_4m", large_seed(bag(false, 1), 9, 22, 0, one, f32 + honest));
  raw(b / "bz2_cloud_4m", large_seed(bag(true, 1), 9, 22, 0, one, f32 + honest));
  raw(b / "bz2_zeros_3g", large_seed(bag(true, 0), 0, 31, 0x8000, zero, honest));
  raw(b / "lz4_small_cloud_then_filler", large_seed(bag(false, 2), 9, 21, 0x1234, one, f64 + honest));
  raw(b / "lz4_cloud_one_less_declared", large_seed(bag(false, 1), 4, 19, 0, one, f32 + std::string(1, '\5')));
  // .db3: kind = mode % 3, sized = (mode >> 2) % 4 != 0, rows = 1 + (mode >> 4) % 3.
  auto db3 = [](int kind, bool sized, int rows) {
    return [=](int mode) { return mode % 3 == kind && ((mode >> 2) % 4 != 0) == sized && 1 + (mode >> 4) % 3 == rows; };
  };
  raw(d / "zstd_cloud_4m", large_seed(db3(1, true, 1), 9, 22, 0, one, f32));
  raw(d / "zstd_cloud_unsized_3_rows", large_seed(db3(1, false, 3), 9, 21, 0, one, f64));
  raw(d / "zstd_zeros_8g", large_seed(db3(0, true, 1), 0, 33, 0, zero, ""));
  raw(d / "zstd_zeros_unsized_8g", large_seed(db3(0, false, 1), 4, 33, 0, zero, ""));
  raw(d / "zstd_small_cloud_then_filler", large_seed(db3(2, true, 2), 9, 21, 0x1234, one, f32));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: make_seeds OUT_DIR [SHARED_DATA_DIR]\n");
    return 2;
  }
  const fs::path out = argv[1];
  const fs::path shared = argc > 2 ? fs::path(argv[2]) : fs::path();
  auto dir = [&](const char* name) {
    const fs::path d = out / name;
    fs::create_directories(d);
    return d;
  };
  const PointCloud small = street(1, 48);
  constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

  // Binary scans.
  {
    const fs::path d = dir("scan_bin");
    io::write_kitti_bin(d / "street.bin", small);
    PointCloud odd = small;
    odd.points.push_back({kNaN, 1.f, 2.f, 0.f});
    odd.points.push_back({3e38f, -3e38f, 1e-44f, 0.f});
    io::write_kitti_bin(d / "nan_huge.bin", odd);
    raw(d / "empty.bin", "");
    raw(d / "three_fields.bin", floats({1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15}));
    raw(d / "nclt.bin", std::string("\x10\x27\x20\x4e\x30\x75\x80\x05\xff\xff\x00\x00\x10\x27\x01\x1f", 16));
    if (!shared.empty()) {
      prefix_of(shared / "kitti/sequences/00/velodyne/000000.bin", d / "kitti00_000000_prefix.bin", 4096);
      prefix_of(shared / "kitti/sequences/08/labels/000720.label", d / "kitti08_000720_label_prefix.bin", 2048);
      prefix_of(shared / "other_sensors/nclt/1326652795280148.bin", d / "nclt_prefix.bin", 2048);
      prefix_of(shared / "other_sensors/ouster_newer_college/raw_00.bin", d / "ouster_prefix.bin", 2400);
    }
  }
  // PCD.
  {
    const fs::path d = dir("pcd");
    std::string bin = pcd_header("x y z intensity", "4 4 4 4", "F F F F", "1 1 1 1", small.size(), 1, "binary");
    bin += std::string(reinterpret_cast<const char*>(small.points.data()), small.size() * sizeof(Point));
    raw(d / "xyzi_binary.pcd", bin);
    std::string ascii = pcd_header("x y z intensity", "4 4 4 4", "F F F F", "1 1 1 1", 6, 1, "ascii");
    for (std::size_t i = 0; i < 6; ++i)
      ascii += std::to_string(small.points[i].x) + " " + std::to_string(small.points[i].y) + " " +
               std::to_string(small.points[i].z) + " " + std::to_string(small.points[i].intensity) + "\n";
    raw(d / "xyzi_ascii.pcd", ascii);
    // Mixed types, padding, another field order, organised with NaNs, trailing bytes.
    std::string mixed = pcd_header("_ z y x rgb ring", "1 8 4 4 4 2", "U F F F U U", "3 1 1 1 1 1", 2, 2, "binary");
    for (int i = 0; i < 4; ++i) {
      const unsigned char pad[3] = {1, 2, 3};
      const double z = i == 2 ? std::nan("") : 0.5 * i;
      const float y = 1.f * float(i), x = -2.f * float(i);
      const std::uint32_t rgb = 0xff00ffu;
      const std::uint16_t ring = static_cast<std::uint16_t>(i);
      mixed.append(reinterpret_cast<const char*>(pad), 3);
      mixed.append(reinterpret_cast<const char*>(&z), 8);
      mixed.append(reinterpret_cast<const char*>(&y), 4);
      mixed.append(reinterpret_cast<const char*>(&x), 4);
      mixed.append(reinterpret_cast<const char*>(&rgb), 4);
      mixed.append(reinterpret_cast<const char*>(&ring), 2);
    }
    raw(d / "mixed_organised.pcd", mixed + "trailing");
    raw(d / "no_points_line.pcd", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 1\nDATA ascii\n1 2 3\n4 5 6\n");
    raw(d / "count_ints.pcd", pcd_header("x y z i", "2 2 2 1", "I I I U", "1 1 1 1", 2, 1, "ascii") + "1 2 3 4\n-5 6 7 255\n");
    raw(d / "compressed.pcd", pcd_header("x y z", "4 4 4", "F F F", "1 1 1", 1, 1, "binary_compressed") + "xxxxxxxx");
    if (!shared.empty()) {
      prefix_of(shared / "other_sensors/vlp16_lidar_iris/16line.pcd", d / "vlp16_prefix.pcd", 4096);
      prefix_of(shared / "other_sensors/vlp16_lidar_iris/64line.pcd", d / "hdl64_ascii_prefix.pcd", 4096);
    }
  }
  // Ground truth text.
  {
    const fs::path d = dir("ground_truth");
    std::vector<Eigen::Matrix4d> poses;
    for (int i = 0; i < 4; ++i) {
      Eigen::Matrix4d p = Eigen::Matrix4d::Identity();
      p(0, 3) = 0.1 * i;
      p(2, 3) = 1.37e-3 * i * i;
      p(0, 1) = i == 2 ? -1e-17 : 0.0;
      poses.push_back(p);
    }
    io::write_poses(d / "poses.txt", poses);
    io::write_times(d / "times.txt", {0.0, 0.1037, 0.2075, 1e9});
    Eigen::Matrix4d tr = Eigen::Matrix4d::Identity();
    tr(0, 1) = -1.0;
    tr(1, 0) = 1.0;
    io::write_calib_tr(d / "calib.txt", tr);
    raw(d / "calib_full.txt", "P0: 7.18e+02 0 6.07e+02 0 0 7.18e+02 1.85e+02 0 0 0 1 0\r\n"
                              "Tr_velo_to_cam: 4.27e-04 -9.99e-01 -8.08e-03 -1.19e-02 -7.21e-03 8.08e-03 -9.99e-01 -5.40e-02 "
                              "9.99e-01 4.85e-04 -7.20e-03 -2.92e-01\n\n");
    raw(d / "signs_tabs.txt", "+1\t-0 .5e1\n2\n\n");
    if (!shared.empty()) {
      prefix_of(shared / "kitti/sequences/00/poses.txt", d / "kitti00_poses_prefix.txt", 2048);
      prefix_of(shared / "kitti/sequences/00/times.txt", d / "kitti00_times_prefix.txt", 512);
      prefix_of(shared / "kitti/sequences/00/calib.txt", d / "kitti00_calib.txt", 4096);
    }
  }
  // Pair lists and score files.
  {
    const fs::path d = dir("eval_text");
    eval::write_pairs(d / "pairs.txt", {{10, 2, 1}, {11, 3, 0}, {4294967295u, 0, 1}});
    eval::write_score_label(d / "scores.txt", {0.5, -1.25e-3, std::numeric_limits<double>::infinity()}, {1, 0, 0});
    raw(d / "blank_lines.txt", "\n000010 000002 1\r\n\n  7 3 0  \n");
    if (!shared.empty()) prefix_of(shared / "kitti/ssc_pairs/neg_1/00.txt", d / "ssc_00_prefix.txt", 2048);
  }
  // Descriptor files.
  {
    const fs::path d = dir("descriptor_file");
    io::DescriptorFile f;
    f.method = "m2dp";
    f.rows = 1;
    f.cols = 4;
    Descriptor one;
    one.rows = 1;
    one.cols = 4;
    for (std::uint64_t k = 0; k < 3; ++k) {
      one.values = {0.1f * float(k), -1.f, 3e38f, 1e-40f};
      f.append(k * 5, one);
    }
    io::write_descriptor_file(d / "three.dscd", f);
    io::DescriptorFile e;
    e.method = "sc";
    e.rows = 2;
    e.cols = 3;
    io::write_descriptor_file(d / "empty.dscd", e);
  }
  // Model files: the container of a tiny network (decode_model does not need the weights to fit
  // the network; DscMethod::load checks that after).
  {
    const fs::path d = dir("model_file");
    model::ModelBlob blob;
    blob.config.euclidean_widths = {2};
    blob.config.eigen_widths = {2};
    blob.config.netvlad_clusters = 1;
    blob.config.output_dim = 2;
    blob.tensors.push_back({"euclidean0.weight", {2, 6}, std::vector<float>(12, 0.25f)});
    blob.tensors.push_back({"euclidean0.bias", {2}, {0.f, -1.f}});
    blob.tensors.push_back({"fc.weight", {2, 4}, {1, 2, 3, 4, 5, 6, 7, 8}});
    write_file_atomic(d / "tiny.dscm", model::encode_model(blob));
    blob.config.layout_sectors = 4;
    blob.config.layout_rings = 2;
    blob.config.layout_width = 2;
    blob.config.max_height_unit = 2.5f;
    blob.config.euclidean_frame = EdgeFrame::Sensor;
    blob.tensors.push_back({"empty", {0, 3}, {}});
    write_file_atomic(d / "tiny_layout.dscm", model::encode_model(blob));
    raw(d / "config.json", model::config_to_json(blob.config));
  }
  // PointNetVLAD model files: a tiny network whose weights fit its configuration, and one with
  // the last MLP layer's bias missing.
  {
    const fs::path d = dir("pnv_model_file");
    PointNetVladConfig c;
    c.input.num_points = 16;
    c.mlp_widths = {4, 8};
    c.netvlad_clusters = 2;
    c.output_dim = 4;
    std::vector<model::NamedTensor> tensors;
    int k = 0;
    for (const auto& [name, shape] : model::pointnetvlad_tensor_shapes(c)) {
      std::size_t n = 1;
      for (auto e : shape) n *= static_cast<std::size_t>(e);
      std::vector<float> v(n);
      for (auto& x : v) x = 0.1f * static_cast<float>((k++ % 11) - 5);
      tensors.push_back({name, shape, v});
    }
    write_file_atomic(d / "tiny.dscm", model::encode_pointnetvlad(c, tensors));
    tensors.erase(tensors.begin() + 3);
    write_file_atomic(d / "missing_bias.dscm", model::encode_pointnetvlad(c, tensors));
  }
  // Database files.
  {
    const fs::path d = dir("database");
    Database db(4);
    for (int i = 0; i < 3; ++i) {
      std::optional<Eigen::Matrix4d> pose;
      if (i != 1) {
        pose = Eigen::Matrix4d::Identity();
        (*pose)(0, 3) = i;
      }
      db.add(std::vector<float>{1.f * float(i), 0.5f, -0.25f, 0.f}, 100 + i, 0.1 * i, pose,
             std::vector<float>(static_cast<std::size_t>(i), 2.f));
    }
    db.save(d / "three.dscdb");
    Database empty(2);
    empty.save(d / "empty.dscdb");
  }
  // Descriptor cache entries.
  {
    const fs::path d = dir("cache_entry");
    Descriptor x;
    x.rows = 2;
    x.cols = 2;
    x.values = {1, 2, 3, 4};
    x.key = {0.5f, 0.25f};
    eval::write_descriptor(d / "000001.desc", x);
    x.aux = {9.f};
    eval::write_descriptor(d / "000002.desc", x);
  }
  // Points for the methods (float32 x y z intensity records).
  {
    const fs::path d = dir("method_points");
    raw(d / "street.bin", std::string(reinterpret_cast<const char*>(small.points.data()), small.size() * sizeof(Point)));
    PointCloud odd = street(2, 40);
    odd.points.push_back({3e19f, 0.f, 0.f, 0.f});
    odd.points.push_back({kNaN, 0.f, 1.f, kNaN});
    raw(d / "huge_and_nan.bin", std::string(reinterpret_cast<const char*>(odd.points.data()), odd.size() * sizeof(Point)));
    raw(d / "one_point.bin", floats({1, 1, 0, 0}));
  }
  large_seeds(out);
  std::printf("seeds written to %s\n", out.string().c_str());
  return 0;
}

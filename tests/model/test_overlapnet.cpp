// OverlapNet: the range projection and normals of hand-made points, the circular convolution and
// the correlation against values worked out by hand, the leg's equivariance to turns by its
// column stride, the yaw the correlation head reads, the ground-truth overlap, the model file,
// refusals, and the golden overlap of the shipped network on a real scan.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include <unistd.h>

#include "dsc/atomic_file.hpp"
#include "dsc/error.hpp"
#include "dsc/fnv1a.hpp"
#include "dsc/overlapnet.hpp"
#include "dsc/splitmix64.hpp"
#include "test_clouds.hpp"
#include "test_data.hpp"

using namespace dsc;
using namespace dsc::overlapnet;

namespace {

// A point at azimuth az (radians, atan2(y, x)) and elevation el, `range` metres away.
Point polar(double az, double el, double range, float intensity = 0.5f) {
  return {static_cast<float>(range * std::cos(el) * std::cos(az)), static_cast<float>(range * std::cos(el) * std::sin(az)),
          static_cast<float>(range * std::sin(el)), intensity};
}

// The azimuth and elevation of the centre of pixel (row, col).
double centre_azimuth(int col, const RangeConfig& c) { return -((col + 0.5) / (0.5 * c.cols) - 1.0) * M_PI; }
double centre_elevation(int row, const RangeConfig& c) {
  const double up = c.fov_up_deg * M_PI / 180, down = c.fov_down_deg * M_PI / 180;
  return (1.0 - (row + 0.5) / c.rows) * (up - down) + down;
}

std::vector<float> random_input(const RangeConfig& c, std::uint64_t seed) {
  SplitMix64 rng(seed);
  std::vector<float> x(static_cast<std::size_t>(input_channels(c)) * c.rows * c.cols);
  for (auto& v : x) v = static_cast<float>(rng.uniform());
  return x;
}

// The input rolled right by `columns` columns in every channel.
std::vector<float> rolled(const std::vector<float>& x, const RangeConfig& c, int columns) {
  std::vector<float> out(x.size());
  const std::size_t rows = x.size() / c.cols;
  for (std::size_t r = 0; r < rows; ++r)
    for (int col = 0; col < c.cols; ++col) out[r * c.cols + (col + columns) % c.cols] = x[r * c.cols + col];
  return out;
}

Descriptor descriptor_of(const Features& f) {
  Descriptor d;
  d.rows = static_cast<std::uint32_t>(f.channels);
  d.cols = static_cast<std::uint32_t>(f.columns);
  d.values = f.values;
  return d;
}

// Golden overlap of the shipped model on the real KITTI 00/000000 with itself and turned
// (DISABLED_PrintGolden prints them), recorded with the file of this FNV-1a hash.
constexpr const char* kShippedHash = "b928ed90e0818d84";
constexpr double kShippedSelf = 0.563730061, kShippedTurned = 0.556316912;

}  // namespace

TEST(OverlapNetRange, ProjectsByAzimuthAndElevationNearestWins) {
  RangeConfig c;
  PointCloud cloud;
  cloud.points.push_back(polar(centre_azimuth(450, c), centre_elevation(10, c), 20.0, 0.25f));  // straight ahead
  cloud.points.push_back(polar(centre_azimuth(450, c), centre_elevation(10, c), 12.0, 0.75f));  // same pixel, nearer
  cloud.points.push_back(polar(centre_azimuth(450, c), centre_elevation(10, c), 30.0, 0.5f));   // same pixel, farther
  cloud.points.push_back(polar(centre_azimuth(225, c), centre_elevation(63, c), 5.0));          // left (+y), lowest row
  cloud.points.push_back(polar(centre_azimuth(3, c), centre_elevation(0, c), 60.0));            // beyond max_range
  cloud.points.push_back({0.f, 0.f, 0.f, 1.f});                                                  // at the origin
  cloud.points.push_back(polar(0.0, 30 * M_PI / 180, 10.0));  // above the field of view: clamped to row 0
  const RangeImage img = range_image(cloud, c);
  ASSERT_EQ(img.rows, 64);
  ASSERT_EQ(img.cols, 900);
  EXPECT_EQ(img.valid_count(), 3u);
  EXPECT_NEAR(img.range[10 * 900 + 450], 12.0, 1e-5);
  EXPECT_FLOAT_EQ(img.intensity[10 * 900 + 450], 0.75f);
  EXPECT_NEAR(img.range[63 * 900 + 225], 5.0, 1e-5);
  EXPECT_NEAR(img.vertex[3 * (63 * 900 + 225) + 1], 5.0 * std::cos(centre_elevation(63, c)), 1e-4);  // +y
  EXPECT_NEAR(img.range[0 * 900 + 450], 10.0, 1e-5);
  // Column 450 is straight ahead: azimuth 0 falls on its left edge.
  EXPECT_NEAR(centre_azimuth(450, c), -M_PI / 900, 1e-12);
}

TEST(OverlapNetRange, NonFiniteIntensityReadsAsNone) {
  RangeConfig c;
  PointCloud cloud;
  cloud.points.push_back(polar(centre_azimuth(100, c), centre_elevation(5, c), 10.0, std::numeric_limits<float>::quiet_NaN()));
  cloud.points.push_back(polar(centre_azimuth(200, c), centre_elevation(5, c), 10.0, std::numeric_limits<float>::infinity()));
  cloud.points.push_back(polar(centre_azimuth(300, c), centre_elevation(5, c), 10.0, 0.5f));
  const RangeImage img = range_image(cloud, c);
  EXPECT_EQ(img.valid_count(), 3u);  // the points count, their intensity does not
  EXPECT_EQ(img.intensity[5 * 900 + 100], 0.f);
  EXPECT_EQ(img.intensity[5 * 900 + 200], 0.f);
  EXPECT_EQ(img.intensity[5 * 900 + 300], 0.5f);
}

TEST(OverlapNetRange, NormalsOfAWallFaceTheSensor) {
  RangeConfig c;
  PointCloud cloud;
  // A wall x = 10 seen over 40 columns and 20 rows around straight ahead.
  for (int row = 20; row < 40; ++row)
    for (int col = 430; col < 470; ++col) {
      const double az = centre_azimuth(col, c), el = centre_elevation(row, c);
      const double t = 10.0 / (std::cos(el) * std::cos(az));
      cloud.points.push_back(polar(az, el, t));
    }
  const RangeImage img = range_image(cloud, c);
  ASSERT_EQ(img.valid_count(), 800u);
  const auto in = network_input(img, c);
  const std::size_t P = 64 * 900;
  ASSERT_EQ(in.size(), 5 * P);
  for (int row = 20; row < 39; ++row)
    for (int col = 430; col < 469; ++col) {
      const std::size_t p = static_cast<std::size_t>(row) * 900 + col;
      EXPECT_NEAR(in[P + p], -1.f, 1e-5) << row << "," << col;
      EXPECT_NEAR(in[2 * P + p], 0.f, 1e-5);
      EXPECT_NEAR(in[3 * P + p], 0.f, 1e-5);
      EXPECT_NEAR(in[p], img.range[p] / 50.0, 1e-7);
      EXPECT_FLOAT_EQ(in[4 * P + p], 0.5f);
    }
  // The last column and row of the wall have no right / lower neighbour: no normal.
  EXPECT_EQ(in[P + 20 * 900 + 469], 0.f);
  EXPECT_EQ(in[P + 39 * 900 + 440], 0.f);
  // No point: depth -1, the rest zero.
  EXPECT_EQ(in[0], -1.f);
  EXPECT_EQ(in[P], 0.f);
}

TEST(OverlapNetLayers, CircularConvolutionByHand) {
  // One channel, one row of 4: kernel [1, 2, 3] (1 x 3), bias 0.5, circular padding 1.
  const std::vector<float> in{1, 2, 3, 4};
  int h = 0, w = 0;
  auto out = circular_conv(in, 1, 1, 4, {1, 2, 3}, {0.5f}, {1, 1, 3, 1, 1}, false, &h, &w);
  ASSERT_EQ(h, 1);
  ASSERT_EQ(w, 4);
  // out[x] = in[x-1] + 2 in[x] + 3 in[x+1] + 0.5, indices mod 4.
  EXPECT_EQ(out, (std::vector<float>{4 + 2 + 6 + 0.5f, 1 + 4 + 9 + 0.5f, 2 + 6 + 12 + 0.5f, 3 + 8 + 3 + 0.5f}));
  // Stride 2: columns 0 and 2.
  out = circular_conv(in, 1, 1, 4, {1, 2, 3}, {0.5f}, {1, 1, 3, 1, 2}, false, &h, &w);
  EXPECT_EQ(out, (std::vector<float>{12.5f, 20.5f}));
  // Two rows, kernel 2 x 1 (rows unpadded), two filters, ReLU.
  const std::vector<float> in2{1, 2, 3, 4, 10, 20, 30, 40};
  out = circular_conv(in2, 1, 2, 4, {1, 1, -1, 0}, {0.f, 5.f}, {2, 2, 1, 1, 1}, true, &h, &w);
  ASSERT_EQ(h, 1);
  EXPECT_EQ(out, (std::vector<float>{11, 22, 33, 44, 4, 3, 2, 1}));
}

TEST(OverlapNetLayers, CorrelationByHand) {
  Features a{1, 4, {1, 0, 0, 0}}, b{1, 4, {0, 0, 1, 0}};
  EXPECT_EQ(correlation(a, b), (std::vector<float>{0, 0, 0.25f, 0}));
  Features a2{2, 3, {1, 2, 3, 1, 0, 0}}, b2{2, 3, {3, 1, 2, 0, 1, 0}};
  // s = 0: (1*3 + 2*1 + 3*2) + (1*0) = 11; s = 1: (1*1 + 2*2 + 3*3) + (1*1) = 15; s = 2: (1*2 + 2*3 + 3*1) + 0 = 11.
  const auto c = correlation(a2, b2);
  EXPECT_FLOAT_EQ(c[0], 11.f / 3);
  EXPECT_FLOAT_EQ(c[1], 15.f / 3);
  EXPECT_FLOAT_EQ(c[2], 11.f / 3);
  EXPECT_THROW(correlation(a, a2), Error);
}

TEST(OverlapNetLeg, TurningByTheColumnStrideRollsTheFeatures) {
  const OverlapNetMethod m = OverlapNetMethod::random_init(3);
  const auto& c = m.config();
  ASSERT_EQ(c.feature_columns(), 90);
  ASSERT_EQ(c.feature_channels(), 32);
  const auto x = random_input(c.range, 11);
  const Features f = m.leg(x);
  const Features g = m.leg(rolled(x, c.range, 30));  // 3 strides of 10 columns
  ASSERT_EQ(f.values.size(), g.values.size());
  double scale = 0;
  for (float v : f.values) scale = std::max(scale, static_cast<double>(std::abs(v)));
  ASSERT_GT(scale, 0);
  for (int ch = 0; ch < f.channels; ++ch)
    for (int i = 0; i < f.columns; ++i) ASSERT_NEAR(g.at(ch, (i + 3) % 90), f.at(ch, i), 1e-5 * scale) << ch << "," << i;
  // The correlation head reads the turn: 3 columns of 4 degrees; the other way: -3.
  EXPECT_NEAR(*m.relative_yaw(descriptor_of(f), descriptor_of(g)), 3 * 2 * M_PI / 90, 1e-12);
  EXPECT_NEAR(*m.relative_yaw(descriptor_of(g), descriptor_of(f)), -3 * 2 * M_PI / 90, 1e-12);
}

TEST(OverlapNetGroundTruth, OverlapOfAScanWithItselfAndFarAway) {
  RangeConfig c;
  PointCloud cloud;
  SplitMix64 rng(4);
  for (int i = 0; i < 20000; ++i)
    cloud.points.push_back(polar(2 * M_PI * rng.uniform() - M_PI, (-24 + 26 * rng.uniform()) * M_PI / 180, 3 + 40 * rng.uniform()));
  const RangeImage img = range_image(cloud, c);
  EXPECT_DOUBLE_EQ(ground_truth_overlap(img, img, Eigen::Isometry3d::Identity(), c), 1.0);
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation() = Eigen::Vector3d(500, 0, 0);
  EXPECT_DOUBLE_EQ(ground_truth_overlap(img, img, far, c), 0.0);
  // Half the points moved 5 m outwards in b: their pixels miss by more than the 1 m tolerance.
  PointCloud moved = cloud;
  for (std::size_t i = 0; i < moved.size(); i += 2) {
    auto& p = moved.points[i];
    const float r = std::sqrt(p.x * p.x + p.y * p.y + p.z * p.z), s = (r + 5) / r;
    p.x *= s, p.y *= s, p.z *= s;
  }
  const double o = ground_truth_overlap(img, range_image(moved, c), Eigen::Isometry3d::Identity(), c);
  EXPECT_GT(o, 0.3);
  EXPECT_LT(o, 0.75);
  EXPECT_DOUBLE_EQ(ground_truth_overlap(range_image(PointCloud{}, c), img, Eigen::Isometry3d::Identity(), c), 0.0);
}

TEST(OverlapNetMethod, DescriptorHeadAndRefusals) {
  const OverlapNetMethod m = OverlapNetMethod::random_init(5);
  PointCloud cloud;
  SplitMix64 rng(6);
  for (int i = 0; i < 30000; ++i)
    cloud.points.push_back(polar(2 * M_PI * rng.uniform() - M_PI, (-24 + 26 * rng.uniform()) * M_PI / 180, 3 + 40 * rng.uniform()));
  const Descriptor d = m.describe(cloud);
  EXPECT_EQ(d.rows, 32u);
  EXPECT_EQ(d.cols, 90u);
  EXPECT_EQ(d.values.size(), 32u * 90u);
  EXPECT_EQ(d.key.size(), 32u);
  ASSERT_EQ(d.aux.size(), 1u);
  EXPECT_GT(d.aux[0], 0.2f);
  EXPECT_LT(d.aux[0], 0.5f);
  const double s = m.similarity(d, d);
  EXPECT_GT(s, 0.0);
  EXPECT_LT(s, 1.0);
  EXPECT_EQ(m.similarity(d, d), s);  // deterministic
  EXPECT_EQ(*m.relative_yaw(d, d), 0.0);
  EXPECT_FALSE(m.retrieval().key_is_final);
  EXPECT_EQ(m.retrieval().candidates, RetrievalTraits::kAllCandidates);
  Descriptor bad = d;
  bad.values.pop_back();
  EXPECT_THROW(m.similarity(d, bad), Error);
  bad = d;
  bad.cols = 45;
  EXPECT_THROW(m.relative_yaw(bad, d), Error);
  // An empty scan: every pixel empty, a valid descriptor.
  EXPECT_EQ(m.describe(PointCloud{}).aux[0], 0.f);
}

TEST(OverlapNetConfig, RefusesLegsThatDoNotEndInOneRow) {
  OverlapNetConfig c;
  EXPECT_NO_THROW(c.validate());
  c.leg.pop_back();
  c.leg.pop_back();
  EXPECT_NO_THROW(c.validate());  // (1 x 5) and (1 x 3) dropped: still one row
  c = OverlapNetConfig{};
  c.leg[4].kh = 1;  // ends in two rows
  EXPECT_THROW(c.validate(), Error);
  c = OverlapNetConfig{};
  c.leg[0].kw = 14;  // even kernel width
  EXPECT_THROW(c.validate(), Error);
  c = OverlapNetConfig{};
  c.leg[1].sw = 7;  // 450 columns not divisible
  EXPECT_THROW(c.validate(), Error);
  c = OverlapNetConfig{};
  c.block = 45;  // 90 columns: only 2 blocks
  EXPECT_THROW(c.validate(), Error);
  c = OverlapNetConfig{};
  c.range.fov_up_deg = -30;
  EXPECT_THROW(c.validate(), Error);
}

TEST(OverlapNetModelFile, RoundTripAndBadFilesNamed) {
  const auto dir = std::filesystem::temp_directory_path() / ("dsc_overlapnet_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const OverlapNetMethod m = OverlapNetMethod::random_init(9);
  m.save(dir / "m.dscm");
  const OverlapNetMethod back = OverlapNetMethod::load(dir / "m.dscm");
  const auto x = random_input(m.config().range, 2);
  EXPECT_EQ(back.leg(x).values, m.leg(x).values);
  const std::string bytes = read_file(dir / "m.dscm");
  write_file_atomic(dir / "cut.dscm", bytes.substr(0, bytes.size() / 2));
  try {
    (void)OverlapNetMethod::load(dir / "cut.dscm");
    FAIL() << "a truncated file was read";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cut.dscm"), std::string::npos) << e.what();
    EXPECT_EQ(e.kind(), Error::Kind::BadInput);
  }
  EXPECT_THROW((void)OverlapNetMethod::load(dir / "missing.dscm"), Error);
  auto t = m.tensors();
  t[0].data[0] = std::nanf("");
  EXPECT_THROW(OverlapNetMethod(m.config(), t), Error);
  t = m.tensors();
  t.pop_back();
  EXPECT_THROW(OverlapNetMethod(m.config(), t), Error);
  std::filesystem::remove_all(dir);
}

TEST(OverlapNetShipped, GoldenOverlapOnARealScan) {
  if (!test::have_shared_data()) GTEST_SKIP() << "no ../shared/data";
  const auto path = OverlapNetMethod::default_model_path();
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "no shipped OverlapNet model";
  if (hex16(fnv1a(read_file(path))) != kShippedHash) GTEST_SKIP() << "another model than the golden values'";
  const OverlapNetMethod m = OverlapNetMethod::load(path);
  const PointCloud scan = test::kitti_scan("00", 0);
  const PointCloud turned = test::rotated_z(scan, -40);  // the sensor turned by +40 degrees
  const Descriptor d = m.describe(scan), e = m.describe(turned);
  EXPECT_NEAR(m.similarity(d, d), kShippedSelf, 1e-6);
  EXPECT_NEAR(m.similarity(d, e), kShippedTurned, 1e-6);
  EXPECT_NEAR(*m.relative_yaw(d, e), 40 * M_PI / 180, 1e-9);
}

TEST(OverlapNetShipped, DISABLED_PrintGolden) {
  const OverlapNetMethod m = OverlapNetMethod::load(OverlapNetMethod::default_model_path());
  const PointCloud scan = test::kitti_scan("00", 0);
  const PointCloud turned = test::rotated_z(scan, -40);  // the sensor turned by +40 degrees
  const Descriptor d = m.describe(scan), e = m.describe(turned);
  std::printf("hash %s self %.9f turned %.9f yaw %.9f\n", hex16(fnv1a(read_file(OverlapNetMethod::default_model_path()))).c_str(),
              m.similarity(d, d), m.similarity(d, e), *m.relative_yaw(d, e) * 180 / M_PI);
}

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include "dsc/features.hpp"
#include "dsc/segmentation.hpp"
#include "segment_stages.hpp"

TEST(Features, CentroidAndCountsOnHandMadeSegment) {
  dsc::PointCloud cloud;
  // The 8 corners of a box in segment (sector 0, ring 3): range 9..12 m, azimuth 0..6 deg.
  for (float x : {10.f, 11.f})
    for (float y : {0.1f, 0.3f})
      for (float z : {1.f, 3.f}) cloud.points.push_back({x, y, z, 0.f});
  dsc::FeatureConfig cfg;
  cfg.min_points = 8;
  auto f = dsc::compute_segment_features(cloud, cfg);
  ASSERT_EQ(f.num_segments(), 1200);
  const int s = 0 * 20 + 3;
  EXPECT_EQ(f.counts[s], 8u);
  EXPECT_EQ(f.mask[s], 1);
  EXPECT_EQ(f.num_valid(), 1);
  EXPECT_FLOAT_EQ(f.centroids[3 * s + 0], 10.5f);
  EXPECT_FLOAT_EQ(f.centroids[3 * s + 1], 0.2f);
  EXPECT_FLOAT_EQ(f.centroids[3 * s + 2], 2.0f);
  EXPECT_EQ(f.max_z[s], 3.f);  // the highest corner
  EXPECT_EQ(f.max_z[s + 1], 0.f);  // an empty segment
  // Independent axes: variances 0.25 (x), 0.01 (y), 1.0 (z), population covariance.
  EXPECT_NEAR(f.eigenvalues[3 * s + 0], 1.0f, 1e-6);
  EXPECT_NEAR(f.eigenvalues[3 * s + 1], 0.25f, 1e-6);
  EXPECT_NEAR(f.eigenvalues[3 * s + 2], 0.01f, 1e-6);
  cfg.min_points = 9;
  f = dsc::compute_segment_features(cloud, cfg);
  EXPECT_EQ(f.mask[s], 0);  // too few points: masked out, eigenvalues zero
  EXPECT_EQ(f.eigenvalues[3 * s], 0.f);
  EXPECT_EQ(f.max_z[s], 3.f);  // still measured, like the centroid
}

TEST(Features, MaxZIsTheHighestPointEvenBelowTheSensor) {
  dsc::PointCloud cloud;
  // All below z = 0 (the sensor), so a maximum started at 0 would be wrong.
  for (float z : {-1.75f, -0.5f, -1.25f, -2.f}) cloud.points.push_back({20.5f, 0.5f, z, 0.f});
  cloud.points.push_back({20.5f, 0.5f, std::nanf(""), 0.f});  // dropped, not a maximum
  const auto f = dsc::compute_segment_features(cloud);
  const int s = 0 * 20 + 6;  // azimuth ~1.4 deg, range ~20.5 m: ring 6 of 3 m rings
  EXPECT_EQ(f.counts[s], 4u);
  EXPECT_EQ(f.max_z[s], -0.5f);
  ASSERT_EQ(f.max_z.size(), 1200u);
}

TEST(Features, EigenvaluesOfAKnownCovariance) {
  // Sample a Gaussian with covariance R diag(4, 1, 0.25) R^T far from the origin; the sorted
  // eigenvalues of the segment's covariance must approach (4, 1, 0.25).
  std::mt19937 rng(7);
  std::normal_distribution<double> n01(0.0, 1.0);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Vector3d sd(2.0, 1.0, 0.5), centre(30.0, 30.0, 0.0);  // ~42 m, 45 deg
  dsc::PointCloud cloud;
  dsc::FeatureConfig cfg;
  cfg.segmentation.num_sectors = 1;
  cfg.segmentation.num_rings = 1;
  cfg.segmentation.max_range = 1000.0;
  Eigen::Matrix3d emp = Eigen::Matrix3d::Zero();
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 20000; ++i) {
    Eigen::Vector3d p = centre + R * Eigen::Vector3d(sd(0) * n01(rng), sd(1) * n01(rng), sd(2) * n01(rng));
    cloud.points.push_back({static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()), 0.f});
    pts.emplace_back(cloud.points.back().x, cloud.points.back().y, cloud.points.back().z);
    mean += pts.back();
  }
  mean /= static_cast<double>(pts.size());
  for (auto& p : pts) emp += (p - mean) * (p - mean).transpose();
  emp /= static_cast<double>(pts.size());
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> ref(emp);
  auto f = dsc::compute_segment_features(cloud, cfg);
  ASSERT_EQ(f.mask[0], 1);
  // Exactly the eigenvalues of the sample covariance (float precision) ...
  EXPECT_NEAR(f.eigenvalues[0], ref.eigenvalues()(2), 1e-4);
  EXPECT_NEAR(f.eigenvalues[1], ref.eigenvalues()(1), 1e-4);
  EXPECT_NEAR(f.eigenvalues[2], ref.eigenvalues()(0), 1e-4);
  // ... and close to the true ones.
  EXPECT_NEAR(f.eigenvalues[0], 4.0, 0.15);
  EXPECT_NEAR(f.eigenvalues[1], 1.0, 0.05);
  EXPECT_NEAR(f.eigenvalues[2], 0.25, 0.02);
  EXPECT_NEAR(f.centroids[0], mean.x(), 1e-4);
}

TEST(Features, PointsBeyondRangeAndNaNAreIgnored) {
  dsc::PointCloud cloud;
  cloud.points = {{100.f, 0.f, 0.f, 0.f}, {std::nanf(""), 0.f, 0.f, 0.f}, {1.f, 0.1f, 0.f, 0.f}};
  auto f = dsc::compute_segment_features(cloud);
  unsigned total = 0;
  for (auto c : f.counts) total += c;
  EXPECT_EQ(total, 1u);
  EXPECT_EQ(f.num_valid(), 0);
}

// The two stages the per-stage benchmark times (binning, then moments and eigenvalues) give the
// one-pass features bit for bit.
TEST(Features, StagesEqualTheOnePass) {
  dsc::PointCloud cloud;
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-70.f, 70.f), h(-3.f, 5.f);
  for (int i = 0; i < 50000; ++i) cloud.points.push_back({u(rng), u(rng), h(rng), 0.f});
  cloud.points.push_back({1.f, 2.f, std::numeric_limits<float>::quiet_NaN(), 0.f});
  const dsc::FeatureConfig config;
  const auto one_pass = dsc::compute_segment_features(cloud, config);
  std::vector<std::int32_t> codes(cloud.size());
  dsc::detail::segment_codes(cloud.points.data(), cloud.size(), config.segmentation, codes.data());
  EXPECT_EQ(codes, dsc::segment_indices(cloud, config.segmentation));
  const auto staged = dsc::detail::features_from_codes(cloud.points.data(), cloud.size(), codes.data(), config);
  EXPECT_EQ(staged.centroids, one_pass.centroids);
  EXPECT_EQ(staged.eigenvalues, one_pass.eigenvalues);
  EXPECT_EQ(staged.max_z, one_pass.max_z);
  EXPECT_EQ(staged.counts, one_pass.counts);
  EXPECT_EQ(staged.mask, one_pass.mask);
}

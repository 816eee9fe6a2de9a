#pragma once
// A fake FrameSource and fake Methods for the harness tests: frame i is one point at the ground
// position of pose i (camera x -> sensor x, camera z -> sensor y), so "describing" it recovers the
// position and the similarity is minus the distance.
#include <atomic>
#include <cmath>
#include <vector>

#include "dsc/frame_source.hpp"
#include "dsc/method.hpp"

namespace dsc::test {

class FakeSource : public FrameSource {
 public:
  FakeSource(std::vector<std::pair<double, double>> xz, std::vector<double> times, std::string name = "fake")
      : name_(std::move(name)) {
    for (auto [x, z] : xz) {
      Eigen::Matrix4d P = Eigen::Matrix4d::Identity();
      P(0, 3) = x;
      P(2, 3) = z;
      traj_.camera_poses.push_back(P);
    }
    traj_.times = std::move(times);
  }
  // n frames, 1 s apart, at x = i (a straight line) unless given.
  explicit FakeSource(std::size_t n) : name_("fake") {
    for (std::size_t i = 0; i < n; ++i) {
      Eigen::Matrix4d P = Eigen::Matrix4d::Identity();
      P(0, 3) = static_cast<double>(i);
      traj_.camera_poses.push_back(P);
      traj_.times.push_back(static_cast<double>(i));
    }
  }
  std::string name() const override { return name_; }
  std::size_t size() const override { return traj_.size(); }
  PointCloud frame(std::size_t i) const override {
    ++loads;
    const auto p = traj_.ground_xz(i);
    PointCloud c;
    c.points.push_back({static_cast<float>(p.x()), static_cast<float>(p.y()), 0.f, 0.f});
    return c;
  }
  const Trajectory& trajectory() const override { return traj_; }
  mutable std::atomic<int> loads{0};

 private:
  std::string name_;
  Trajectory traj_;
};

// Descriptor: the first point's (x, y); similarity = -|a - b|. key_is_final as given; with a
// non-final key the key is deliberately coarse (x only) so re-ranking matters.
class FakeMethod : public Method {
 public:
  explicit FakeMethod(bool key_is_final = true, std::string name = "fake") : final_(key_is_final), name_(std::move(name)) {}
  std::string name() const override { return name_; }
  Descriptor describe(const PointCloud& c) const override {
    ++calls;
    Descriptor d;
    d.rows = 1;
    d.cols = 2;
    d.values = {c.points.at(0).x, c.points.at(0).y};
    d.key = final_ ? d.values : std::vector<float>{c.points.at(0).x};
    d.aux = {1.f};
    return d;
  }
  double similarity(const Descriptor& a, const Descriptor& b) const override {
    return -std::hypot(a.values[0] - b.values[0], a.values[1] - b.values[1]);
  }
  RetrievalTraits retrieval() const override { return {final_, final_ ? 1 : 5}; }
  mutable std::atomic<int> calls{0};

 private:
  bool final_;
  std::string name_;
};

}  // namespace dsc::test

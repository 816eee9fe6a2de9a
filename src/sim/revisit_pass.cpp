#include "dsc/sim/revisit_pass.hpp"

#include <cmath>
#include <sstream>

#include <Eigen/Geometry>

#include "dsc/error.hpp"
#include "hash.hpp"

namespace dsc::sim {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kComponents = 3;

// amplitude * sum_k a_k sin(2 pi s / lambda_k + phi_k) / sum_k a_k: smooth, |value| <= amplitude.
class SmoothNoise {
 public:
  SmoothNoise(double amplitude, double lambda_min, double lambda_max, std::uint64_t seed, std::uint64_t stream)
      : amplitude_(amplitude) {
    double sum = 0;
    for (int k = 0; k < kComponents; ++k) {
      const auto K = static_cast<std::uint64_t>(k);
      weight_[k] = 0.5 + 0.5 * detail::u01(seed, stream, K, 1);
      lambda_[k] = lambda_min + (lambda_max - lambda_min) * detail::u01(seed, stream, K, 2);
      phase_[k] = 2 * kPi * detail::u01(seed, stream, K, 3);
      sum += weight_[k];
    }
    for (double& w : weight_) w /= sum;
  }
  double operator()(double s) const {
    double v = 0;
    for (int k = 0; k < kComponents; ++k) v += weight_[k] * std::sin(2 * kPi * s / lambda_[k] + phase_[k]);
    return amplitude_ * v;
  }

 private:
  double amplitude_;
  double weight_[kComponents], lambda_[kComponents], phase_[kComponents];
};

double yaw_of(const Eigen::Matrix4d& L) { return std::atan2(L(1, 0), L(0, 0)); }

}  // namespace

void RevisitPassConfig::validate() const {
  auto need = [](bool ok, const char* what) {
    if (!ok) throw Error(std::string("revisit pass: ") + what);
  };
  need(lateral_amplitude_m >= 0, "lateral amplitude must be >= 0");
  need(lateral_wavelength_min_m > 0 && lateral_wavelength_max_m >= lateral_wavelength_min_m,
       "lateral wavelengths need 0 < min <= max");
  need(yaw_jitter_deg >= 0, "yaw jitter must be >= 0");
  need(yaw_wavelength_min_m > 0 && yaw_wavelength_max_m >= yaw_wavelength_min_m, "yaw wavelengths need 0 < min <= max");
  need(reverse_fraction >= 0 && reverse_fraction <= 1, "reverse fraction must lie in [0, 1]");
  need(reverse_stretch_m > 0, "reverse stretch must be > 0");
}

std::string RevisitPassConfig::describe() const {
  std::ostringstream os;
  os.precision(17);
  os << "lat=" << lateral_amplitude_m << "/" << lateral_wavelength_min_m << "-" << lateral_wavelength_max_m
     << ";yaw=" << yaw_jitter_deg << "/" << yaw_wavelength_min_m << "-" << yaw_wavelength_max_m
     << ";dt=" << time_offset_s << ";rev=" << reverse_fraction << "/" << reverse_stretch_m << ";v1";
  return os.str();
}

RevisitPassConfig RevisitPassConfig::twin(double time_offset_s) {
  RevisitPassConfig c;
  c.lateral_amplitude_m = 0.0;
  c.yaw_jitter_deg = 0.0;
  c.reverse_fraction = 0.0;
  c.time_offset_s = time_offset_s;
  return c;
}

RevisitPerturbation revisit_perturbation(const Trajectory& trajectory, const RevisitPassConfig& config,
                                         std::uint64_t seed) {
  config.validate();
  const std::size_t n = trajectory.size();
  RevisitPerturbation p;
  p.arc.resize(n);
  p.lateral.resize(n);
  p.yaw.resize(n);
  p.reversed.resize(n);
  const SmoothNoise lateral(config.lateral_amplitude_m, config.lateral_wavelength_min_m,
                            config.lateral_wavelength_max_m, seed, 0x1A7E);
  const SmoothNoise yaw(config.yaw_jitter_deg * kPi / 180.0, config.yaw_wavelength_min_m,
                        config.yaw_wavelength_max_m, seed, 0x7A3);
  // Reversal stretches along the arc: [start_k, start_k + length_k), reversed with probability f.
  std::uint64_t stretch = 0;
  double stretch_end = config.reverse_stretch_m * (0.5 + detail::u01(seed, 0x5E7, stretch, 1));
  bool stretch_reversed = detail::u01(seed, 0x5E7, stretch, 2) < config.reverse_fraction;
  Eigen::Vector2d prev = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d xy = trajectory.lidar_pose(i).topRightCorner<2, 1>();
    p.arc[i] = i == 0 ? 0.0 : p.arc[i - 1] + (xy - prev).norm();
    prev = xy;
    while (p.arc[i] >= stretch_end) {
      ++stretch;
      stretch_end += config.reverse_stretch_m * (0.5 + detail::u01(seed, 0x5E7, stretch, 1));
      stretch_reversed = detail::u01(seed, 0x5E7, stretch, 2) < config.reverse_fraction;
    }
    p.lateral[i] = lateral(p.arc[i]);
    p.reversed[i] = stretch_reversed ? 1 : 0;
    p.yaw[i] = yaw(p.arc[i]) + (stretch_reversed ? kPi : 0.0);
  }
  return p;
}

Trajectory revisit_pass(const Trajectory& trajectory, const RevisitPassConfig& config, std::uint64_t seed) {
  if (!trajectory.has_times()) throw Error("revisit pass: the trajectory needs one time per pose");
  const RevisitPerturbation p = revisit_perturbation(trajectory, config, seed);
  Trajectory out;
  out.Tr = trajectory.Tr;
  const Eigen::Matrix4d Tr_inv = trajectory.Tr.inverse();
  for (std::size_t i = 0; i < trajectory.size(); ++i) {
    Eigen::Matrix4d L = trajectory.lidar_pose(i);
    const double heading = yaw_of(L);
    const Eigen::Vector2d left(-std::sin(heading), std::cos(heading));
    Eigen::Matrix4d R = Eigen::Matrix4d::Identity();
    R.topLeftCorner<3, 3>() = Eigen::AngleAxisd(p.yaw[i], Eigen::Vector3d::UnitZ()).toRotationMatrix();
    L.topLeftCorner<3, 3>() = R.topLeftCorner<3, 3>() * L.topLeftCorner<3, 3>();
    L.topRightCorner<2, 1>() += p.lateral[i] * left;
    out.camera_poses.push_back(trajectory.Tr * L * Tr_inv);
    out.times.push_back(trajectory.times[i] + config.time_offset_s);
  }
  return out;
}

}  // namespace dsc::sim

// Contact, friction, reference and operator laws of the HIL plant (plant_models.hpp).
#include "teleassist/hil_mocks/plant_models.hpp"

#include <algorithm>
#include <numbers>
#include <stdexcept>

namespace teleassist::hil_mocks {

double wall_force(double penetration_m, double penetration_rate_m_per_s, double stiffness_n_per_m,
                  double damping_ns_per_m) noexcept {
  if (!(penetration_m > 0.0)) return 0.0;
  return std::max(0.0,
                  stiffness_n_per_m * penetration_m + damping_ns_per_m * penetration_rate_m_per_s);
}

double clearance_wall_force(double offset_m, double rate_m_per_s, double clearance_m,
                            double stiffness_n_per_m, double damping_ns_per_m) noexcept {
  if (offset_m > clearance_m) {
    return -wall_force(offset_m - clearance_m, rate_m_per_s, stiffness_n_per_m, damping_ns_per_m);
  }
  if (offset_m < -clearance_m) {
    return wall_force(-offset_m - clearance_m, -rate_m_per_s, stiffness_n_per_m, damping_ns_per_m);
  }
  return 0.0;
}

void MinimumJerk::evaluate(double t_s, Eigen::Vector3d& position,
                           Eigen::Vector3d& velocity) const noexcept {
  if (!(duration_s > 0.0) || t_s >= start_s + duration_s) {
    position = to;
    velocity.setZero();
    return;
  }
  if (t_s <= start_s) {
    position = from;
    velocity.setZero();
    return;
  }
  const double s = (t_s - start_s) / duration_s;
  const double s2 = s * s;
  const double s3 = s2 * s;
  const double shape = s3 * (10.0 - 15.0 * s + 6.0 * s2);
  const double rate = 30.0 * s2 * (1.0 - 2.0 * s + s2) / duration_s;
  position = from + (to - from) * shape;
  velocity = (to - from) * rate;
}

TremorFilter::TremorFilter(double centre_hz, double sigma, double period_s, std::uint64_t seed)
    : rng_(seed) {
  // RBJ band-pass, constant 0 dB peak gain.
  const double w0 = 2.0 * std::numbers::pi * centre_hz * period_s;
  const double q = std::max(0.5, centre_hz / 4.0);
  const double alpha = std::sin(w0) / (2.0 * q);
  const double a0 = 1.0 + alpha;
  b0_ = alpha / a0;
  b2_ = -alpha / a0;
  a1_ = -2.0 * std::cos(w0) / a0;
  a2_ = (1.0 - alpha) / a0;
  // Calibrate the output σ on a separate stream (so the trial's stream is untouched): 20 s of
  // unit white noise after a settling second.
  if (sigma > 0.0) {
    TremorFilter probe(*this);
    probe.rng_.seed(seed ^ 0x9e3779b97f4a7c15ULL);
    probe.gain_ = 1.0;
    const auto settle = static_cast<int>(1.0 / period_s);
    const auto samples = static_cast<int>(20.0 / period_s);
    for (int i = 0; i < settle; ++i) (void)probe.raw();
    double sum2 = 0.0;
    for (int i = 0; i < samples; ++i) {
      const double y = probe.raw();
      sum2 += y * y;
    }
    const double rms = std::sqrt(sum2 / samples);
    gain_ = rms > 0.0 ? sigma / rms : 0.0;
  }
}

double TremorFilter::raw() noexcept {
  const double x = normal_(rng_);
  const double y = b0_ * x + b2_ * x2_ - a1_ * y1_ - a2_ * y2_;
  x2_ = x1_;
  x1_ = x;
  y2_ = y1_;
  y1_ = y;
  return y;
}

double TremorFilter::step() noexcept {
  return gain_ * raw();
}

namespace {
std::uint64_t mix(std::uint64_t seed, std::uint64_t stream) noexcept {
  // SplitMix64 of seed + stream: independent, reproducible streams from one trial seed.
  std::uint64_t z = seed + 0x9e3779b97f4a7c15ULL * (stream + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}
double checked_period(double period_s) {
  if (!(period_s > 0.0)) throw std::invalid_argument("OperatorModel: period must be > 0");
  return period_s;
}
}  // namespace

OperatorModel::OperatorModel(const config::OperatorProfile& profile, double period_s,
                             std::uint64_t seed)
    : profile_(profile),
      period_s_(checked_period(period_s)),
      delay_(static_cast<std::size_t>(std::lround(profile.reaction_delay_s / period_s))),
      position_line_(delay_ + 1, Eigen::Vector3d::Zero()),
      velocity_line_(delay_ + 1, Eigen::Vector3d::Zero()),
      tremor_{TremorFilter(profile.tremor_hz, profile.tremor_n, period_s, mix(seed, 1)),
              TremorFilter(profile.tremor_hz, profile.tremor_n, period_s, mix(seed, 2)),
              TremorFilter(profile.tremor_hz, profile.tremor_n, period_s, mix(seed, 3))},
      rng_(mix(seed, 4)) {
  // Exact discretisation of the OU process: a = e^{−h/T}, b = σ√(1 − a²).
  drift_a_ = std::exp(-period_s_ / profile_.drift_time_constant_s);
  drift_b_ = profile_.drift_n * std::sqrt(1.0 - drift_a_ * drift_a_);
}

void OperatorModel::reset(const Eigen::Vector3d& master_position,
                          const Eigen::Vector3d& master_velocity) noexcept {
  for (auto& p : position_line_) p = master_position;
  for (auto& v : velocity_line_) v = master_velocity;
  head_ = 0;
  persistence_.setZero();
}

Eigen::Vector3d OperatorModel::step(const Eigen::Vector3d& reference,
                                    const Eigen::Vector3d& reference_velocity,
                                    const Eigen::Vector3d& master_position,
                                    const Eigen::Vector3d& master_velocity,
                                    const Eigen::Vector3d& feedforward) noexcept {
  // The ring holds the last delay_ + 1 samples; the oldest is x_m(t − τ).
  position_line_[head_] = master_position;
  velocity_line_[head_] = master_velocity;
  head_ = (head_ + 1) % position_line_.size();
  const Eigen::Vector3d& delayed_position = position_line_[head_];
  const Eigen::Vector3d& delayed_velocity = velocity_line_[head_];

  // The reflex (and voluntary) share of the impedance acts on the hand as it was τ ago, the
  // intrinsic (muscle) share on the hand as it is (docs/simulation.md).
  error_ = reference - delayed_position;
  const Eigen::Vector3d current_error = reference - master_position;
  const double intrinsic = profile_.intrinsic_share;
  const Eigen::Vector3d spring_error = (1.0 - intrinsic) * error_ + intrinsic * current_error;
  const Eigen::Vector3d damper_error =
      reference_velocity - ((1.0 - intrinsic) * delayed_velocity + intrinsic * master_velocity);
  const double factor =
      std::min(1.0 + profile_.stiffening_per_m * error_.norm(), profile_.max_stiffness_factor);
  stiffness_ = profile_.stiffness_n_per_m * factor;
  if (profile_.persistence_time_s > 0.0) {
    persistence_ += (period_s_ / profile_.persistence_time_s) * stiffness_ * error_;
    for (int k = 0; k < 3; ++k) {
      // Conditional integration: never against the error, at most ratio × the spring force.
      const double bound = profile_.persistence_ratio * stiffness_ * std::abs(error_[k]);
      if (persistence_[k] * error_[k] < 0.0) persistence_[k] = 0.0;
      persistence_[k] = std::clamp(persistence_[k], -bound, bound);
    }
    const double limit = 0.5 * profile_.max_force_n;
    const double p = persistence_.norm();
    if (p > limit) persistence_ *= limit / p;
  }
  Eigen::Vector3d force =
      stiffness_ * spring_error + profile_.damping_ns_per_m * damper_error + persistence_;
  for (int k = 0; k < 3; ++k) {
    drift_[k] = drift_a_ * drift_[k] + drift_b_ * normal_(rng_);
    noise_[k] = tremor_[static_cast<std::size_t>(k)].step() + drift_[k] +
                profile_.force_noise_n * normal_(rng_);
  }
  force += feedforward + noise_;
  const double n = force.norm();
  if (n > profile_.max_force_n) force *= profile_.max_force_n / n;
  return force;
}

}  // namespace teleassist::hil_mocks

#pragma once
// The building blocks of the HIL plant (plant.hpp, docs/hil.md): contact and friction laws, the
// minimum-jerk reference and the operator's impedance model. Each is a small RT-safe value type
// (noexcept, no allocation after construction) so that the tests can check the physics one law
// at a time.

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <random>
#include <vector>

#include "teleassist/config/simulation.hpp"

namespace teleassist::hil_mocks {

// A one-sided spring-damper wall: the force (≥ 0, pushing out) for a penetration δ (m) growing at
// δ̇ (m/s). No contact (δ ≤ 0) is no force, and the damper never makes a wall pull (Hunt-Crossley
// style clamp), so leaving a contact quickly does not glue the body to it.
[[nodiscard]] double wall_force(double penetration_m, double penetration_rate_m_per_s,
                                double stiffness_n_per_m, double damping_ns_per_m) noexcept;

// Two walls at ±clearance around a centre line: the restoring force on a body at `offset_m`
// from the centre line moving at `rate_m_per_s` (negative for a positive offset beyond the
// clearance); zero inside the play.
[[nodiscard]] double clearance_wall_force(double offset_m, double rate_m_per_s, double clearance_m,
                                          double stiffness_n_per_m,
                                          double damping_ns_per_m) noexcept;

// Coulomb + viscous friction with stiction for a position-controlled body (N = 1 for a slot axis,
// 2 for a surface). A kinematically driven body has no "applied force" to compare with μs·N, so
// sticking is a stiff presliding spring anchored where the body stuck (an elasto-plastic /
// reset-integrator model):
//   stuck:   F = −k_s (x − x_a) − d_s ẋ;  slips when |k_s (x − x_a)| > μs·N          (static, f_st)
//   sliding: F = −μk·N ẋ/|ẋ| − c_v ẋ;     sticks when |ẋ| < v_stick, anchored so F is continuous
// (f_k and f_v of OIR §3). `scale` multiplies μs and μk (connector zone). N = 0 is no force and
// re-anchors (a body touching down sticks first).
template <std::size_t N>
class StickSlipFriction {
 public:
  using Vector = std::array<double, N>;

  explicit StickSlipFriction(const config::FrictionParameters& parameters = {}) noexcept
      : p_(parameters) {}

  void reset(const Vector& position) noexcept {
    anchor_ = position;
    stuck_ = true;
  }

  // The friction force on the body at `position` moving at `velocity` pressed with `normal_n`.
  Vector update(const Vector& position, const Vector& velocity, double normal_n,
                double scale = 1.0) noexcept {
    Vector force{};
    if (!(normal_n > 0.0)) {
      reset(position);
      return force;
    }
    const double static_limit = p_.static_coefficient * scale * normal_n;
    const double kinetic = p_.kinetic_coefficient * scale * normal_n;
    if (stuck_) {
      Vector spring{};
      for (std::size_t i = 0; i < N; ++i) {
        spring[i] = -p_.stick_stiffness_n_per_m * (position[i] - anchor_[i]);
      }
      if (norm(spring) <= static_limit) {
        for (std::size_t i = 0; i < N; ++i) {
          force[i] = spring[i] - p_.stick_damping_ns_per_m * velocity[i];
        }
        // The damper alone may not exceed the static limit either.
        clamp_norm(force, static_limit);
        return force;
      }
      stuck_ = false;  // break-away: the static limit was exceeded
      ++break_aways_;
    }
    const double speed = norm(velocity);
    if (speed < p_.stick_velocity_m_per_s) {
      // Stick again with the force continuous: the spring starts at the kinetic force opposite
      // to the last sliding direction (or the current velocity if there is one).
      Vector dir = speed > 0.0 ? unit(velocity, speed) : last_direction_;
      for (std::size_t i = 0; i < N; ++i) {
        anchor_[i] = position[i] - kinetic * dir[i] / p_.stick_stiffness_n_per_m;
        force[i] = -kinetic * dir[i];
      }
      stuck_ = true;
      return force;
    }
    last_direction_ = unit(velocity, speed);
    for (std::size_t i = 0; i < N; ++i) {
      force[i] = -kinetic * last_direction_[i] - p_.viscous_ns_per_m * velocity[i];
    }
    return force;
  }

  [[nodiscard]] bool stuck() const noexcept { return stuck_; }
  [[nodiscard]] const Vector& anchor() const noexcept { return anchor_; }
  [[nodiscard]] std::uint64_t break_aways() const noexcept { return break_aways_; }
  [[nodiscard]] const config::FrictionParameters& parameters() const noexcept { return p_; }

 private:
  static double norm(const Vector& v) noexcept {
    double s = 0.0;
    for (double x : v) s += x * x;
    return std::sqrt(s);
  }
  static Vector unit(const Vector& v, double n) noexcept {
    Vector u{};
    for (std::size_t i = 0; i < N; ++i) u[i] = v[i] / n;
    return u;
  }
  static void clamp_norm(Vector& v, double limit) noexcept {
    const double n = norm(v);
    if (n > limit && n > 0.0) {
      for (double& x : v) x *= limit / n;
    }
  }

  config::FrictionParameters p_;
  Vector anchor_{};
  Vector last_direction_{};
  bool stuck_ = true;
  std::uint64_t break_aways_ = 0;
};

// A minimum-jerk move (Flash & Hogan): x(s) = x0 + (x1 − x0)(10s³ − 15s⁴ + 6s⁵), s = (t−t0)/T,
// held at x0 before t0 and at x1 after t0 + T.
struct MinimumJerk {
  Eigen::Vector3d from = Eigen::Vector3d::Zero();
  Eigen::Vector3d to = Eigen::Vector3d::Zero();
  double start_s = 0.0;
  double duration_s = 1.0;

  void evaluate(double t_s, Eigen::Vector3d& position, Eigen::Vector3d& velocity) const noexcept;
};

// Band-limited tremor: white noise through a 2nd-order band-pass (RBJ biquad, centre f0,
// Q = f0 / 4 Hz, i.e. a ~4 Hz wide band around the physiological 8–12 Hz), scaled at
// construction so that the output's standard deviation is `sigma`.
class TremorFilter {
 public:
  TremorFilter(double centre_hz, double sigma, double period_s, std::uint64_t seed);
  double step() noexcept;

 private:
  double b0_ = 0.0, b2_ = 0.0, a1_ = 0.0, a2_ = 0.0;
  double x1_ = 0.0, x2_ = 0.0, y1_ = 0.0, y2_ = 0.0;
  double gain_ = 0.0;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  double raw() noexcept;
};

// The operator's arm as an impedance around the reference [DESIGN §8]:
//   e   = x_ref − x_m(t − τ)                    (what the reflexes and the operator react to)
//   K_e = K · min(1 + stiffening·|e|, max_stiffness_factor)      (co-contraction as e grows)
//   f_p += h K_e e / T_p, |f_p| ≤ max force / 2,       (pushing harder while the error persists,
//         per axis 0 ≤ f_p·sign(e) ≤ ratio·K_e|e|       fading as the error closes)
//   ι   = intrinsic_share: the muscles' own visco-elasticity acts without delay, the rest after τ
//   f_h = K_e [(1−ι) e + ι (x_ref − x_m(t))] + D [ẋ_ref − (1−ι) ẋ_m(t − τ) − ι ẋ_m(t)]
//         + f_p + f_ff + tremor + drift + noise,                                |f_h| ≤ max force
// τ is a preallocated ring buffer of the master's position/velocity, one entry per period. The
// drift is an Ornstein-Uhlenbeck process (σ drift_n, time constant drift_time_constant_s); the
// noise is white (σ force_noise_n). All per axis, seeded.
class OperatorModel {
 public:
  // Non-RT. Throws std::invalid_argument on a non-positive period.
  OperatorModel(const config::OperatorProfile& profile, double period_s, std::uint64_t seed);

  // Fills the delay line with the current master state (no transient at the start). RT-safe.
  void reset(const Eigen::Vector3d& master_position,
             const Eigen::Vector3d& master_velocity) noexcept;
  // One period. Returns f_h on the master tool (base frame). RT-safe.
  Eigen::Vector3d step(const Eigen::Vector3d& reference, const Eigen::Vector3d& reference_velocity,
                       const Eigen::Vector3d& master_position,
                       const Eigen::Vector3d& master_velocity,
                       const Eigen::Vector3d& feedforward) noexcept;

  [[nodiscard]] const Eigen::Vector3d& error() const noexcept { return error_; }
  [[nodiscard]] double stiffness() const noexcept { return stiffness_; }  // K_e of the last step
  [[nodiscard]] const Eigen::Vector3d& noise() const noexcept { return noise_; }  // last sum
  [[nodiscard]] const Eigen::Vector3d& persistence() const noexcept { return persistence_; }
  [[nodiscard]] std::size_t delay_samples() const noexcept { return delay_; }
  [[nodiscard]] const config::OperatorProfile& profile() const noexcept { return profile_; }

 private:
  config::OperatorProfile profile_;
  double period_s_;
  std::size_t delay_ = 0;
  std::vector<Eigen::Vector3d> position_line_;
  std::vector<Eigen::Vector3d> velocity_line_;
  std::size_t head_ = 0;
  std::array<TremorFilter, 3> tremor_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  double drift_a_ = 0.0;
  double drift_b_ = 0.0;
  Eigen::Vector3d drift_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d persistence_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d error_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d noise_ = Eigen::Vector3d::Zero();
  double stiffness_ = 0.0;
};

}  // namespace teleassist::hil_mocks

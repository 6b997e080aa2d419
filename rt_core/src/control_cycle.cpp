#include "teleassist/rt_core/control_cycle.hpp"

#include <algorithm>
#include <cmath>
#include <span>
#include <stdexcept>
#include <string>

namespace teleassist::rt_core {
namespace {

// Command shaping (docs/control.md "Command shaping"): the recommended commanded speed is 30 % of
// the supervisor's velocity limit (an impact at it into a 500 Ns/m contact stays below the force
// limit: docs/control.md "Impact speed"; cf. ISO 10218-1 §5.6 reduced speed ≤ 250 mm/s), its
// growth at most 3 m/s² (3 mm/s per 1 ms cycle; a min-jerk reach of the task peaks near 0.5 m/s²).
constexpr double kRecommendedSpeedShare = 0.3;
constexpr double kRecommendedSpeedRate_m_per_s2 = 3.0;
// Contact: above 40 % of safety.max_environment_force_n the speed commanded into the contact
// falls, at 70 % it is zero (80 N and 140 N with the shipped 200 N; an operator's steady push is
// at most 80 N, a 500 Ns/m wall hit at 0.36 m/s gives 180 N).
constexpr double kContactSoftForceShare = 0.4;
constexpr double kContactFirmForceShare = 0.7;
// Break-away (docs/control.md "Break-away"): a contact force that falls by 15 % of
// max_environment_force_n (30 N: twice the carried drive's weight, far above the operator's
// tremor and noise) faster than a 50 ms low-pass follows released a push the operator still
// holds. Along the released force the command stays at 10 % of max_velocity_m_per_s (an impact
// at 0.1 m/s with the strongest operator's 80 N behind it peaks near 80 + 540·0.1 ≈ 134 N, below
// the firm contact force) for 0.2 s — longer than the long-latency reflex (50–100 ms) and a
// kinesthetic reaction (≈ 0.1–0.15 s) of every population operator — then rises over 0.2 s.
constexpr double kReleaseForceShare = 0.15;
constexpr double kReleaseTimeConstant_s = 0.05;
constexpr double kReleaseSpeedShare = 0.1;
constexpr double kReleaseHold_s = 0.2;
constexpr double kReleaseRamp_s = 0.2;

CommandShaping recommended_shaping(const config::SafetyParameters& safety) noexcept {
  CommandShaping s;
  s.max_speed_m_per_s = kRecommendedSpeedShare * safety.max_velocity_m_per_s;
  s.max_speed_rate_m_per_s2 = kRecommendedSpeedRate_m_per_s2;
  s.contact_soft_force_n = kContactSoftForceShare * safety.max_environment_force_n;
  s.contact_firm_force_n = kContactFirmForceShare * safety.max_environment_force_n;
  s.release_force_n = kReleaseForceShare * safety.max_environment_force_n;
  s.release_time_constant_s = kReleaseTimeConstant_s;
  s.release_speed_m_per_s = kReleaseSpeedShare * safety.max_velocity_m_per_s;
  s.release_hold_s = kReleaseHold_s;
  s.release_ramp_s = kReleaseRamp_s;
  return s;
}

using classifier::Task;

Vec3 to_array(const Eigen::Vector3d& v) noexcept {
  return {v.x(), v.y(), v.z()};
}

void copy_terms(const AssistanceTerms& t, CycleOutputs& out) noexcept {
  out.assistance_force_n = to_array(t.force_n);
  out.master_added_mass_kg = to_array(t.master_added_mass_kg);
  out.master_added_damping_ns_per_m = to_array(t.master_added_damping_ns_per_m);
  out.slave_added_mass_kg = to_array(t.slave_added_mass_kg);
  out.slave_added_damping_ns_per_m = to_array(t.slave_added_damping_ns_per_m);
  out.slave_velocity_scale = to_array(t.slave_velocity_scale);
}

// The quantisers of the cycle's feature extraction. Threshold source, in order: the explicit
// `thresholds` (a model file), recognition.features.thresholds, none (inactive: placeholder
// thresholds 1, 2, …, replaced by the first valid ThresholdUpdateInput).
classifier::FeatureExtractor make_extractor(const config::FeatureParameters& features,
                                            const FeatureThresholds& explicit_thresholds,
                                            bool& active) {
  const std::size_t d = features.signals.size();
  if (d == 0 || d > kMaxCycleSignals) {
    throw std::invalid_argument("control cycle: recognition.features.signals must have 1 to " +
                                std::to_string(kMaxCycleSignals) + " entries, got " +
                                std::to_string(d));
  }
  const auto per_signal = static_cast<std::size_t>(features.subranges - 1);
  const std::vector<std::vector<double>>& source = !explicit_thresholds.thresholds.empty()
                                                       ? explicit_thresholds.thresholds
                                                       : features.thresholds;
  const char* origin = !explicit_thresholds.thresholds.empty() ? "feature thresholds"
                                                               : "recognition.features.thresholds";
  active = !source.empty();
  if (active && source.size() != d) {
    throw std::invalid_argument(std::string("control cycle: ") + origin + " has " +
                                std::to_string(source.size()) + " signals, expected " +
                                std::to_string(d));
  }
  const std::vector<double>& hysteresis = !explicit_thresholds.hysteresis.empty()
                                              ? explicit_thresholds.hysteresis
                                              : features.hysteresis.values;
  if (!hysteresis.empty() && hysteresis.size() != d) {
    throw std::invalid_argument("control cycle: hysteresis has " +
                                std::to_string(hysteresis.size()) + " values, expected " +
                                std::to_string(d));
  }
  std::vector<classifier::SignalQuantizerConfig> quantizers(d);
  for (std::size_t i = 0; i < d; ++i) {
    if (active) {
      if (source[i].size() != per_signal) {
        throw std::invalid_argument(std::string("control cycle: ") + origin + "[" +
                                    std::to_string(i) + "] has " +
                                    std::to_string(source[i].size()) +
                                    " values, expected G - 1 = " + std::to_string(per_signal));
      }
      quantizers[i].thresholds = source[i];
    } else {
      for (std::size_t g = 0; g < per_signal; ++g) {
        quantizers[i].thresholds.push_back(static_cast<double>(g + 1));
      }
    }
    quantizers[i].hysteresis = hysteresis.empty() ? 0.0 : hysteresis[i];
  }
  return classifier::FeatureExtractor(features.subranges, quantizers);
}

}  // namespace

ControlCycle::Device::Device(const config::DeviceParameters& parameters,
                             const std::array<double, 3>& gravity_m_per_s2,
                             const config::RotationalAdmittanceParameters& rotation_parameters,
                             double period_s)
    : chain(parameters),
      ik(chain, parameters.ik),
      gravity(parameters.tool_load, gravity_m_per_s2),
      rotation(rotation_parameters, period_s),
      ik_task(chain.dof() >= 6 ? IkTask::pose : IkTask::position),
      workspace_reference(parameters.workspace_reference_m[0], parameters.workspace_reference_m[1],
                          parameters.workspace_reference_m[2]) {
  const int n = chain.dof();
  q = JointVector::Zero(n);
  for (int j = 0; j < n; ++j) {
    const auto i = static_cast<std::size_t>(j);
    q[j] = i < parameters.home.size() ? parameters.home[i]
                                      : 0.5 * (chain.joint(j).lower + chain.joint(j).upper);
  }
  qd = JointVector::Zero(n);
  target = q;
  seed = q;
  solution = q;
  jacobian.resize(6, n);
  if (!forward_kinematics(chain, q, data)) {
    throw std::invalid_argument("control cycle: forward kinematics failed at the home posture");
  }
  if (n == 1 && chain.joint(0).type == JointType::prismatic) {
    // A single prismatic joint moves along a fixed axis: forces and norms are taken along it.
    const Eigen::Vector3d a = data.axes[0].normalized();
    projection = a * a.transpose();
  }
  position = data.tool.translation();
  desired_position = position;
}

ControlCycle::ControlCycle(const config::Configuration& c, const FeatureThresholds& thresholds)
    : period_s_(c.scenario.sample_period_s()),
      idle_from_grasp_(c.recognition.classifier.idle_from_grasp),
      task_assistance_(c.control.assistance.task_assistance),
      forced_assistance_(c.control.assistance.forced),
      thresholds_per_signal_(c.recognition.features.subranges - 1),
      bus_count_(c.can.buses.size()),
      devices_{Device(c.devices.master, c.devices.gravity_m_per_s2, c.control.admittance.rotation,
                      c.scenario.sample_period_s()),
               Device(c.devices.slave, c.devices.gravity_m_per_s2, c.control.admittance.rotation,
                      c.scenario.sample_period_s())},
      admittance_(c.control.admittance, c.scenario.sample_period_s(),
                  recommended_shaping(c.safety)),
      passivity_(c.scenario.sample_period_s()),
      blender_(c.control.assistance, c.control.admittance, c.scenario.sample_period_s()),
      agreement_(c.agreement, c.scenario.sample_period_s()),
      correction_(c.agreement, c.scenario.sample_period_s()),
      extractor_(make_extractor(c.recognition.features, thresholds, features_active_)),
      supervisor_(c.safety, c.scenario.sample_period_s()) {
  if (bus_count_ > kMaxCycleBuses) {
    throw std::invalid_argument("control cycle: can.buses has " + std::to_string(bus_count_) +
                                " buses, at most " + std::to_string(kMaxCycleBuses) +
                                " are supported");
  }
  signal_count_ = static_cast<int>(c.recognition.features.signals.size());
  for (std::size_t i = 0; i < c.recognition.features.signals.size(); ++i) {
    signals_[i] = c.recognition.features.signals[i];
    requested_hysteresis_[i] = extractor_.quantizer(static_cast<int>(i)).hysteresis();
  }
  if (features_active_) bound_hysteresis();  // the placeholder thresholds bound nothing
  if (devices_[kMasterDevice].chain.dof() + devices_[kSlaveDevice].chain.dof() >
      static_cast<int>(kMaxSafetyDrives)) {
    throw std::invalid_argument("control cycle: more joints than the supervisor's " +
                                std::to_string(kMaxSafetyDrives) + " drives");
  }
  admittance_.reset(devices_[kMasterDevice].position, devices_[kSlaveDevice].position);
  blender_.reset(AssistanceLaw::none);
}

bool ControlCycle::reset(const CycleInputs& in) noexcept {
  for (std::size_t d = 0; d < kCycleDevices; ++d) {
    for (int j = 0; j < devices_[d].chain.dof(); ++j) {
      if (!std::isfinite(in.devices[d].drives[static_cast<std::size_t>(j)].position)) {
        return false;
      }
    }
  }
  for (std::size_t d = 0; d < kCycleDevices; ++d) {
    Device& dev = devices_[d];
    for (int j = 0; j < dev.chain.dof(); ++j) {
      const DriveInput& drive = in.devices[d].drives[static_cast<std::size_t>(j)];
      dev.q[j] = drive.position;
      dev.qd[j] = std::isfinite(drive.velocity) ? drive.velocity : 0.0;
    }
  }
  measure(in);
  align(in);
  extractor_.reset();
  initialised_ = true;
  return true;
}

int ControlCycle::capture_sensor_bias(const CycleInputs& in) noexcept {
  int captured = 0;
  for (std::size_t d = 0; d < kCycleDevices; ++d) {
    Device& dev = devices_[d];
    const DeviceInput& input = in.devices[d];
    if (!input.wrench_fresh) continue;
    const Wrench raw = Eigen::Map<const Wrench>(input.wrench.data());
    if (dev.gravity.set_bias_from_unloaded(raw, dev.data.sensor.linear())) {
      dev.wrench_base.setZero();  // the captured reading is the zero
      ++captured;
    }
  }
  return captured;
}

void ControlCycle::measure(const CycleInputs& in) noexcept {
  for (std::size_t d = 0; d < kCycleDevices; ++d) {
    Device& dev = devices_[d];
    const DeviceInput& input = in.devices[d];
    for (int j = 0; j < dev.chain.dof(); ++j) {
      const auto i = static_cast<std::size_t>(j);
      const DriveInput& drive = input.drives[i];
      if (drive.fresh) {
        dev.q[j] = drive.position;
        dev.qd[j] = drive.velocity;
        dev.cycles_since_tpdo[i] = 0;
      } else if (dev.cycles_since_tpdo[i] < UINT32_MAX) {
        ++dev.cycles_since_tpdo[i];
      }
    }
    // FK at the measured joints; a non-finite q keeps the last frames (the supervisor stops on
    // the non-finite value itself).
    if (forward_kinematics(dev.chain, dev.q, dev.data)) {
      dev.position = dev.data.tool.translation();
      geometric_jacobian(dev.chain, dev.data, dev.jacobian);
      const Eigen::Vector3d v = dev.jacobian.topRows<3>() * dev.qd;
      if (v.allFinite()) dev.velocity = dev.projection * v;
    }
    if (input.wrench_fresh) {
      const Wrench raw = Eigen::Map<const Wrench>(input.wrench.data());
      const Wrench compensated = dev.gravity.compensate(raw, dev.data.sensor.linear());
      const Wrench base = wrench_in_base(compensated, dev.data.sensor, dev.data.tool.translation());
      if (base.allFinite()) dev.wrench_base = base;
    }
  }
  const Device& master = devices_[kMasterDevice];
  const Device& slave = devices_[kSlaveDevice];
  // f_h: what the operator applies to the master's tool (the compensated reading, base axes).
  human_force_ = master.projection * master.wrench_base.head<3>();
  // f_e: what the slave applies to the environment, i.e. minus the environment's force on the
  // slave's tool (AGR: f_h + f_a − f_e, so pushing into a wall is resisted).
  environment_force_ = -(slave.projection * slave.wrench_base.head<3>());
  // τ_h − τ_e for the held orientations, with the same force-force exchange; zero for a device
  // that cannot rotate.
  const bool rotate = master.ik_task == IkTask::pose && slave.ik_task == IkTask::pose;
  torque_ = rotate ? Eigen::Vector3d(master.wrench_base.tail<3>() + slave.wrench_base.tail<3>())
                   : Eigen::Vector3d::Zero();
}

void ControlCycle::align(const CycleInputs& in) noexcept {
  (void)in;
  for (Device& dev : devices_) {
    dev.desired_position = dev.position;
    dev.desired_velocity.setZero();
    const Eigen::Quaterniond orientation(dev.data.tool.linear());
    dev.rotation.reset(orientation, orientation);
    dev.seed = dev.q;
    dev.solution = dev.q;
    dev.target = dev.q;
  }
  admittance_.reset(devices_[kMasterDevice].position, devices_[kSlaveDevice].position);
  blender_.reset(AssistanceLaw::none);
  agreement_.reset();
  correction_.reset();
  targets_valid_ = true;
}

void ControlCycle::apply_thresholds(const ThresholdUpdateInput& update,
                                    CycleOutputs& out) noexcept {
  if (!update.pending) return;
  // signals = thresholds = 0: the update carries only agreement thresholds.
  const bool has_features = update.signals != 0 || update.thresholds != 0;
  bool valid = update.agreement.valid() &&
               (!has_features ||
                (update.signals == signal_count_ && update.thresholds == thresholds_per_signal_));
  for (int s = 0; valid && has_features && s < signal_count_; ++s) {
    const auto i = static_cast<std::size_t>(s);
    valid = classifier::SignalQuantizer::valid_thresholds(std::span<const double>(
                update.values[i].data(), static_cast<std::size_t>(thresholds_per_signal_))) &&
            (!update.has_hysteresis ||
             (std::isfinite(update.hysteresis[i]) && update.hysteresis[i] >= 0.0));
  }
  if (!valid) {
    ++rejected_thresholds_;
    out.thresholds_rejected = true;
    return;
  }
  (void)agreement_.set_thresholds(update.agreement);  // valid: checked above
  out.thresholds_applied = true;
  if (!has_features) return;
  for (int s = 0; s < signal_count_; ++s) {
    const auto i = static_cast<std::size_t>(s);
    (void)extractor_.set_thresholds(
        s, std::span<const double>(update.values[i].data(),
                                   static_cast<std::size_t>(thresholds_per_signal_)));
    if (update.has_hysteresis) requested_hysteresis_[i] = update.hysteresis[i];
  }
  bound_hysteresis();
  if (!features_active_) {
    // The placeholder levels mean nothing: start the symbol stream from the real thresholds.
    extractor_.reset();
    features_active_ = true;
  }
}

void ControlCycle::bound_hysteresis() noexcept {
  for (int s = 0; s < signal_count_; ++s) {
    const double bound =
        classifier::hysteresis_bound(extractor_.quantizer(s).thresholds(), kFeatureSignalMinimum);
    (void)extractor_.set_hysteresis(
        s, std::min(requested_hysteresis_[static_cast<std::size_t>(s)], bound));
  }
}

void ControlCycle::extract_features(const CycleInputs& in, CycleOutputs& out) noexcept {
  apply_thresholds(in.thresholds, out);
  const Device& master = devices_[kMasterDevice];
  for (int s = 0; s < signal_count_; ++s) {
    const auto i = static_cast<std::size_t>(s);
    double u = 0.0;
    switch (signals_[i]) {
      case config::FeatureSignal::human_force_norm:
        u = human_force_.norm();
        break;
      case config::FeatureSignal::environment_force_norm:
        u = environment_force_.norm();
        break;
      case config::FeatureSignal::master_position_norm:
        u = (master.projection * (master.position - master.workspace_reference)).norm();
        break;
      case config::FeatureSignal::master_velocity_norm:
        u = master.velocity.norm();
        break;
    }
    sample_[i] = u;
    out.signal_sample[i] = u;
  }
  out.signal_count = signal_count_;
  out.features_active = features_active_;
  out.event_count = 0;
  if (features_active_) {
    out.event_count = static_cast<std::uint32_t>(extractor_.process(
        std::span<const double>(sample_.data(), static_cast<std::size_t>(signal_count_)), cycle_,
        in.time_ns, out.events));
  }
}

TaskRanking ControlCycle::ranking(const CycleInputs& in) noexcept {
  // DESIGN §4: a stale or invalid label is not a stop, the assistance falls back to none (the
  // supervisor reports the same verdict as SafetyOutputs::assistance_none). DESIGN §3.1: with
  // idle_from_grasp, no object held is T1 idle whatever the classifier says.
  const bool usable = in.label.status == LabelStatus::fresh;
  if (!usable || (idle_from_grasp_ && !grasp_)) return {Task::idle, Task::idle};
  return {in.label.first, in.label.second};
}

const SafetyOutputs& ControlCycle::hold(const CycleInputs& in) noexcept {
  SafetyInputs& s = safety_in_;
  s.cycle = cycle_;
  s.checked_values = {};
  s.jr3_count = 0;
  s.drive_count = 0;
  for (std::size_t d = 0; d < kCycleDevices; ++d) {
    s.devices[d].present = false;
    for (int j = 0; j < devices_[d].chain.dof(); ++j) {
      const DriveInput& drive = in.devices[d].drives[static_cast<std::size_t>(j)];
      DriveSafetyInputs& ds = s.drives[s.drive_count++];
      ds.cycles_since_tpdo = 0;
      ds.fault = drive.fault;
      ds.emcy_active = drive.emcy_active;
      ds.heartbeat_lost = drive.heartbeat_lost;
    }
  }
  s.bus_count = bus_count_;
  for (std::size_t b = 0; b < bus_count_; ++b) s.bus_off[b] = in.bus_off[b];
  s.estop_active = in.operator_input.estop_active;
  s.deadman_held = true;
  s.overrun_limit_reached = false;
  s.label = in.label.status;
  return supervisor_.update(s);
}

void ControlCycle::fill_safety_inputs(const CycleInputs& in) noexcept {
  SafetyInputs& s = safety_in_;
  s.cycle = cycle_;
  checked_count_ = 0;
  s.drive_count = 0;
  for (std::size_t d = 0; d < kCycleDevices; ++d) {
    const Device& dev = devices_[d];
    const DeviceInput& input = in.devices[d];
    DeviceSafetyInputs& out = s.devices[d];
    out.present = true;
    out.position_m = dev.position;
    out.velocity_m_per_s = dev.velocity;
    out.commanded_velocity_m_per_s = dev.desired_velocity;
    out.force_n = d == kMasterDevice ? human_force_ : environment_force_;
    for (int j = 0; j < dev.chain.dof(); ++j) {
      const auto i = static_cast<std::size_t>(j);
      const DriveInput& drive = input.drives[i];
      checked_[checked_count_++] = drive.position;
      checked_[checked_count_++] = drive.velocity;
      DriveSafetyInputs& ds = s.drives[s.drive_count++];
      ds.cycles_since_tpdo = dev.cycles_since_tpdo[i];
      ds.fault = drive.fault;
      ds.emcy_active = drive.emcy_active;
      ds.heartbeat_lost = drive.heartbeat_lost;
    }
    if (input.wrench_fresh) {
      for (double w : input.wrench) checked_[checked_count_++] = w;
    }
    s.jr3_cycles_since_fresh[d] = input.wrench_cycles_since_fresh;
  }
  s.checked_values = std::span<const double>(checked_.data(), checked_count_);
  s.jr3_count = kCycleDevices;
  s.bus_count = bus_count_;
  for (std::size_t b = 0; b < bus_count_; ++b) s.bus_off[b] = in.bus_off[b];
  s.estop_active = in.operator_input.estop_active;
  s.deadman_held = in.operator_input.deadman_held;
  s.overrun_limit_reached = in.overrun_limit_reached;
  s.label = in.label.status;
}

void ControlCycle::solve_ik(CycleOutputs& out) noexcept {
  std::size_t n = 0;
  for (std::size_t d = 0; d < kCycleDevices; ++d) {
    Device& dev = devices_[d];
    Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
    target.linear() = dev.rotation.orientation().toRotationMatrix();
    target.translation() = dev.desired_position;
    const IkResult r = dev.ik.solve(target, dev.ik_task, dev.seed, dev.solution);
    out.devices[d].ik_status = r.status;
    if (r.status == IkStatus::invalid_input) {
      // Nothing trustworthy: hand NaN to the finite check so the supervisor stops at once.
      dev.solution.setConstant(std::nan(""));
    }
    for (int j = 0; j < dev.chain.dof(); ++j) target_values_[n++] = dev.solution[j];
  }
  targets_valid_ =
      supervisor_.check_joint_targets(std::span<const double>(target_values_.data(), n), cycle_);
  if (!targets_valid_) return;  // the last targets stay (held)
  for (Device& dev : devices_) {
    dev.target = dev.solution;
    dev.seed = dev.solution;
  }
}

void ControlCycle::step(const CycleInputs& in, CycleOutputs& out) noexcept {
  ++cycle_;
  out.cycle = cycle_;
  out.thresholds_applied = false;
  out.thresholds_rejected = false;
  out.resynchronised = false;

  // 1. FK (both devices, sensor frame orientation), J·q̇, gravity compensation → f_h, f_e.
  measure(in);
  bool resynchronise = false;
  if (!initialised_) {
    bool finite_q = true;
    for (const Device& dev : devices_) finite_q = finite_q && dev.q.allFinite();
    if (finite_q) {
      align(in);
      extractor_.reset();
      initialised_ = true;
      resynchronise = true;
    }
  }
  const bool grasp_edge = in.operator_input.grasp && !grasp_;
  grasp_ = in.operator_input.grasp;

  // 2. Feature signals and extraction (event-triggered symbols).
  extract_features(in, out);

  // 3. Label (stale/invalid → none; idle from grasp) → agreement + correction → task.
  const TaskRanking rank = ranking(in);
  raw_task_ = rank.first;
  if (grasp_edge) {
    // THMS: the CA field is registered at the first grasp, at the teleoperator (commanded slave)
    // position the law evaluates the field at.
    (void)blender_.laws().field().register_field(admittance_.slave_command_position());
  }
  AgreementSignals signals;
  signals.human_force_n = human_force_;
  signals.assistance_force_n = blender_.terms().force_n;  // the f_a that acted last cycle
  signals.human_velocity_m_per_s = admittance_.human_commanded_velocity();
  signals.assistance_velocity_m_per_s = admittance_.assistance_velocity();
  const bool dc = agreement_.evaluate(blender_.active(), signals);
  const Task task = correction_.step(rank, dc);

  // 4. Law (the task's, or the forced one) → blender → assistance terms.
  blender_.select(selected_law(task, grasp_, forced_assistance_, task_assistance_));
  AssistanceInputs assistance_in;
  assistance_in.human_force_n = human_force_;
  assistance_in.master_velocity_m_per_s = devices_[kMasterDevice].velocity;
  assistance_in.teleoperator_position_m = admittance_.slave_command_position();
  const AssistanceTerms& terms = blender_.step(assistance_in);

  // 5. Bilateral admittance (only while running; a stop freezes it until recovery re-aligns).
  std::array<Eigen::Vector3d, kCycleDevices> previous{devices_[kMasterDevice].desired_position,
                                                      devices_[kSlaveDevice].desired_position};
  // Stale measurements hold the setpoints (docs/safety.md "Stale measurements hold the
  // admittance"): integrating on without a fresh TPDO from every drive would run the target ahead
  // of a drive that stopped answering, which then catches up above the velocity limit; without a
  // fresh JR3 force it would integrate the last force, possibly out of the workspace. The
  // admittance's own state waits; the staleness limits of the supervisor stop the robot.
  const bool running =
      initialised_ && !resynchronise && supervisor_.state() == SafetyState::running;
  // Every drive's TPDO and every JR3 force pair arrived for this cycle.
  const auto measurements_fresh = [&] {
    for (std::size_t d = 0; d < kCycleDevices; ++d) {
      if (!in.devices[d].wrench_fresh) return false;
      for (int j = 0; j < devices_[d].chain.dof(); ++j) {
        if (devices_[d].cycles_since_tpdo[static_cast<std::size_t>(j)] != 0) return false;
      }
    }
    return true;
  };
  const bool hold = running && !measurements_fresh();
  if (hold) {
    for (Device& dev : devices_) dev.desired_velocity.setZero();
  } else if (running && admittance_.step(human_force_, environment_force_, terms)) {
    devices_[kMasterDevice].desired_position = admittance_.master().position();
    devices_[kMasterDevice].desired_velocity = admittance_.master().velocity();
    devices_[kSlaveDevice].desired_position = admittance_.slave_command_position();
    devices_[kSlaveDevice].desired_velocity = admittance_.slave_command_velocity();
  }
  if (running && !hold) {
    for (Device& dev : devices_) (void)dev.rotation.step(torque_);
  }

  // Passivity observer (Hannaford & Ryu 2002) on what was measured this cycle.
  passivity_.step(human_force_, devices_[kMasterDevice].velocity, environment_force_,
                  devices_[kSlaveDevice].velocity,
                  terms.human_force_scale.cwiseProduct(terms.slave_velocity_scale));

  // 6. Safety supervisor over everything measured and commanded.
  fill_safety_inputs(in);
  const SafetyOutputs& safety = supervisor_.update(safety_in_);
  if (safety.resynchronise) resynchronise = true;
  if (resynchronise) {
    // Start-up or accepted recovery: setpoints = measured, targets = measured joints (no jump).
    align(in);
    out.resynchronised = true;
  } else if (safety.state == SafetyState::stopping) {
    // Ramp: the desired poses move on with the latch velocity × the falling scale, forces are
    // ignored, orientations stay where they are.
    for (std::size_t d = 0; d < kCycleDevices; ++d) {
      devices_[d].desired_velocity = safety.stop_velocity_m_per_s[d];
      devices_[d].desired_position = previous[d] + period_s_ * safety.stop_velocity_m_per_s[d];
    }
  } else if (safety.state == SafetyState::stopped) {
    for (std::size_t d = 0; d < kCycleDevices; ++d) {
      devices_[d].desired_velocity.setZero();
      devices_[d].desired_position = previous[d];
    }
  }

  // 7. IK (seed = last solution) → joint targets, finite-checked by the supervisor. Stopped:
  // the last targets are held.
  if (!resynchronise && initialised_ && supervisor_.state() != SafetyState::stopped) {
    solve_ik(out);
  } else {
    for (std::size_t d = 0; d < kCycleDevices; ++d) out.devices[d].ik_status = IkStatus::converged;
    targets_valid_ = initialised_;
  }

  // 8. Outputs and the telemetry record.
  out.raw_task = raw_task_;
  out.corrected_task = task;
  out.disagreement = dc;
  copy_terms(terms, out);
  write_outputs(in, out);
}

void ControlCycle::write_outputs(const CycleInputs& in, CycleOutputs& out) noexcept {
  const SafetyOutputs& safety = supervisor_.outputs();
  for (std::size_t d = 0; d < kCycleDevices; ++d) {
    const Device& dev = devices_[d];
    DeviceOutput& o = out.devices[d];
    o.joints = dev.chain.dof();
    for (int j = 0; j < dev.chain.dof(); ++j) {
      o.joint_targets[static_cast<std::size_t>(j)] = dev.target[j];
    }
    o.desired_position_m = to_array(dev.desired_position);
    o.desired_velocity_m_per_s = to_array(dev.desired_velocity);
  }
  out.targets_valid = targets_valid_;
  out.drive_command = initialised_ ? safety.drive_command : DriveCommand::quick_stop;
  out.safety_state = safety.state;
  out.hold = safety.state != SafetyState::running || !initialised_;
  out.safety_causes = safety.causes_present;
  out.first_cause = supervisor_.stop_record().first_cause;
  out.recovery = safety.recovery.result;
  out.assistance = blender_.active();
  out.blend_weight = blender_.weight(blender_.active());
  out.interactive_force_n = to_array(agreement_.interactive_force());
  out.interactive_acceleration_m_per_s2 = to_array(agreement_.interactive_acceleration());
  out.field_registered = blender_.laws().field().registered();

  TelemetryRecord& t = out.telemetry;
  t.cycle = cycle_;
  t.time_ns = in.time_ns;
  t.raw_task = out.raw_task;
  t.corrected_task = out.corrected_task;
  t.assistance = out.assistance;
  t.blend_weight = out.blend_weight;
  t.disagreement = out.disagreement;
  t.label_status = in.label.status;
  t.human_force_n = to_array(human_force_);
  t.environment_force_n = to_array(environment_force_);
  t.master_position_m = to_array(devices_[kMasterDevice].position);
  t.master_velocity_m_per_s = to_array(devices_[kMasterDevice].velocity);
  t.slave_position_m = to_array(devices_[kSlaveDevice].position);
  t.slave_velocity_m_per_s = to_array(devices_[kSlaveDevice].velocity);
  t.master_command_velocity_m_per_s = to_array(devices_[kMasterDevice].desired_velocity);
  t.slave_command_velocity_m_per_s = to_array(devices_[kSlaveDevice].desired_velocity);
  t.master_port_energy_j = passivity_.master_port_energy_j();
  t.network_energy_j = passivity_.network_energy_j();
  t.scaled_network_energy_j = passivity_.scaled_network_energy_j();
  t.interactive_force_n = out.interactive_force_n;
  t.interactive_acceleration_m_per_s2 = out.interactive_acceleration_m_per_s2;
  t.grasp = grasp_;
  t.ground_truth_task = in.operator_input.ground_truth_task;
  t.signal_count = out.signal_count;
  t.signals = out.signal_sample;
  t.symbol_count = out.event_count;
  for (std::size_t e = 0; e < kMaxCycleSignals; ++e) {
    t.symbols[e] = e < out.event_count ? out.events[e].symbol : 0;
  }
  t.safety_state = out.safety_state;
  t.safety_causes = out.safety_causes;
}

}  // namespace teleassist::rt_core

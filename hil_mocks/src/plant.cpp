// The HIL plant: devices, environments, operator, ground truth (plant.hpp, docs/hil.md).
#include "teleassist/hil_mocks/plant.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "teleassist/hil_mocks/plant_models.hpp"
#include "teleassist/rt_core/kinematics.hpp"

namespace teleassist::hil_mocks {
namespace {

using config::SimulationScenario;
using Eigen::Vector3d;

// Positioning: the number of small corrections, uniform in [min, max] per phase (see
// add_corrections); each takes two waypoints (move, look).
constexpr int kMinPositioningCorrections = 3;
constexpr int kMaxPositioningCorrections = 5;
constexpr std::size_t kMaxWaypoints = 2 * kMaxPositioningCorrections;

Vector3d vec(const std::array<double, 3>& a) noexcept {
  return {a[0], a[1], a[2]};
}
std::array<double, 3> arr(const Vector3d& v) noexcept {
  return {v.x(), v.y(), v.z()};
}

std::uint64_t split_mix(std::uint64_t seed, std::uint64_t stream) noexcept {
  std::uint64_t z = seed + 0x9e3779b97f4a7c15ULL * (stream + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// One device: the controller's kinematics, so FK of the tool and the sensor agree with it.
struct DeviceModel {
  DeviceModel(const config::DeviceParameters& p, const std::array<double, 3>& gravity)
      : chain(p), gravity_m_per_s2(vec(gravity)) {
    tool_mass_kg = p.tool_load.mass_kg;
    com_m = vec(p.tool_load.com_m);
    home_q.resize(chain.dof());
    for (int i = 0; i < chain.dof(); ++i) {
      const auto k = static_cast<std::size_t>(i);
      home_q[i] = k < p.home.size() ? p.home[k] : 0.0;
    }
    q = home_q;
    qd = rt_core::JointVector::Zero(chain.dof());
    if (!rt_core::forward_kinematics(chain, home_q, data)) {
      throw std::invalid_argument("plant: devices.*.home is not a finite joint vector");
    }
    home_pose = data.tool;
    home_position = data.tool.translation();
    position = home_position;
  }

  // FK and J·q̇ at the measured joints. RT-safe; keeps the last pose on non-finite input.
  void update(const std::array<double, rt_core::kMaxCycleJoints>& position_q,
              const std::array<double, rt_core::kMaxCycleJoints>& velocity_q) noexcept {
    for (int i = 0; i < chain.dof(); ++i) {
      q[i] = position_q[static_cast<std::size_t>(i)];
      qd[i] = velocity_q[static_cast<std::size_t>(i)];
    }
    if (!rt_core::forward_kinematics(chain, q, data)) return;
    rt_core::geometric_jacobian(chain, data, jacobian);
    position = data.tool.translation();
    const Vector3d v = jacobian.topRows<3>() * qd;
    if (v.allFinite()) velocity = v;
  }

  // What the JR3 reads with `force_base` applied at the tool origin (plant.hpp):
  // F_S = Rᵀ(f + m g), M_S = c × Rᵀ(m g) + r_S × Rᵀ f, r_S = Rᵀ(p_tool − p_sensor).
  [[nodiscard]] ProfileWrench sensor_wrench(const Vector3d& force_base) const noexcept {
    const Eigen::Matrix3d rt = data.sensor.linear().transpose();
    const Vector3d weight_s = rt * (tool_mass_kg * gravity_m_per_s2);
    const Vector3d force_s = rt * force_base;
    const Vector3d lever_s = rt * (data.tool.translation() - data.sensor.translation());
    const Vector3d f = weight_s + force_s;
    const Vector3d m = com_m.cross(weight_s) + lever_s.cross(force_s);
    return {arr(f), arr(m)};
  }

  rt_core::SerialChain chain;
  rt_core::KinematicsData data;
  rt_core::Jacobian jacobian;
  rt_core::JointVector home_q;
  rt_core::JointVector q;
  rt_core::JointVector qd;
  Vector3d gravity_m_per_s2;
  double tool_mass_kg = 0.0;
  Vector3d com_m = Vector3d::Zero();
  Eigen::Isometry3d home_pose = Eigen::Isometry3d::Identity();
  Vector3d home_position = Vector3d::Zero();
  Vector3d position = Vector3d::Zero();
  Vector3d velocity = Vector3d::Zero();
};

struct Waypoint {
  Vector3d position = Vector3d::Zero();  // slave space, base frame
  double arrive = 1.0;                   // fraction of the phase's motion time
};

struct PhaseDef {
  PlantPhase info;
  std::array<Waypoint, kMaxWaypoints> waypoints{};
  std::size_t waypoint_count = 0;
  bool closed_at_start = true;
  double open_at = -1.0;   // fraction of motion_s at which the gripper opens (−1: never)
  double close_at = -1.0;  // ... closes again (after open_at)

  void add(const Vector3d& p, double arrive) {
    if (waypoint_count == kMaxWaypoints) throw std::logic_error("plant: too many waypoints");
    waypoints[waypoint_count++] = {p, arrive};
  }
  [[nodiscard]] bool closed_at(double t_in_phase) const noexcept {
    const double t_in_motion = t_in_phase - info.hold_s;
    bool closed = closed_at_start;
    if (open_at >= 0.0 && t_in_motion >= open_at * info.motion_s) closed = false;
    if (close_at >= 0.0 && t_in_motion >= close_at * info.motion_s) closed = true;
    return closed;
  }
};

double draw(std::mt19937_64& rng, const config::UniformRange& r) {
  if (r.max <= r.min) return r.min;
  return std::uniform_real_distribution<double>(r.min, r.max)(rng);
}

int draw_corrections(std::mt19937_64& rng) {
  return std::uniform_int_distribution<int>(kMinPositioningCorrections,
                                            kMaxPositioningCorrections)(rng);
}

// Positioning as the papers' operators did it: "positioning tasks require several iterations
// even when assistance is applied" (OIR §4), small-scale motions against stick and slip until
// the holes of drive and rack coincide (AGR §2.1, §2.2 T3). The phase's motion is split into
// p.info.corrections equal parts; in each the operator moves for kMoveShare of it towards the
// goal and then holds still to look. Every correction but the last leaves a fraction
// U(0.2, 0.5) of the remaining error, short of the goal or past it (at random) except along
// `stop_axis` (the slot's end stop: there only short of it); the last one reaches the goal.
void add_corrections(PhaseDef& p, const Vector3d& from, const Vector3d& goal,
                     const Vector3d& stop_axis, std::mt19937_64& rng) {
  constexpr double kMoveShare = 0.6;
  const int n = p.info.corrections;
  Vector3d error = from - goal;
  for (int k = 0; k < n; ++k) {
    if (k + 1 == n) {
      error.setZero();
    } else {
      const double left = std::uniform_real_distribution<double>(0.2, 0.5)(rng);
      const Vector3d along = stop_axis * stop_axis.dot(error);
      const double side = std::bernoulli_distribution(0.5)(rng) ? 1.0 : -1.0;
      error = left * (along + side * (error - along));
    }
    const double begin = static_cast<double>(k) / n;
    p.add(goal + error, begin + kMoveShare / n);
    p.add(goal + error, static_cast<double>(k + 1) / n);  // look
  }
}

}  // namespace

struct Plant::Impl {
  Impl(const config::Configuration& config, std::uint64_t seed, std::string_view profile_name);

  void build_hard_drive(std::mt19937_64& rng);
  void build_sliding_object(std::mt19937_64& rng);
  void check_reachable(const Vector3d& slave_point, const char* what) const;
  void enter_phase(std::size_t index) noexcept;
  void reference(double t_s, Vector3d& position, Vector3d& velocity) const noexcept;
  Vector3d hard_drive_environment(bool gripper_closed) noexcept;
  Vector3d sliding_object_environment() noexcept;

  config::SimulationParameters sim;
  config::OperatorProfile profile;
  double period_s;
  SimulationScenario scenario;
  std::array<DeviceModel, 2> devices;
  Vector3d gravity;
  Vector3d up;             // −g / |g|
  Vector3d master_offset;  // master home − slave home (the operator maps slave goals to it)
  config::WorkspaceParameters slave_workspace;
  config::WorkspaceParameters master_workspace;
  std::vector<PhaseDef> phases;
  double first_phase_s = 0.0;
  double nominal_duration_s = 0.0;
  OperatorModel operator_model;

  // hard drive geometry (slave base frame)
  Vector3d slot_inserted = Vector3d::Zero();
  Vector3d slot_axis = Vector3d::UnitX();     // pull direction a
  Vector3d slot_lateral = Vector3d::UnitY();  // b = up × a
  Vector3d exchange = Vector3d::Zero();       // grasp point of a drive on the surface
  // 1-DOF axis
  Vector3d axis = Vector3d::UnitX();

  // ---- state ----
  bool started = false;
  std::ptrdiff_t current = -1;  // phase index
  std::array<MinimumJerk, kMaxWaypoints> segments{};
  std::size_t segment_count = 0;
  Vector3d reference_end = Vector3d::Zero();
  Vector3d visual_offset = Vector3d::Zero();
  Vector3d feedforward = Vector3d::Zero();
  bool held = false;
  bool in_slot = false;
  Vector3d object = Vector3d::Zero();        // grasp point
  Vector3d grasp_offset = Vector3d::Zero();  // object − tool while held
  double support_share = 1.0;                // of the object's weight carried by slot / surface
  StickSlipFriction<1> slot_friction;
  StickSlipFriction<2> surface_friction;
  StickSlipFriction<1> ground_friction;
  bool finished = false;
  ipc::OperatorInput last_input{};
};

Plant::Impl::Impl(const config::Configuration& config, std::uint64_t seed,
                  std::string_view profile_name)
    : sim(config.simulation),
      period_s(config.scenario.sample_period_s()),
      scenario(config.simulation.scenario),
      devices{DeviceModel(config.devices.master, config.devices.gravity_m_per_s2),
              DeviceModel(config.devices.slave, config.devices.gravity_m_per_s2)},
      gravity(vec(config.devices.gravity_m_per_s2)),
      slave_workspace(config.safety.slave_workspace),
      master_workspace(config.safety.master_workspace),
      operator_model(
          [&]() -> const config::OperatorProfile& {
            if (!config.simulation.present) {
              throw std::invalid_argument(
                  "plant: the configuration has no `simulation` section (DESIGN §8)");
            }
            for (const auto& p : config.simulation.operator_model.profiles) {
              if (p.name == profile_name) return p;
            }
            std::string names;
            for (const auto& p : config.simulation.operator_model.profiles) {
              names += (names.empty() ? "" : ", ") + p.name;
            }
            throw std::invalid_argument(fmt::format(
                "plant: operator profile '{}' is not in simulation.operator.profiles ({})",
                profile_name, names));
          }(),
          config.scenario.sample_period_s(), split_mix(seed, 100)),
      slot_friction(config.simulation.hard_drive.slot.friction),
      surface_friction(config.simulation.hard_drive.exchange.friction),
      ground_friction(config.simulation.sliding_object.friction) {
  profile = operator_model.profile();
  const bool scenario_matches = (config.scenario.name == config::Scenario::hard_drive &&
                                 scenario == SimulationScenario::hard_drive) ||
                                (config.scenario.name == config::Scenario::sliding_object_1dof &&
                                 scenario == SimulationScenario::sliding_object_1dof);
  if (!scenario_matches) {
    throw std::invalid_argument(
        fmt::format("plant: simulation.scenario '{}' does not match scenario.name '{}'",
                    config::to_string(scenario), config::to_string(config.scenario.name)));
  }
  if (!(gravity.norm() > 0.0)) throw std::invalid_argument("plant: gravity must be non-zero");
  up = -gravity.normalized();
  master_offset = devices[0].home_position - devices[1].home_position;

  std::mt19937_64 rng(split_mix(seed, 0));
  first_phase_s = sim.start_delay_s;
  if (scenario == SimulationScenario::hard_drive) {
    build_hard_drive(rng);
  } else {
    build_sliding_object(rng);
  }
  nominal_duration_s = (phases.empty() ? first_phase_s : phases.back().info.end_s) + sim.end_rest_s;
}

void Plant::Impl::check_reachable(const Vector3d& slave_point, const char* what) const {
  // Inside both safety boxes (with a margin for tracking errors) and reachable by IK at the
  // home orientation, on both devices (the master mirrors the slave from its own home).
  constexpr double kMargin = 0.01;
  const auto inside = [&](const config::WorkspaceParameters& w, const Vector3d& p) {
    if (w.shape == config::WorkspaceShape::sphere) {
      return (p - vec(w.center_m)).norm() <= w.radius_m - kMargin;
    }
    for (int k = 0; k < 3; ++k) {
      const auto i = static_cast<std::size_t>(k);
      // Thin boxes (a 1-DOF axis) get a proportionally thinner margin.
      const double margin = std::min(kMargin, 0.5 * w.half_extent_m[i]);
      if (std::abs(p[k] - w.center_m[i]) > w.half_extent_m[i] - margin) return false;
    }
    return true;
  };
  const std::array<Vector3d, 2> points{slave_point + master_offset, slave_point};
  const std::array<const config::WorkspaceParameters*, 2> boxes{&master_workspace,
                                                                &slave_workspace};
  for (std::size_t d = 0; d < 2; ++d) {
    const char* device = d == 0 ? "master" : "slave";
    if (!inside(*boxes[d], points[d])) {
      throw std::invalid_argument(fmt::format(
          "plant: the {} at ({:.3f}, {:.3f}, {:.3f}) m is outside safety.workspace.{} (with a "
          "{} m margin); move it in the simulation section",
          what, points[d].x(), points[d].y(), points[d].z(), device, kMargin));
    }
    const auto& dev = devices[d];
    rt_core::IkSettings settings;
    settings.max_iterations = 500;
    rt_core::DlsIkSolver ik(dev.chain, settings);
    Eigen::Isometry3d target = dev.home_pose;
    target.translation() = points[d];
    const auto task = dev.chain.dof() >= 6 ? rt_core::IkTask::pose : rt_core::IkTask::position;
    rt_core::JointVector q;
    const auto r = ik.solve(target, task, dev.home_q, q);
    if (r.position_error_m > 1e-3 || r.orientation_error_rad > 1e-2) {
      throw std::invalid_argument(fmt::format(
          "plant: the {} at ({:.3f}, {:.3f}, {:.3f}) m is out of the {}'s reach at the home "
          "orientation (IK {}: {:.4f} m off)",
          what, points[d].x(), points[d].y(), points[d].z(), device, rt_core::to_string(r.status),
          r.position_error_m));
    }
  }
}

void Plant::Impl::build_hard_drive(std::mt19937_64& rng) {
  const auto& hd = sim.hard_drive;
  const auto& slot = hd.slot;
  const Vector3d home = devices[1].home_position;
  slot_inserted = home + vec(slot.inserted_offset_m);
  // Horizontal pull direction (the loader checks it is not vertical).
  Vector3d a = vec(slot.pull_direction);
  a -= a.dot(up) * up;
  if (!(a.norm() > 1e-6)) {
    throw std::invalid_argument("plant: simulation.hard_drive.slot.pull_direction is vertical");
  }
  slot_axis = a.normalized();
  slot_lateral = up.cross(slot_axis);
  exchange = home + vec(hd.exchange.offset_m);

  const double speed = profile.speed_scale;
  const Vector3d pulled = slot_inserted + slot_axis * (slot.length_m - 0.01);  // still on the rails
  const Vector3d clear = slot_inserted + slot_axis * (slot.length_m + 0.03);   // free, aligned
  // The carry back ends with the drive's front on the rails, so that the insertion (CT) starts
  // with the rails carrying the weight, as the pull-out ended (the task boundary of §3.1).
  const Vector3d engaged = slot_inserted + slot_axis * (slot.length_m - 0.015);
  const Vector3d lift = up * hd.lift_height_m;
  const Vector3d connector = slot_inserted + slot_axis * slot.connector_length_m;
  const double lateral = std::uniform_real_distribution<double>(-0.6, 0.6)(rng) * slot.clearance_m;
  const Vector3d aligned = slot_inserted + slot_lateral * lateral;

  double t = first_phase_s;
  const auto phase = [&](ipc::TaskId task, const char* name, const config::UniformRange& range) {
    PhaseDef p;
    p.info.task = task;
    p.info.name = name;
    p.info.start_s = t;
    p.info.hold_s = t > first_phase_s ? hd.settle_s : 0.0;
    p.info.motion_s = draw(rng, range) / speed;
    p.info.end_s = t + p.info.hold_s + p.info.motion_s;
    t = p.info.end_s;
    return p;
  };
  {
    auto p = phase(ipc::TaskId::transportation, "pull_out", hd.pull_out_s);
    p.add(pulled, 1.0);
    phases.push_back(p);
  }
  {
    auto p = phase(ipc::TaskId::carrying, "carry_to_exchange", hd.carry_s);
    p.add(clear, 0.2);
    p.add(clear + lift, 0.4);
    p.add(exchange + lift, 0.8);
    p.add(exchange, 1.0);
    phases.push_back(p);
  }
  {
    auto p = phase(ipc::TaskId::idle, "swap", hd.swap_s);
    p.add(exchange, 0.15);
    p.add(exchange + up * 0.04, 0.45);
    p.add(exchange, 0.8);
    p.open_at = 0.1;
    p.close_at = 0.85;
    phases.push_back(p);
  }
  {
    auto p = phase(ipc::TaskId::carrying, "carry_back", hd.carry_s);
    p.add(exchange + lift, 0.25);
    p.add(clear + lift, 0.6);
    p.add(clear, 0.8);
    p.add(engaged, 1.0);
    phases.push_back(p);
  }
  {
    auto p = phase(ipc::TaskId::transportation, "insert", hd.insert_s);
    p.add(connector, 1.0);
    phases.push_back(p);
  }
  {
    auto p = phase(ipc::TaskId::positioning, "align", hd.align_s);
    p.info.corrections = draw_corrections(rng);
    add_corrections(p, connector, aligned, slot_axis, rng);
    phases.push_back(p);
  }
  {
    auto p = phase(ipc::TaskId::idle, "release", hd.release_s);
    p.add(aligned, 0.3);
    p.add(aligned + up * 0.04, 1.0);
    p.open_at = 0.2;
    phases.push_back(p);
  }
  for (const auto& p : phases) {
    for (std::size_t i = 0; i < p.waypoint_count; ++i) {
      check_reachable(p.waypoints[i].position,
                      fmt::format("waypoint {} of phase '{}'", i, p.info.name).c_str());
    }
  }
  check_reachable(slot_inserted, "inserted drive");
}

void Plant::Impl::build_sliding_object(std::mt19937_64& rng) {
  const auto& so = sim.sliding_object;
  const auto& dev = devices[1];
  // The device's axis from FK: the tool's displacement for a small joint step.
  rt_core::JointVector q = dev.home_q;
  q[0] += 1e-3;
  rt_core::KinematicsData data;
  if (!rt_core::forward_kinematics(dev.chain, q, data)) {
    throw std::invalid_argument("plant: FK failed for the slave axis");
  }
  const Vector3d d = data.tool.translation() - dev.home_position;
  if (!(d.norm() > 1e-9))
    throw std::invalid_argument("plant: the slave's first joint does not move its tool");
  axis = d.normalized();

  // Balanced, randomly ordered task sequence (both tasks occur when phases ≥ 2).
  std::vector<ipc::TaskId> tasks;
  for (int i = 0; i < so.phases; ++i) {
    tasks.push_back(i % 2 == 0 ? ipc::TaskId::transportation : ipc::TaskId::positioning);
  }
  std::shuffle(tasks.begin(), tasks.end(), rng);

  const double speed = profile.speed_scale;
  double t = first_phase_s;
  double x = 0.0;  // goal along the axis, relative to home
  for (auto task : tasks) {
    const bool transport = task == ipc::TaskId::transportation;
    const double previous_x = x;
    double distance =
        draw(rng, transport ? so.transportation_distance_m : so.positioning_distance_m);
    distance = std::min(distance, so.travel_limit_m);
    double sign = std::bernoulli_distribution(0.5)(rng) ? 1.0 : -1.0;
    if (std::abs(x + sign * distance) > so.travel_limit_m) sign = -sign;
    if (std::abs(x + sign * distance) > so.travel_limit_m) sign = x > 0.0 ? -1.0 : 1.0;
    x = std::clamp(x + sign * distance, -so.travel_limit_m, so.travel_limit_m);
    PhaseDef p;
    p.info.task = task;
    p.info.name = transport ? "transportation" : "positioning";
    p.info.start_s = t;
    p.info.hold_s = t > first_phase_s ? so.settle_s : 0.0;
    p.info.motion_s = draw(rng, transport ? so.transportation_s : so.positioning_s) / speed;
    p.info.end_s = t + p.info.hold_s + p.info.motion_s;
    t = p.info.end_s;
    const Vector3d goal = dev.home_position + axis * x;
    if (transport) {
      p.add(goal, 1.0);
    } else {
      p.info.corrections = draw_corrections(rng);
      add_corrections(p, dev.home_position + axis * previous_x, goal, Vector3d::Zero(), rng);
    }
    phases.push_back(p);
  }
  check_reachable(dev.home_position + axis * so.travel_limit_m, "positive travel limit");
  check_reachable(dev.home_position - axis * so.travel_limit_m, "negative travel limit");
}

void Plant::Impl::enter_phase(std::size_t index) noexcept {
  const PhaseDef& p = phases[index];
  Vector3d from = reference_end;
  double prev = 0.0;
  segment_count = p.waypoint_count;
  for (std::size_t i = 0; i < p.waypoint_count; ++i) {
    auto& s = segments[i];
    s.from = from;
    s.to = p.waypoints[i].position;
    s.start_s = p.info.start_s + p.info.hold_s + prev * p.info.motion_s;
    s.duration_s = std::max(1e-3, (p.waypoints[i].arrive - prev) * p.info.motion_s);
    from = s.to;
    prev = p.waypoints[i].arrive;
  }
  reference_end = from;
}

void Plant::Impl::reference(double t_s, Vector3d& position, Vector3d& velocity) const noexcept {
  if (segment_count == 0) {
    position = reference_end;
    velocity.setZero();
    return;
  }
  std::size_t i = 0;
  while (i + 1 < segment_count && t_s >= segments[i].start_s + segments[i].duration_s) ++i;
  segments[i].evaluate(t_s, position, velocity);
}

Vector3d Plant::Impl::hard_drive_environment(bool gripper_closed) noexcept {
  const auto& hd = sim.hard_drive;
  const auto& slot = hd.slot;
  const DeviceModel& s = devices[1];
  // Grasp / release.
  if (!gripper_closed) {
    held = false;
  } else if (!held && (s.position - object).norm() <= hd.grasp_tolerance_m) {
    held = true;
    grasp_offset = object - s.position;
  }
  Vector3d force = Vector3d::Zero();
  support_share = 1.0;
  if (!held) {
    // Free space; the released drive stays where it is (in the slot or on the surface).
    slot_friction.reset({(object - slot_inserted).dot(slot_axis)});
    surface_friction.reset({object.x(), object.y()});
    return force;
  }
  object = s.position + grasp_offset;
  const Vector3d& v = s.velocity;
  const Vector3d r = object - slot_inserted;
  const double along = r.dot(slot_axis);
  const double lateral = r.dot(slot_lateral);
  const double vertical = r.dot(up);
  const double along_rate = v.dot(slot_axis);
  const double lateral_rate = v.dot(slot_lateral);
  const double vertical_rate = v.dot(up);

  if (in_slot && along > slot.length_m) in_slot = false;  // slid out of the mouth
  // The rack face: ±face_half_extent_m round the mouth sideways and above it, and below it all
  // the way down — the rack's front continues under the mouth to its base (the bays below), so
  // the drive reaches the rails only through the hole (AGR §3: it is "inserted back into the
  // rack" and positioned "so that the holes of the drive and the rack coincide").
  if (!in_slot && along <= slot.length_m && along > slot.length_m - 0.05 &&
      std::abs(lateral) <= slot.face_half_extent_m && vertical <= slot.face_half_extent_m) {
    if (std::abs(lateral) <= slot.entry_tolerance_m &&
        std::abs(vertical) <= slot.entry_tolerance_m) {
      in_slot = true;  // the chamfer guides it in
      slot_friction.reset({along});
    } else {
      // Misaligned: the rack face pushes back along the pull direction. The face is a plate
      // with edges — its two sides and its top; it has no lower edge, it continues down to the
      // rack's base. A drive deeper behind its plane than inside the nearest edge came back
      // across that edge (it had slipped past it) and is pushed out across it, not by the
      // face's spring for the whole depth at once (docs/hil.md, hard-drive physics).
      const double behind = slot.length_m - along;
      const double inside_side = slot.face_half_extent_m - std::abs(lateral);
      const double inside_top = slot.face_half_extent_m - vertical;
      const bool sideways = inside_side <= inside_top;
      const double inside_edge = std::min(inside_side, inside_top);
      if (behind <= inside_edge) {
        force += slot_axis * wall_force(behind, -along_rate, slot.wall_stiffness_n_per_m,
                                        slot.wall_damping_ns_per_m);
      } else {
        const Vector3d out = sideways ? (lateral < 0.0 ? -slot_lateral : slot_lateral) : up;
        force += out * wall_force(inside_edge, -v.dot(out), slot.wall_stiffness_n_per_m,
                                  slot.wall_damping_ns_per_m);
      }
    }
  }
  if (in_slot) {
    // Side walls and rails with clearance; the rails carry the weight.
    const double fl = clearance_wall_force(lateral, lateral_rate, slot.clearance_m,
                                           slot.wall_stiffness_n_per_m, slot.wall_damping_ns_per_m);
    const double fv = clearance_wall_force(vertical, vertical_rate, slot.clearance_m,
                                           slot.wall_stiffness_n_per_m, slot.wall_damping_ns_per_m);
    force += slot_lateral * fl + up * fv;
    // End stop (backplane) at the inserted position.
    force += slot_axis * wall_force(-along, -along_rate, slot.wall_stiffness_n_per_m,
                                    slot.wall_damping_ns_per_m);
    // Friction along the slot: the weight on the rails plus any wall contact presses it.
    const double normal = hd.object_mass_kg * gravity.norm() + std::abs(fl) + std::abs(fv);
    const double scale = along < slot.connector_length_m ? slot.connector_friction_factor : 1.0;
    force += slot_axis * slot_friction.update({along}, {along_rate}, normal, scale)[0];
    return force;
  }
  slot_friction.reset({along});
  force += hd.object_mass_kg * gravity;  // carried: the weight hangs on the tool
  // The exchange surface under the drive.
  const auto& ex = hd.exchange;
  const Vector3d e = object - exchange;
  const double penetration = -e.dot(up);  // below the resting height
  const bool over =
      std::abs(e.x()) <= ex.half_extent_m[0] && std::abs(e.y()) <= ex.half_extent_m[1];
  if (over && penetration > 0.0 && penetration < 0.05) {
    const double normal =
        wall_force(penetration, -vertical_rate, ex.stiffness_n_per_m, ex.damping_ns_per_m);
    force += up * normal;
    const auto f = surface_friction.update({object.x(), object.y()}, {v.x(), v.y()}, normal);
    force.x() += f[0];
    force.y() += f[1];
    support_share = std::clamp(normal / (hd.object_mass_kg * gravity.norm()), 0.0, 1.0);
  } else {
    surface_friction.reset({object.x(), object.y()});
    support_share = 0.0;
  }
  return force;
}

Vector3d Plant::Impl::sliding_object_environment() noexcept {
  // OIR §3: the held object slides on rigid ground; N = m g; f_st + f_k + f_v along the axis.
  const DeviceModel& s = devices[1];
  held = true;
  object = s.position;
  const double x = (s.position - s.home_position).dot(axis);
  const double xd = s.velocity.dot(axis);
  const double normal = sim.sliding_object.object_mass_kg * gravity.norm();
  return axis * ground_friction.update({x}, {xd}, normal)[0];
}

Plant::Plant(const config::Configuration& config, std::uint64_t seed)
    : Plant(config, seed, config.simulation.operator_model.profile) {}

Plant::Plant(const config::Configuration& config, std::uint64_t seed, std::string_view profile)
    : impl_(std::make_unique<Impl>(config, seed, profile)) {}

Plant::~Plant() = default;
Plant::Plant(Plant&&) noexcept = default;
Plant& Plant::operator=(Plant&&) noexcept = default;

void Plant::step(double t_s, const PlantJointState& joints, PlantOutputs& out) noexcept {
  Impl& m = *impl_;
  for (std::size_t d = 0; d < 2; ++d) m.devices[d].update(joints.position[d], joints.velocity[d]);
  const DeviceModel& master = m.devices[rt_core::kMasterDevice];
  const DeviceModel& slave = m.devices[rt_core::kSlaveDevice];
  if (!m.started) {
    m.started = true;
    m.reference_end = slave.position;
    m.operator_model.reset(master.position, master.velocity);
    if (m.scenario == SimulationScenario::hard_drive) {
      m.object = m.slot_inserted;  // the broken drive, fully inserted
      m.in_slot = true;
      m.slot_friction.reset({0.0});
    } else {
      m.ground_friction.reset({(slave.position - slave.home_position).dot(m.axis)});
    }
  }
  // Phase (ground truth) at t.
  while (static_cast<std::size_t>(m.current + 1) < m.phases.size() &&
         t_s >= m.phases[static_cast<std::size_t>(m.current + 1)].info.start_s) {
    ++m.current;
    m.enter_phase(static_cast<std::size_t>(m.current));
  }
  const bool in_phase =
      m.current >= 0 && t_s < m.phases[static_cast<std::size_t>(m.current)].info.end_s;
  m.finished = t_s >= m.nominal_duration_s;

  // Gripper: the start delay grasps the first object, the idle phases release and re-grasp.
  bool gripper = true;
  if (m.current < 0) {
    gripper = m.scenario == SimulationScenario::sliding_object_1dof || t_s >= 0.3 * m.first_phase_s;
  } else {
    const PhaseDef& p = m.phases[static_cast<std::size_t>(m.current)];
    gripper = p.closed_at(t_s - p.info.start_s);
  }

  Vector3d env = m.scenario == SimulationScenario::hard_drive ? m.hard_drive_environment(gripper)
                                                              : m.sliding_object_environment();
  if (!env.allFinite()) env.setZero();

  // Operator: slave-space reference, shifted into master space by the seen offset.
  Vector3d r;
  Vector3d rd;
  m.reference(t_s, r, rd);
  const double hv = m.period_s / m.profile.visual_time_constant_s;
  const Vector3d seen = slave.position - master.position - m.master_offset;
  m.visual_offset += std::min(1.0, hv) * (seen - m.visual_offset);
  const Vector3d reference = r + m.master_offset - m.visual_offset;
  // Weight feed-forward for the part of the object's weight the operator feels (held, not on
  // the rails or the surface), built up over the reaction time.
  Vector3d ff_target = Vector3d::Zero();
  if (m.scenario == SimulationScenario::hard_drive && m.held && !m.in_slot) {
    ff_target = -m.sim.hard_drive.object_mass_kg * m.gravity * m.profile.weight_feedforward *
                (1.0 - m.support_share);
  }
  const double hf = m.period_s / (m.profile.reaction_delay_s + 0.1);
  m.feedforward += std::min(1.0, hf) * (ff_target - m.feedforward);
  Vector3d fh =
      m.operator_model.step(reference, rd, master.position, master.velocity, m.feedforward);
  if (!fh.allFinite()) fh.setZero();

  out.sensor_wrench[rt_core::kMasterDevice] = master.sensor_wrench(fh);
  out.sensor_wrench[rt_core::kSlaveDevice] = slave.sensor_wrench(env);
  out.phase_index = in_phase ? static_cast<std::int32_t>(m.current) : -1;
  out.ground_truth_task =
      in_phase ? static_cast<std::uint8_t>(m.phases[static_cast<std::size_t>(m.current)].info.task)
               : ipc::kNoLabel;
  ipc::OperatorInput input = m.last_input;
  input.deadman_pressed = 1;
  input.gripper_closed = gripper ? 1 : 0;
  input.estop_pressed = 0;
  input.ground_truth_task = out.ground_truth_task;
  if (input.deadman_pressed != m.last_input.deadman_pressed ||
      input.gripper_closed != m.last_input.gripper_closed ||
      input.ground_truth_task != m.last_input.ground_truth_task) {
    ++input.sequence;  // a change counter: the publisher sends on change
  }
  m.last_input = input;
  out.operator_input = input;
  out.human_force_n = arr(fh);
  out.environment_force_n = arr(env);
  out.reference_position_m = arr(reference);
  out.master_position_m = arr(master.position);
  out.slave_position_m = arr(slave.position);
  out.object_position_m = arr(m.object);
  out.grasped = m.held;
  out.in_slot = m.in_slot;
  out.finished = m.finished;
}

bool Plant::finished() const noexcept {
  return impl_->finished;
}
std::size_t Plant::phase_count() const noexcept {
  return impl_->phases.size();
}
const PlantPhase& Plant::phase(std::size_t i) const noexcept {
  return impl_->phases[i].info;
}
double Plant::nominal_duration_s() const noexcept {
  return impl_->nominal_duration_s;
}
const config::OperatorProfile& Plant::operator_profile() const noexcept {
  return impl_->profile;
}
config::SimulationScenario Plant::scenario() const noexcept {
  return impl_->scenario;
}
std::array<double, 3> Plant::home_tool_position(std::size_t device) const noexcept {
  return arr(impl_->devices[device].home_position);
}

}  // namespace teleassist::hil_mocks

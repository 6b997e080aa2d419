#pragma once
// Typed configuration parameters [DESIGN §9]: plain data, SI units (the unit is in the name or
// stated next to the member), defaults from the seeds where they give one. Ranges are checked by
// load_configuration() (loader.hpp) and listed in docs/configuration.md.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string_view>
#include <vector>

#include "teleassist/config/can.hpp"
#include "teleassist/config/control.hpp"
#include "teleassist/config/devices.hpp"
#include "teleassist/config/enum_names.hpp"
#include "teleassist/config/ipc.hpp"
#include "teleassist/config/recognition_modes.hpp"
#include "teleassist/config/runtime.hpp"
#include "teleassist/config/safety.hpp"
#include "teleassist/config/simulation.hpp"

namespace teleassist::config {

// ---------------------------------------------------------------------------------------------
// scenario

enum class Scenario { hard_drive, sliding_object_1dof };
inline constexpr EnumName<Scenario> kScenarioNames[] = {
    {Scenario::hard_drive, "hard_drive"},
    {Scenario::sliding_object_1dof, "sliding_object_1dof"},
};

struct ScenarioParameters {
  Scenario name = Scenario::hard_drive;  // required in the file
  double sample_rate_hz = 1000.0;        // THMS §V: all controllers ran at 1 kHz; [10, 10000]

  [[nodiscard]] double sample_period_s() const noexcept { return 1.0 / sample_rate_hz; }
  friend bool operator==(const ScenarioParameters&, const ScenarioParameters&) = default;
};

// ---------------------------------------------------------------------------------------------
// recognition [THMS §IV]

// Feature signals (DESIGN §3.4): Euclidean norms over x, y, z.
enum class FeatureSignal {
  human_force_norm,        // |f_h|, N
  environment_force_norm,  // |f_e|, N
  master_position_norm,    // |x_m| relative to the workspace reference, m
  master_velocity_norm,    // |ẋ_m|, m/s
};
inline constexpr EnumName<FeatureSignal> kFeatureSignalNames[] = {
    {FeatureSignal::human_force_norm, "human_force_norm"},
    {FeatureSignal::environment_force_norm, "environment_force_norm"},
    {FeatureSignal::master_position_norm, "master_position_norm"},
    {FeatureSignal::master_velocity_norm, "master_velocity_norm"},
};

// THMS eq. 1–2: δ_d = factor × statistic of the deviation from the mean at steady state.
struct HysteresisParameters {
  HysteresisStatistic statistic = HysteresisStatistic::variance;  // THMS: "1.5 times the variance"
  double factor = 1.5;                                            // [0, 100]
  // Explicit δ_d per signal (signal units, ≥ 0), overriding factor × statistic; empty = from
  // training data. Length = number of signals.
  std::vector<double> values;
  friend bool operator==(const HysteresisParameters&, const HysteresisParameters&) = default;
};

// Longest CFN the feature extraction supports (DESIGN §3.4, eq. 3).
inline constexpr int kMaxSymbolBits = 24;

struct FeatureParameters {
  std::vector<FeatureSignal> signals = {
      FeatureSignal::human_force_norm, FeatureSignal::environment_force_norm,
      FeatureSignal::master_position_norm, FeatureSignal::master_velocity_norm};
  int subranges = 4;  // G, THMS §IV-A; [2, 16]
  HysteresisParameters hysteresis;
  // th_g(d), signal units: per signal G − 1 strictly increasing values; empty = from K-means on
  // training data (THMS eq. 4–6) or from the model file.
  std::vector<std::vector<double>> thresholds;

  // ⌈log2 G⌉ (eq. 3).
  [[nodiscard]] int bits_per_signal() const noexcept {
    int bits = 0;
    while ((1 << bits) < subranges) ++bits;
    return bits;
  }
  // D · ⌈log2 G⌉ (≤ kMaxSymbolBits).
  [[nodiscard]] int symbol_bits() const noexcept {
    return static_cast<int>(signals.size()) * bits_per_signal();
  }
  // M = 2^(D·⌈log2 G⌉).
  [[nodiscard]] std::int64_t alphabet_size() const noexcept {
    return std::int64_t{1} << symbol_bits();
  }
  friend bool operator==(const FeatureParameters&, const FeatureParameters&) = default;
};

// Lloyd's K-means for the thresholds (THMS eq. 4–6).
struct KMeansParameters {
  int max_iterations = 100;  // [1, 100000]
  // Stop when no cluster centre moves by more than this (signal units); [0, ∞).
  double tolerance = 1e-6;
  friend bool operator==(const KMeansParameters&, const KMeansParameters&) = default;
};

// Online threshold adaptation (THMS eq. 7–8): nth = th(1 − w(δ)) + tth·w(δ), δ = |tth − th|,
// w(δ) = e^{cδ}.
struct ThresholdAdaptationParameters {
  bool enabled = true;
  // c < 0, in 1/(signal unit): δ is measured in the signal's SI unit (N for forces, m for the
  // position, m/s for the velocity). THMS gives no value; −5 halves the weight every 0.14 units.
  double decay_c = -5.0;
  // Optional c per signal (each < 0), overriding decay_c; empty = decay_c for every signal.
  std::vector<double> decay_c_per_signal;
  // Samples of a task (sorted by classifier output) before its temporary thresholds are computed.
  int min_samples_per_task = 5000;  // [1, 10^9], 5 s at 1 kHz
  double update_period_s = 10.0;    // time between threshold updates; (0, 3600]
  friend bool operator==(const ThresholdAdaptationParameters&,
                         const ThresholdAdaptationParameters&) = default;
};

// HMM training and model selection (THMS §IV-B).
struct HmmTrainingParameters {
  std::vector<int> state_candidates = {3, 4, 5, 6};  // k state counts per task, each [1, 64]
  int restarts = 5;                                  // random Baum-Welch restarts; [1, 1000]
  int max_iterations = 100;                          // Baum-Welch steps; [1, 100000]
  double tolerance = 1e-6;  // relative log-likelihood improvement to stop; [0, 1), 0 = fixed steps
  double emission_floor = 1e-5;      // b_j(k) ≥ floor after re-estimation; [0, 1), M·floor < 1
  double validation_fraction = 0.1;  // THMS §IV-B1: 90 % train, 10 % validate; [0, 1)
  std::uint64_t seed = 1;            // training RNG seed
  friend bool operator==(const HmmTrainingParameters&, const HmmTrainingParameters&) = default;
};

struct ClassifierParameters {
  ClassifierMode mode = ClassifierMode::pooled;  // pooled [THMS] | per_assistance [OIR]
  ScoreMode score = ScoreMode::per_symbol;       // per_symbol: log P / L; raw: eq. 12 literally
  bool idle_from_grasp = true;                   // T1 idle from the grasp state, not an HMM
  // Model file; relative paths in the file are resolved against the config file's directory,
  // so this is absolute after loading (or empty = no models configured).
  std::optional<std::filesystem::path> models;
  friend bool operator==(const ClassifierParameters&, const ClassifierParameters&) = default;
};

struct RecognitionParameters {
  FeatureParameters features;
  KMeansParameters kmeans;
  ThresholdAdaptationParameters adaptation;
  HmmTrainingParameters hmm;
  ClassifierParameters classifier;
  friend bool operator==(const RecognitionParameters&, const RecognitionParameters&) = default;
};

// ---------------------------------------------------------------------------------------------
// agreement [AGR §2.4–2.5]

// Translational axes evaluated by the disagreement criterion; index 0 = x, 1 = y, 2 = z.
using AxisSelection = std::array<bool, 3>;
inline constexpr std::string_view kAxisNames[] = {"x", "y", "z"};

// CT and CP: DC = 1 when |f_i| ≥ DT on an evaluated axis (AGR eq. 1–2).
struct ForceAgreementParameters {
  AxisSelection axes = {false, false, true};
  double interactive_force_n = 17.8;  // DT, N; > 0
  friend bool operator==(const ForceAgreementParameters&,
                         const ForceAgreementParameters&) = default;
};

// CA: interactive acceleration (derivative of the interactive velocity), low-passed.
struct CarryingAgreementParameters {
  AxisSelection axes = {true, true, true};
  Eigen::Vector3d interactive_acceleration_m_per_s2{1.2, 1.2, 1.2};  // DT per axis, m/s²; > 0
  double lowpass_hz = 8.0;  // cut-off of the low-pass; (0, sample_rate_hz / 2)
  friend bool operator==(const CarryingAgreementParameters& a,
                         const CarryingAgreementParameters& b) {
    return a.axes == b.axes &&
           a.interactive_acceleration_m_per_s2 == b.interactive_acceleration_m_per_s2 &&
           a.lowpass_hz == b.lowpass_hz;
  }
};

struct AgreementParameters {
  bool enabled = true;
  double adaptation_timer_s = 0.1;  // AGR Fig. 4 correction timer; (0, 10]
  ForceAgreementParameters transportation{{false, false, true}, 17.8};  // AGR: CT, z, 17.8 N
  ForceAgreementParameters positioning{{false, false, true}, 19.8};     // AGR: CP, z, 19.8 N
  CarryingAgreementParameters carrying;                                 // AGR: CA, 1.2 m/s², 8 Hz
  friend bool operator==(const AgreementParameters&, const AgreementParameters&) = default;
};

// ---------------------------------------------------------------------------------------------

// The whole resolved configuration of one setup. Later sections (control, drivers, ipc) are
// added as further members, each loaded by one section function (see loader.cpp).
struct Configuration {
  ScenarioParameters scenario;
  RecognitionParameters recognition;
  AgreementParameters agreement;
  CanParameters can;          // DESIGN §5: buses, JR3 sensors and drives (section_can.cpp)
  ControlParameters control;  // DESIGN §3.2–3.3: admittance and assistance (section_control.cpp)
  DevicesParameters devices;  // DESIGN §4: master and slave kinematics (section_devices.cpp)
  SafetyParameters safety;    // DESIGN §4: safety supervisor limits (section_safety.cpp)
  RuntimeParameters runtime;  // DESIGN §4: RT thread set-up (section_runtime.cpp)
  IpcParameters ipc;          // DESIGN §6: event stream, DDS, labels (section_ipc.cpp)
  SimulationParameters simulation;  // DESIGN §8: HIL plant and operator (section_simulation.cpp)
  friend bool operator==(const Configuration&, const Configuration&) = default;
};

[[nodiscard]] constexpr std::string_view to_string(Scenario v) noexcept {
  return enum_name<Scenario>(kScenarioNames, v);
}
[[nodiscard]] constexpr std::string_view to_string(FeatureSignal v) noexcept {
  return enum_name<FeatureSignal>(kFeatureSignalNames, v);
}

}  // namespace teleassist::config

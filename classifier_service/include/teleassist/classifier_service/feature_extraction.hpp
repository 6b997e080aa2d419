#pragma once
// Feature extraction from time series data [THMS §IV-A1, DESIGN §3.4]: per-signal quantisation
// with hysteresis (THMS eq. 1-2), concatenation of the D level numbers into one concatenated
// feature number (CFN, THMS eq. 3, Fig. 4) and event-triggered emission (a symbol only when a
// level changes).
//
// This header is linked into the 1 kHz RT loop (rt_core). Everything is sized at construction
// (fixed maximum sizes, std::array); the per-sample path and the online threshold/hysteresis
// setters are noexcept, allocation-free, lock-free and exception-free ("RT-safe" below).
// No Eigen here on purpose: the RT path needs none.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <type_traits>
#include <vector>

#include "teleassist/classifier_service/symbol.hpp"
#include "teleassist/config/recognition_modes.hpp"

namespace teleassist::classifier {

inline constexpr int kMaxSignals = 8;     // D ≤ 8
inline constexpr int kMaxSubranges = 16;  // G ≤ 16
inline constexpr int kMaxThresholds = kMaxSubranges - 1;
inline constexpr int kMaxCfnBits = 24;  // D·BL ≤ 24, so M = 2^(D·BL) ≤ 16 777 216

// BL = ⌈log2 G⌉ bits per signal (THMS eq. 3); 0 for G ≤ 1. RT-safe.
[[nodiscard]] constexpr int cfn_bits_per_signal(int subranges) noexcept {
  int bits = 0;
  while (bits < 31 && (1 << bits) < subranges) {
    ++bits;
  }
  return bits;
}

// Alphabet size M = 2^(D·BL) (THMS: BL(L) = D·⌈log2 G⌉). Throws std::invalid_argument unless
// 1 ≤ D ≤ kMaxSignals, 2 ≤ G ≤ kMaxSubranges and D·BL ≤ kMaxCfnBits.
[[nodiscard]] std::size_t alphabet_size(int signals, int subranges);

// CFN of a level vector (THMS eq. 3, Fig. 4): level of signal d in bits [d·BL, (d+1)·BL).
// Levels must be in [0, G); at most kMaxSignals levels are used. RT-safe.
[[nodiscard]] Symbol cfn_encode(std::span<const int> levels, int subranges) noexcept;
// Level of signal d stored in `symbol` (inverse of cfn_encode). RT-safe.
[[nodiscard]] int cfn_level(Symbol symbol, int signal, int subranges) noexcept;

// Quantiser of one signal into G subranges (levels 0..G−1) separated by G−1 strictly increasing
// thresholds th_1..th_{G−1} (stored 0-based: thresholds()[i] separates level i and i+1), with
// hysteresis δ ≥ 0 (THMS eq. 1-2, generalised to jumps over several thresholds):
//   rise: from level l to the highest g with u > th_g + δ, if that g ≥ l+1;
//   fall: from level l to the lowest level k whose upper threshold satisfies u < th_{k+1} − δ,
//         if that k ≤ l−1;
//   otherwise (u inside a band [th − δ, th + δ] or in the current subrange) the level stays.
// The first (finite) sample sets the plain subrange without hysteresis: the number of thresholds
// with u > th (a value exactly on a threshold belongs to the lower subrange).
class SignalQuantizer {
 public:
  // Default: one subrange, no thresholds, level always 0 (fills the unused slots of the
  // fixed-size quantiser array).
  SignalQuantizer() noexcept = default;
  // Throws std::invalid_argument unless 1 ≤ thresholds.size() ≤ kMaxThresholds, all finite and
  // strictly increasing, and hysteresis is finite and ≥ 0.
  SignalQuantizer(std::span<const double> thresholds, double hysteresis);

  // Next level for sample `u`; the first finite sample after construction/reset() initialises
  // the level with plain_level(u). Non-finite u leaves the level unchanged. RT-safe.
  int update(double u) noexcept;
  // Level that update(u) would give from level `from_level` (THMS eq. 1-2; pure). RT-safe.
  [[nodiscard]] int transition(int from_level, double u) const noexcept;
  // Subrange of u without hysteresis: #{i : u > th_i}. RT-safe.
  [[nodiscard]] int plain_level(double u) const noexcept;

  // Online adaptation: replace the thresholds (same count G−1, finite, strictly increasing) or
  // the hysteresis (finite, ≥ 0). The current level is kept; only future transitions use the new
  // values. Return false and change nothing when the argument is invalid. RT-safe.
  bool set_thresholds(std::span<const double> thresholds) noexcept;
  bool set_hysteresis(double hysteresis) noexcept;

  // Forget the level; the next finite sample initialises it again. RT-safe.
  void reset() noexcept;

  [[nodiscard]] int subranges() const noexcept { return count_ + 1; }
  [[nodiscard]] std::span<const double> thresholds() const noexcept {
    return {thresholds_.data(), static_cast<std::size_t>(count_)};
  }
  [[nodiscard]] double hysteresis() const noexcept { return hysteresis_; }
  [[nodiscard]] int level() const noexcept { return level_; }
  [[nodiscard]] bool initialised() const noexcept { return initialised_; }

  // True when `thresholds` has 1..kMaxThresholds finite, strictly increasing entries. RT-safe.
  [[nodiscard]] static bool valid_thresholds(std::span<const double> thresholds) noexcept;

 private:
  std::array<double, kMaxThresholds> thresholds_{};
  int count_ = 0;  // G − 1
  double hysteresis_ = 0.0;
  int level_ = 0;
  bool initialised_ = false;
};

// Value of FeatureEvent::changed_signal for the initial event (first valid sample).
inline constexpr std::int32_t kInitialEventSignal = -1;

// One emitted observation symbol. Trivially copyable (goes through the shared-memory ring).
struct FeatureEvent {
  Symbol symbol = 0;               // CFN after this change
  std::uint64_t sample_index = 0;  // index of the sample that caused it
  std::int64_t timestamp_ns = 0;   // timestamp of that sample
  // Signal whose level changed (its bits are the only difference to the previous CFN), or
  // kInitialEventSignal for the first event after construction/reset().
  std::int32_t changed_signal = kInitialEventSignal;
  std::int32_t signals = 0;                  // D: number of valid entries in `values`
  std::array<double, kMaxSignals> values{};  // the sample's signal values u_0..u_{D−1}
};
static_assert(std::is_trivially_copyable_v<FeatureEvent>);

// Output of one FeatureExtractor::process call: at most one event per signal.
using FeatureEventBuffer = std::array<FeatureEvent, kMaxSignals>;

// Configuration of one signal's quantiser.
struct SignalQuantizerConfig {
  std::vector<double> thresholds;  // G − 1 strictly increasing thresholds
  double hysteresis = 0.0;         // δ_d ≥ 0
};

// D signals → event-triggered CFN stream [THMS §IV-A1].
class FeatureExtractor {
 public:
  // D = signals.size(). Throws std::invalid_argument unless 1 ≤ D ≤ kMaxSignals,
  // 2 ≤ G ≤ kMaxSubranges, D·⌈log2 G⌉ ≤ kMaxCfnBits, and every signal has G−1 valid thresholds
  // and a valid hysteresis.
  FeatureExtractor(int subranges, std::span<const SignalQuantizerConfig> signals);

  // Quantise one sample (values.size() == D) and write the events it causes to `out`; returns
  // the number of events written (0..D).
  //  - First valid sample after construction/reset(): initialises every level (plain subranges)
  //    and emits the initial CFN as one event with changed_signal = kInitialEventSignal.
  //  - Afterwards: one event per signal whose level changed (THMS: "a new CFN for every changed
  //    signal"), applied in order of increasing signal index, i.e. lowest CFN bits first, so
  //    consecutive CFNs differ in exactly one signal's bits. No change → no event.
  //  - Any non-finite value, or values.size() != D: the whole sample is ignored (no level
  //    changes, no event) and counted in invalid_samples().
  // RT-safe.
  std::size_t process(std::span<const double> values, std::uint64_t sample_index,
                      std::int64_t timestamp_ns, FeatureEventBuffer& out) noexcept;

  // Back to the state after construction (levels uninitialised, invalid_samples() = 0); the
  // current thresholds and hysteresis are kept. RT-safe.
  void reset() noexcept;

  // Online threshold/hysteresis update between samples (see SignalQuantizer). Returns false and
  // changes nothing for an invalid signal index or invalid values. RT-safe.
  bool set_thresholds(int signal, std::span<const double> thresholds) noexcept;
  bool set_hysteresis(int signal, double hysteresis) noexcept;

  // CFN of the current levels (0 before the first valid sample). RT-safe.
  [[nodiscard]] Symbol current_symbol() const noexcept { return symbol_; }
  [[nodiscard]] bool initialised() const noexcept { return initialised_; }
  [[nodiscard]] int level(int signal) const noexcept;
  [[nodiscard]] std::uint64_t invalid_samples() const noexcept { return invalid_samples_; }

  [[nodiscard]] int signals() const noexcept { return signals_; }
  [[nodiscard]] int subranges() const noexcept { return subranges_; }
  [[nodiscard]] int bits_per_signal() const noexcept { return bits_; }
  [[nodiscard]] std::size_t alphabet_size() const noexcept {
    return std::size_t{1} << static_cast<unsigned>(signals_ * bits_);
  }
  // Precondition: 0 ≤ signal < signals().
  [[nodiscard]] const SignalQuantizer& quantizer(int signal) const noexcept {
    return quantizers_[static_cast<std::size_t>(signal)];
  }

 private:
  std::array<SignalQuantizer, kMaxSignals> quantizers_{};
  int signals_ = 0;
  int subranges_ = 0;
  int bits_ = 0;
  Symbol symbol_ = 0;
  bool initialised_ = false;
  std::uint64_t invalid_samples_ = 0;
};

// Statistic of the steady-state deviation from the mean used for the hysteresis: variance
// (THMS §IV-A1 literally, "1.5 times the variance"; unit: signal unit squared) or standard
// deviation (same unit as the signal).
using HysteresisStatistic = config::HysteresisStatistic;

// δ = factor × statistic of (u − mean(u)) over `samples` recorded at steady state. The variance
// is the population variance (divide by n). Not RT-safe. Throws std::invalid_argument for empty
// or non-finite samples and a negative or non-finite factor.
[[nodiscard]] double hysteresis_from_steady_state(std::span<const double> samples,
                                                  HysteresisStatistic statistic, double factor);

// The share of a band the hysteresis may take (hysteresis_within_bands).
inline constexpr double kHysteresisBandShare = 0.5;
// kHysteresisBandShare × the narrowest threshold band of a signal: the lowest level's band
// [signal_min, th_1] and every [th_g, th_g+1]; 0 without thresholds, for a non-finite input or
// an empty band. The largest δ hysteresis_within_bands lets through. RT-safe: the RT cycle bounds
// the δ of every threshold update with it (docs/cycle.md).
[[nodiscard]] double hysteresis_bound(std::span<const double> thresholds,
                                      double signal_min) noexcept;
// δ bounded by kHysteresisBandShare × the narrowest threshold band of the signal: the lowest
// level's band [signal_min, th_1] and every [th_g, th_g+1]. With δ ≥ a band a level can never
// be left downwards (u < th_1 − δ ≤ signal_min, THMS eq. 1) or never be entered (th_g + δ ≥
// th_g+1), and the quantiser moves only on swings of several bands. Not RT-safe (training).
// Throws std::invalid_argument for no thresholds, a non-finite input or δ < 0.
[[nodiscard]] double hysteresis_within_bands(double hysteresis, std::span<const double> thresholds,
                                             double signal_min);

}  // namespace teleassist::classifier

#include "teleassist/classifier_service/feature_extraction.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace teleassist::classifier {

namespace {

[[nodiscard]] Symbol level_mask(int bits) noexcept {
  return (Symbol{1} << static_cast<unsigned>(bits)) - Symbol{1};
}

[[nodiscard]] unsigned bit_offset(int signal, int bits) noexcept {
  return static_cast<unsigned>(signal * bits);
}

}  // namespace

std::size_t alphabet_size(int signals, int subranges) {
  if (signals < 1 || signals > kMaxSignals) {
    throw std::invalid_argument("alphabet_size: number of signals D = " + std::to_string(signals) +
                                " outside [1, " + std::to_string(kMaxSignals) + "]");
  }
  if (subranges < 2 || subranges > kMaxSubranges) {
    throw std::invalid_argument(
        "alphabet_size: number of subranges G = " + std::to_string(subranges) + " outside [2, " +
        std::to_string(kMaxSubranges) + "]");
  }
  const int bits = signals * cfn_bits_per_signal(subranges);
  if (bits > kMaxCfnBits) {
    throw std::invalid_argument("alphabet_size: D·ceil(log2 G) = " + std::to_string(bits) +
                                " bits exceeds the maximum of " + std::to_string(kMaxCfnBits));
  }
  // THMS eq. 3: BL(L) = D·⌈log2 G⌉ bits, so M = 2^BL(L) symbols.
  return std::size_t{1} << static_cast<unsigned>(bits);
}

Symbol cfn_encode(std::span<const int> levels, int subranges) noexcept {
  const int bits = cfn_bits_per_signal(subranges);
  const Symbol mask = level_mask(bits);
  const std::size_t n = std::min(levels.size(), static_cast<std::size_t>(kMaxSignals));
  Symbol symbol = 0;
  for (std::size_t d = 0; d < n; ++d) {
    // THMS Fig. 4: signal d owns the bits [d·BL, (d+1)·BL) of the CFN.
    const auto level = static_cast<Symbol>(levels[d]) & mask;
    symbol |= level << bit_offset(static_cast<int>(d), bits);
  }
  return symbol;
}

int cfn_level(Symbol symbol, int signal, int subranges) noexcept {
  const int bits = cfn_bits_per_signal(subranges);
  if (signal < 0 || signal >= kMaxSignals || bits == 0) {
    return 0;
  }
  return static_cast<int>((symbol >> bit_offset(signal, bits)) & level_mask(bits));
}

// ---------------------------------------------------------------------------------------------
// SignalQuantizer

bool SignalQuantizer::valid_thresholds(std::span<const double> thresholds) noexcept {
  if (thresholds.empty() || thresholds.size() > static_cast<std::size_t>(kMaxThresholds)) {
    return false;
  }
  for (std::size_t i = 0; i < thresholds.size(); ++i) {
    if (!std::isfinite(thresholds[i])) {
      return false;
    }
    // Strictly increasing, so that the subranges are well ordered and non-empty.
    if (i > 0 && !(thresholds[i - 1] < thresholds[i])) {
      return false;
    }
  }
  return true;
}

SignalQuantizer::SignalQuantizer(std::span<const double> thresholds, double hysteresis) {
  if (!valid_thresholds(thresholds)) {
    throw std::invalid_argument("SignalQuantizer: need 1.." + std::to_string(kMaxThresholds) +
                                " finite, strictly increasing thresholds (got " +
                                std::to_string(thresholds.size()) + ")");
  }
  if (!std::isfinite(hysteresis) || hysteresis < 0.0) {
    throw std::invalid_argument("SignalQuantizer: hysteresis must be finite and >= 0 (got " +
                                std::to_string(hysteresis) + ")");
  }
  std::copy(thresholds.begin(), thresholds.end(), thresholds_.begin());
  count_ = static_cast<int>(thresholds.size());
  hysteresis_ = hysteresis;
}

int SignalQuantizer::plain_level(double u) const noexcept {
  int level = 0;
  for (int i = 0; i < count_; ++i) {
    if (u > thresholds_[static_cast<std::size_t>(i)]) {
      ++level;
    }
  }
  return level;
}

int SignalQuantizer::transition(int from_level, double u) const noexcept {
  if (!std::isfinite(u)) {
    return from_level;
  }
  // Thresholds are strictly increasing, so "u > th_i + δ" holds for a prefix of i and
  // "u ≥ th_i − δ" also for a prefix; counting gives the highest/lowest level directly.
  int up = 0;    // highest level g with u > th_g + δ (THMS eq. 2, rising branch)
  int down = 0;  // lowest level k with u < th_{k+1} − δ (THMS eq. 1-2, falling branch)
  for (int i = 0; i < count_; ++i) {
    const double th = thresholds_[static_cast<std::size_t>(i)];
    if (u > th + hysteresis_) {
      ++up;
    }
    if (u >= th - hysteresis_) {
      ++down;
    }
  }
  // With δ ≥ 0, up ≤ down, so at most one branch applies.
  if (up > from_level) {
    return up;  // THMS eq. 2: passed th + δ upwards (possibly several thresholds at once)
  }
  if (down < from_level) {
    return down;  // THMS eq. 1-2: passed th − δ downwards
  }
  return from_level;  // THMS eq. 1: inside the hysteresis band or the current subrange
}

int SignalQuantizer::update(double u) noexcept {
  if (!std::isfinite(u)) {
    return level_;
  }
  if (!initialised_) {
    // No previous level l(t−1) exists, so eq. 1-2 do not apply: take the plain subrange.
    level_ = plain_level(u);
    initialised_ = true;
    return level_;
  }
  level_ = transition(level_, u);
  return level_;
}

bool SignalQuantizer::set_thresholds(std::span<const double> thresholds) noexcept {
  if (thresholds.size() != static_cast<std::size_t>(count_) || !valid_thresholds(thresholds)) {
    return false;
  }
  std::copy(thresholds.begin(), thresholds.end(), thresholds_.begin());
  return true;
}

bool SignalQuantizer::set_hysteresis(double hysteresis) noexcept {
  if (!std::isfinite(hysteresis) || hysteresis < 0.0) {
    return false;
  }
  hysteresis_ = hysteresis;
  return true;
}

void SignalQuantizer::reset() noexcept {
  level_ = 0;
  initialised_ = false;
}

// ---------------------------------------------------------------------------------------------
// FeatureExtractor

FeatureExtractor::FeatureExtractor(int subranges, std::span<const SignalQuantizerConfig> signals) {
  const int d_count = static_cast<int>(std::min<std::size_t>(signals.size(), 1000));
  // alphabet_size validates D, G and the total CFN width.
  (void)classifier::alphabet_size(d_count, subranges);
  for (std::size_t d = 0; d < signals.size(); ++d) {
    const auto& config = signals[d];
    if (config.thresholds.size() != static_cast<std::size_t>(subranges - 1)) {
      throw std::invalid_argument("FeatureExtractor: signal " + std::to_string(d) + " has " +
                                  std::to_string(config.thresholds.size()) +
                                  " thresholds, expected G-1 = " + std::to_string(subranges - 1));
    }
    try {
      quantizers_[d] = SignalQuantizer(config.thresholds, config.hysteresis);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("FeatureExtractor: signal " + std::to_string(d) + ": " +
                                  e.what());
    }
  }
  signals_ = d_count;
  subranges_ = subranges;
  bits_ = cfn_bits_per_signal(subranges);
}

std::size_t FeatureExtractor::process(std::span<const double> values, std::uint64_t sample_index,
                                      std::int64_t timestamp_ns, FeatureEventBuffer& out) noexcept {
  const auto d_count = static_cast<std::size_t>(signals_);
  if (values.size() != d_count) {
    ++invalid_samples_;
    return 0;
  }
  // A non-finite value invalidates the whole sample: no level may move on it, and an event
  // carrying NaN values would poison the classifier and the recorder.
  for (std::size_t d = 0; d < d_count; ++d) {
    if (!std::isfinite(values[d])) {
      ++invalid_samples_;
      return 0;
    }
  }

  FeatureEvent event{};
  event.sample_index = sample_index;
  event.timestamp_ns = timestamp_ns;
  event.signals = signals_;
  std::copy(values.begin(), values.end(), event.values.begin());

  if (!initialised_) {
    // First sample: all D levels appear at once; emit the initial CFN as a single event so the
    // observation sequence starts with the actual state rather than with D partial CFNs.
    Symbol symbol = 0;
    for (std::size_t d = 0; d < d_count; ++d) {
      const int level = quantizers_[d].update(values[d]);
      symbol |= static_cast<Symbol>(level) << bit_offset(static_cast<int>(d), bits_);
    }
    symbol_ = symbol;
    initialised_ = true;
    event.symbol = symbol_;
    event.changed_signal = kInitialEventSignal;
    out[0] = event;
    return 1;
  }

  // THMS §IV-A1: "a new CFN for every changed signal ... the signals affecting the lower bits
  // of the CFN appear first": signal 0 owns the lowest bits, so iterate d = 0, 1, ...
  std::size_t count = 0;
  const Symbol mask = level_mask(bits_);
  for (std::size_t d = 0; d < d_count; ++d) {
    const int before = quantizers_[d].level();
    const int after = quantizers_[d].update(values[d]);
    if (after == before) {
      continue;
    }
    const unsigned shift = bit_offset(static_cast<int>(d), bits_);
    symbol_ = (symbol_ & ~(mask << shift)) | (static_cast<Symbol>(after) << shift);
    event.symbol = symbol_;
    event.changed_signal = static_cast<std::int32_t>(d);
    out[count] = event;
    ++count;
  }
  return count;
}

void FeatureExtractor::reset() noexcept {
  for (auto& quantizer : quantizers_) {
    quantizer.reset();
  }
  symbol_ = 0;
  initialised_ = false;
  invalid_samples_ = 0;
}

bool FeatureExtractor::set_thresholds(int signal, std::span<const double> thresholds) noexcept {
  if (signal < 0 || signal >= signals_) {
    return false;
  }
  return quantizers_[static_cast<std::size_t>(signal)].set_thresholds(thresholds);
}

bool FeatureExtractor::set_hysteresis(int signal, double hysteresis) noexcept {
  if (signal < 0 || signal >= signals_) {
    return false;
  }
  return quantizers_[static_cast<std::size_t>(signal)].set_hysteresis(hysteresis);
}

int FeatureExtractor::level(int signal) const noexcept {
  if (signal < 0 || signal >= signals_) {
    return 0;
  }
  return quantizers_[static_cast<std::size_t>(signal)].level();
}

// ---------------------------------------------------------------------------------------------

double hysteresis_from_steady_state(std::span<const double> samples, HysteresisStatistic statistic,
                                    double factor) {
  if (samples.empty()) {
    throw std::invalid_argument("hysteresis_from_steady_state: no steady-state samples");
  }
  if (!std::isfinite(factor) || factor < 0.0) {
    throw std::invalid_argument("hysteresis_from_steady_state: factor must be finite and >= 0");
  }
  double sum = 0.0;
  for (const double u : samples) {
    if (!std::isfinite(u)) {
      throw std::invalid_argument("hysteresis_from_steady_state: non-finite sample");
    }
    sum += u;
  }
  const auto n = static_cast<double>(samples.size());
  const double mean = sum / n;
  // Two-pass (deviation from the average, THMS §IV-A1), population variance: the statistic
  // describes the recorded noise itself, not an estimate for a larger population.
  double squares = 0.0;
  for (const double u : samples) {
    const double deviation = u - mean;
    squares += deviation * deviation;
  }
  const double variance = squares / n;
  switch (statistic) {
    case HysteresisStatistic::variance:
      return factor * variance;
    case HysteresisStatistic::stddev:
      return factor * std::sqrt(variance);
  }
  throw std::invalid_argument("hysteresis_from_steady_state: unknown statistic");
}

double hysteresis_within_bands(double hysteresis, std::span<const double> thresholds,
                               double signal_min) {
  if (thresholds.empty() || !std::isfinite(hysteresis) || hysteresis < 0.0 ||
      !std::isfinite(signal_min)) {
    throw std::invalid_argument(
        "hysteresis_within_bands: needs thresholds, a finite hysteresis >= 0 and a finite minimum");
  }
  return std::min(hysteresis, hysteresis_bound(thresholds, signal_min));
}

double hysteresis_bound(std::span<const double> thresholds, double signal_min) noexcept {
  if (thresholds.empty() || !std::isfinite(signal_min)) return 0.0;
  double narrowest = thresholds[0] - signal_min;
  for (std::size_t g = 1; g < thresholds.size(); ++g) {
    narrowest = std::min(narrowest, thresholds[g] - thresholds[g - 1]);
  }
  // NaN-safe: a non-finite band gives 0.
  return narrowest > 0.0 && std::isfinite(narrowest) ? kHysteresisBandShare * narrowest : 0.0;
}

}  // namespace teleassist::classifier

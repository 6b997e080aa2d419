// Feature extraction [THMS §IV-A1, eq. 1-3]: hysteresis quantiser, CFN layout, event-triggered
// emission, non-finite input, RT safety (no allocation in the per-sample path).
#include "teleassist/classifier_service/feature_extraction.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <new>
#include <random>
#include <stdexcept>
#include <vector>

#include "alloc_counter.hpp"

// The RT path must not depend on Eigen (so no EIGEN_RUNTIME_NO_MALLOC test is needed for it).
#if defined(EIGEN_WORLD_VERSION)
#error "feature_extraction.hpp must not pull in Eigen"
#endif

namespace teleassist::classifier {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// Thresholds 1, 2, 3 (G = 4) and δ = 0.25: every th ± δ is exactly representable.
SignalQuantizer make_quantizer(double hysteresis = 0.25) {
  const std::array<double, 3> th{1.0, 2.0, 3.0};
  return SignalQuantizer(th, hysteresis);
}

FeatureExtractor make_extractor(int signals, double hysteresis = 0.25) {
  std::vector<SignalQuantizerConfig> config(static_cast<std::size_t>(signals),
                                            SignalQuantizerConfig{{1.0, 2.0, 3.0}, hysteresis});
  return FeatureExtractor(4, config);
}

// Reference for eq. 1-2: apply the single-threshold rule of the paper repeatedly (one level per
// step) until the level is stable. Equivalent to the closed form of SignalQuantizer::transition.
int reference_transition(int level, double u, const std::vector<double>& th, double delta) {
  const int g_max = static_cast<int>(th.size());
  for (;;) {
    if (level < g_max && u > th[static_cast<std::size_t>(level)] + delta) {
      ++level;  // eq. 2: l(t−1) = g, u > th_g + δ → g + 1
    } else if (level > 0 && u < th[static_cast<std::size_t>(level - 1)] - delta) {
      --level;  // eq. 1: l(t−1) = g + 1, u < th_g − δ → g
    } else {
      return level;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// CFN (THMS eq. 3, Fig. 4)

TEST(FeatureCfn, BitsPerSignalIsCeilLog2G) {
  EXPECT_EQ(cfn_bits_per_signal(1), 0);
  EXPECT_EQ(cfn_bits_per_signal(2), 1);
  EXPECT_EQ(cfn_bits_per_signal(3), 2);
  EXPECT_EQ(cfn_bits_per_signal(4), 2);
  EXPECT_EQ(cfn_bits_per_signal(5), 3);
  EXPECT_EQ(cfn_bits_per_signal(8), 3);
  EXPECT_EQ(cfn_bits_per_signal(9), 4);
  EXPECT_EQ(cfn_bits_per_signal(16), 4);
  static_assert(cfn_bits_per_signal(4) == 2);
}

TEST(FeatureCfn, AlphabetSizeIsTwoToTheTotalBits) {
  EXPECT_EQ(alphabet_size(1, 2), 2u);
  EXPECT_EQ(alphabet_size(4, 3), 256u);  // G = 3 still needs 2 bits per signal
  EXPECT_EQ(alphabet_size(4, 4), 256u);
  EXPECT_EQ(alphabet_size(3, 5), 512u);
  EXPECT_EQ(alphabet_size(8, 8), std::size_t{1} << 24);
  EXPECT_THROW((void)alphabet_size(0, 4), std::invalid_argument);
  EXPECT_THROW((void)alphabet_size(9, 2), std::invalid_argument);
  EXPECT_THROW((void)alphabet_size(4, 1), std::invalid_argument);
  EXPECT_THROW((void)alphabet_size(4, 17), std::invalid_argument);
  EXPECT_THROW((void)alphabet_size(7, 16), std::invalid_argument);  // 28 bits > 24
}

TEST(FeatureCfn, SignalDOccupiesBitsDTimesBL) {
  const std::array<int, 4> levels{1, 2, 3, 0};
  // G = 4 → BL = 2: 1·4^0 + 2·4^1 + 3·4^2 + 0·4^3.
  EXPECT_EQ(cfn_encode(levels, 4), 1u | (2u << 2) | (3u << 4) | (0u << 6));
  EXPECT_EQ(cfn_encode(levels, 4), 57u);
  // G = 5 → BL = 3.
  const std::array<int, 2> levels5{4, 1};
  EXPECT_EQ(cfn_encode(levels5, 5), 4u | (1u << 3));
  for (int d = 0; d < 4; ++d) {
    EXPECT_EQ(cfn_level(57u, d, 4), levels[static_cast<std::size_t>(d)]) << "signal " << d;
  }
  EXPECT_EQ(cfn_level(12u, 0, 5), 4);
  EXPECT_EQ(cfn_level(12u, 1, 5), 1);
  // The highest symbol uses exactly D·BL bits.
  const std::array<int, 4> top{3, 3, 3, 3};
  EXPECT_EQ(cfn_encode(top, 4), alphabet_size(4, 4) - 1);
}

TEST(FeatureCfn, ExtractorSymbolMatchesLayout) {
  FeatureExtractor fx = make_extractor(4);
  FeatureEventBuffer out{};
  const std::array<double, 4> u{1.5, 2.5, 3.5, 0.5};  // plain levels 1, 2, 3, 0
  ASSERT_EQ(fx.process(u, 0, 0, out), 1u);
  EXPECT_EQ(out[0].symbol, 57u);
  EXPECT_EQ(fx.current_symbol(), 57u);
  EXPECT_EQ(fx.bits_per_signal(), 2);
  EXPECT_EQ(fx.alphabet_size(), 256u);
  for (int d = 0; d < 4; ++d) {
    EXPECT_EQ(fx.level(d), cfn_level(57u, d, 4));
  }
}

// ---------------------------------------------------------------------------------------------
// Quantiser with hysteresis (THMS eq. 1-2)

struct TruthRow {
  int from;
  double u;
  int expected;
};

TEST(FeatureQuantizer, HysteresisTruthTable) {
  const SignalQuantizer q = make_quantizer(0.25);  // th = {1, 2, 3}, δ = 0.25
  const std::vector<TruthRow> table{
      // from level 0
      {0, 0.5, 0},   // inside subrange 0
      {0, 1.2, 0},   // above th_1 but inside the band: stays (eq. 1)
      {0, 1.25, 0},  // exactly th_1 + δ: not beyond it, stays
      {0, 1.26, 1},  // beyond th_1 + δ: rises (eq. 2)
      {0, 2.2, 1},   // beyond th_1 + δ, inside th_2's band: only one level
      {0, 2.3, 2},   // multi-level jump over two thresholds
      {0, 3.3, 3},   // jump to the top
      {0, 1e9, 3},
      // from level 1
      {1, 1.5, 1},
      {1, 0.8, 1},   // below th_1 but inside the band: stays
      {1, 0.75, 1},  // exactly th_1 − δ: stays
      {1, 0.74, 0},  // below th_1 − δ: falls
      {1, 2.25, 1},  // exactly th_2 + δ: stays
      {1, 2.26, 2},  // rises
      {1, -1.0, 0},  // far below
      {1, 3.26, 3},  // two levels up
      // from level 3
      {3, 2.8, 3},
      {3, 2.75, 3},
      {3, 2.74, 2},
      {3, 1.8, 2},  // below th_3 − δ, inside th_2's band: one level only
      {3, 1.7, 1},  // two levels down
      {3, 0.5, 0},  // multi-level fall to the bottom
      {3, -1e9, 0},
      // from level 2
      {2, 1.76, 2},  // inside th_2's band from above
      {2, 3.2, 2},   // inside th_3's band from below
      {2, 3.3, 3},
      {2, 0.7, 0},
  };
  for (const auto& row : table) {
    EXPECT_EQ(q.transition(row.from, row.u), row.expected)
        << "from level " << row.from << ", u = " << row.u;
  }
}

TEST(FeatureQuantizer, ZeroHysteresisSwitchesStrictlyBeyondThreshold) {
  const SignalQuantizer q = make_quantizer(0.0);
  EXPECT_EQ(q.transition(0, 1.0), 0);  // a value on the threshold never moves the level
  EXPECT_EQ(q.transition(1, 1.0), 1);
  EXPECT_EQ(q.transition(0, std::nextafter(1.0, 2.0)), 1);
  EXPECT_EQ(q.transition(1, std::nextafter(1.0, 0.0)), 0);
}

TEST(FeatureQuantizer, MatchesStepwiseReferenceOnRandomData) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> value(-1.0, 5.0);
  std::uniform_real_distribution<double> hyst(0.0, 0.8);
  const std::vector<double> th{0.5, 1.0, 2.5, 3.0, 4.0};
  for (int trial = 0; trial < 20; ++trial) {
    const double delta = hyst(rng);
    SignalQuantizer q(th, delta);
    int ref = -1;
    for (int t = 0; t < 2000; ++t) {
      const double u = value(rng);
      ref = ref < 0 ? q.plain_level(u) : reference_transition(ref, u, th, delta);
      ASSERT_EQ(q.update(u), ref) << "trial " << trial << " t " << t << " u " << u;
    }
  }
}

TEST(FeatureQuantizer, InitialLevelIsPlainSubrange) {
  SignalQuantizer q = make_quantizer(0.25);
  EXPECT_FALSE(q.initialised());
  EXPECT_EQ(q.update(kNaN), 0);  // non-finite: no initialisation
  EXPECT_FALSE(q.initialised());
  EXPECT_EQ(q.update(1.2), 1);  // inside th_1's band, but without history the plain subrange
  EXPECT_TRUE(q.initialised());
  q.reset();
  EXPECT_EQ(q.update(1.0), 0);  // exactly on a threshold: the lower subrange
  q.reset();
  EXPECT_EQ(q.update(9.0), 3);
  EXPECT_EQ(q.plain_level(-5.0), 0);
  EXPECT_EQ(q.plain_level(2.0), 1);
  EXPECT_EQ(q.plain_level(2.0001), 2);
}

TEST(FeatureQuantizer, NonFiniteKeepsLevel) {
  SignalQuantizer q = make_quantizer();
  q.update(3.5);
  EXPECT_EQ(q.update(kNaN), 3);
  EXPECT_EQ(q.update(-kInf), 3);
  EXPECT_EQ(q.update(kInf), 3);
  EXPECT_EQ(q.transition(2, kNaN), 2);
}

TEST(FeatureQuantizer, NewThresholdsKeepLevelAndApplyToFutureSamples) {
  SignalQuantizer q = make_quantizer(0.25);
  q.update(1.5);
  ASSERT_EQ(q.level(), 1);
  const std::array<double, 3> moved{5.0, 6.0, 7.0};
  ASSERT_TRUE(q.set_thresholds(moved));
  EXPECT_EQ(q.level(), 1);  // kept: the change itself is no transition
  EXPECT_EQ(q.thresholds()[0], 5.0);
  EXPECT_EQ(q.update(4.8), 1);  // inside the new band of th_1 = 5 (4.75 ≤ u)
  EXPECT_EQ(q.update(4.7), 0);  // below the new th_1 − δ
  ASSERT_TRUE(q.set_hysteresis(2.0));
  EXPECT_EQ(q.update(6.5), 0);  // 6.5 < 5 + 2: inside the wider band
  EXPECT_EQ(q.update(7.5), 1);  // > th_1 + δ = 7, but < th_2 + δ = 8
}

TEST(FeatureQuantizer, RejectsInvalidUpdates) {
  SignalQuantizer q = make_quantizer(0.25);
  const std::array<double, 2> too_few{1.0, 2.0};
  const std::array<double, 3> not_increasing{1.0, 1.0, 3.0};
  const std::array<double, 3> nan{1.0, kNaN, 3.0};
  EXPECT_FALSE(q.set_thresholds(too_few));
  EXPECT_FALSE(q.set_thresholds(not_increasing));
  EXPECT_FALSE(q.set_thresholds(nan));
  EXPECT_EQ(q.thresholds()[1], 2.0);
  EXPECT_FALSE(q.set_hysteresis(-0.1));
  EXPECT_FALSE(q.set_hysteresis(kNaN));
  EXPECT_FALSE(q.set_hysteresis(kInf));
  EXPECT_EQ(q.hysteresis(), 0.25);
}

TEST(FeatureQuantizer, ConstructorValidates) {
  const std::array<double, 2> decreasing{2.0, 1.0};
  const std::array<double, 2> ok{1.0, 2.0};
  const std::vector<double> too_many(16, 0.0);
  EXPECT_THROW(SignalQuantizer(std::span<const double>{}, 0.0), std::invalid_argument);
  EXPECT_THROW(SignalQuantizer(decreasing, 0.0), std::invalid_argument);
  EXPECT_THROW(SignalQuantizer(too_many, 0.0), std::invalid_argument);
  EXPECT_THROW(SignalQuantizer(ok, -1.0), std::invalid_argument);
  EXPECT_THROW(SignalQuantizer(ok, kNaN), std::invalid_argument);
  EXPECT_EQ(SignalQuantizer(ok, 0.0).subranges(), 3);
}

// ---------------------------------------------------------------------------------------------
// Event-triggered extraction

TEST(FeatureExtractor, FirstSampleEmitsInitialCfnAsOneEvent) {
  FeatureExtractor fx = make_extractor(3);
  FeatureEventBuffer out{};
  EXPECT_FALSE(fx.initialised());
  const std::array<double, 3> u{0.5, 2.5, 1.5};
  ASSERT_EQ(fx.process(u, 42, 42'000'000, out), 1u);
  EXPECT_TRUE(fx.initialised());
  EXPECT_EQ(out[0].changed_signal, kInitialEventSignal);
  EXPECT_EQ(out[0].symbol, (0u) | (2u << 2) | (1u << 4));
  EXPECT_EQ(out[0].sample_index, 42u);
  EXPECT_EQ(out[0].timestamp_ns, 42'000'000);
  EXPECT_EQ(out[0].signals, 3);
  EXPECT_EQ(out[0].values[0], 0.5);
  EXPECT_EQ(out[0].values[1], 2.5);
  EXPECT_EQ(out[0].values[2], 1.5);
}

TEST(FeatureExtractor, ConstantSignalEmitsNothing) {
  FeatureExtractor fx = make_extractor(4);
  FeatureEventBuffer out{};
  const std::array<double, 4> u{0.3, 1.7, 2.9, 3.3};
  EXPECT_EQ(fx.process(u, 0, 0, out), 1u);
  for (std::uint64_t t = 1; t < 5000; ++t) {
    ASSERT_EQ(fx.process(u, t, 0, out), 0u) << "sample " << t;
  }
}

TEST(FeatureExtractor, HysteresisSuppressesChatteringNearThreshold) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> noise(-0.2, 0.2);  // |noise| < δ = 0.25
  FeatureExtractor with_hysteresis = make_extractor(1, 0.25);
  FeatureExtractor without = make_extractor(1, 0.0);
  FeatureEventBuffer out{};
  std::size_t events_with = 0;
  std::size_t events_without = 0;
  for (std::uint64_t t = 0; t < 5000; ++t) {
    const std::array<double, 1> u{2.0 + noise(rng)};
    events_with += with_hysteresis.process(u, t, 0, out);
    events_without += without.process(u, t, 0, out);
  }
  EXPECT_EQ(events_with, 1u);  // only the initial CFN
  EXPECT_GT(events_without, 1000u);
}

TEST(FeatureExtractor, SimultaneousChangesLowBitsFirst) {
  FeatureExtractor fx = make_extractor(3);
  FeatureEventBuffer out{};
  const std::array<double, 3> start{0.0, 0.0, 0.0};
  ASSERT_EQ(fx.process(start, 0, 100, out), 1u);
  ASSERT_EQ(out[0].symbol, 0u);

  // Signals 0 and 2 change in the same sample: level 0 → 2 and 0 → 3.
  const std::array<double, 3> both{2.5, 0.0, 3.5};
  ASSERT_EQ(fx.process(both, 1, 200, out), 2u);
  EXPECT_EQ(out[0].changed_signal, 0);
  EXPECT_EQ(out[0].symbol, 2u);  // intermediate CFN: only signal 0 applied
  EXPECT_EQ(out[1].changed_signal, 2);
  EXPECT_EQ(out[1].symbol, 2u | (3u << 4));
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(out[i].sample_index, 1u);
    EXPECT_EQ(out[i].timestamp_ns, 200);
    EXPECT_EQ(out[i].values[0], 2.5);
    EXPECT_EQ(out[i].values[2], 3.5);
  }
  EXPECT_EQ(fx.current_symbol(), 2u | (3u << 4));

  // All three change at once (down, up, down).
  const std::array<double, 3> all{0.0, 1.5, 0.5};
  ASSERT_EQ(fx.process(all, 2, 300, out), 3u);
  const std::array<Symbol, 3> expected{
      0u | (0u << 2) | (3u << 4),  // signal 0: 2 → 0
      0u | (1u << 2) | (3u << 4),  // signal 1: 0 → 1
      0u | (1u << 2) | (0u << 4),  // signal 2: 3 → 0
  };
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(out[i].changed_signal, static_cast<std::int32_t>(i));
    EXPECT_EQ(out[i].symbol, expected[i]) << "event " << i;
  }
}

TEST(FeatureExtractor, ConsecutiveCfnsDifferInExactlyOneSignal) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> step(0.0, 0.3);
  FeatureExtractor fx = make_extractor(4, 0.1);
  FeatureEventBuffer out{};
  std::array<double, 4> u{2.0, 2.0, 2.0, 2.0};
  Symbol previous = 0;
  bool have_previous = false;
  std::size_t events = 0;
  for (std::uint64_t t = 0; t < 20000; ++t) {
    for (double& v : u) {
      v = std::clamp(v + step(rng), -0.5, 4.5);
    }
    const std::size_t n = fx.process(u, t, 0, out);
    for (std::size_t i = 0; i < n; ++i) {
      const FeatureEvent& e = out[i];
      if (have_previous) {
        ASSERT_GE(e.changed_signal, 0);
        int differing = 0;
        for (int d = 0; d < 4; ++d) {
          if (cfn_level(e.symbol, d, 4) != cfn_level(previous, d, 4)) {
            ++differing;
            EXPECT_EQ(d, e.changed_signal);
          }
        }
        ASSERT_EQ(differing, 1) << "sample " << t;
      }
      if (i > 0) {
        EXPECT_GT(e.changed_signal, out[i - 1].changed_signal);  // low bits first
      }
      previous = e.symbol;
      have_previous = true;
      ++events;
    }
    std::array<int, 4> levels{};
    for (int d = 0; d < 4; ++d) {
      levels[static_cast<std::size_t>(d)] = fx.level(d);
    }
    ASSERT_EQ(fx.current_symbol(), cfn_encode(levels, 4));
  }
  EXPECT_GT(events, 1000u);
}

TEST(FeatureExtractor, NonFiniteInputIsCountedAndIgnored) {
  FeatureExtractor fx = make_extractor(2);
  FeatureEventBuffer out{};
  const std::array<double, 2> nan_first{kNaN, 0.0};
  EXPECT_EQ(fx.process(nan_first, 0, 0, out), 0u);
  EXPECT_FALSE(fx.initialised());  // the first *valid* sample initialises
  EXPECT_EQ(fx.invalid_samples(), 1u);

  const std::array<double, 2> start{0.5, 0.5};
  ASSERT_EQ(fx.process(start, 1, 0, out), 1u);
  // Signal 1 would change, but signal 0 is NaN: the whole sample is ignored.
  const std::array<double, 2> mixed{kNaN, 3.5};
  EXPECT_EQ(fx.process(mixed, 2, 0, out), 0u);
  const std::array<double, 2> inf{3.5, kInf};
  EXPECT_EQ(fx.process(inf, 3, 0, out), 0u);
  const std::array<double, 2> minus_inf{-kInf, 3.5};
  EXPECT_EQ(fx.process(minus_inf, 4, 0, out), 0u);
  const std::array<double, 3> wrong_size{0.5, 0.5, 0.5};
  EXPECT_EQ(fx.process(wrong_size, 5, 0, out), 0u);
  EXPECT_EQ(fx.invalid_samples(), 5u);
  EXPECT_EQ(fx.level(0), 0);
  EXPECT_EQ(fx.level(1), 0);
  EXPECT_EQ(fx.current_symbol(), 0u);

  const std::array<double, 2> valid{0.5, 3.5};
  ASSERT_EQ(fx.process(valid, 6, 0, out), 1u);
  EXPECT_EQ(out[0].changed_signal, 1);
  EXPECT_EQ(out[0].symbol, 3u << 2);
}

TEST(FeatureExtractor, ResetRestartsWithInitialEvent) {
  FeatureExtractor fx = make_extractor(2);
  FeatureEventBuffer out{};
  const std::array<double, 2> a{3.5, 3.5};
  const std::array<double, 2> nan{kNaN, 0.0};
  fx.process(a, 0, 0, out);
  fx.process(nan, 1, 0, out);
  const std::array<double, 2> moved{1.0, 2.0};  // plain levels 0 (on th_1) and 1
  ASSERT_TRUE(fx.set_hysteresis(0, 0.5));
  fx.reset();
  EXPECT_FALSE(fx.initialised());
  EXPECT_EQ(fx.invalid_samples(), 0u);
  EXPECT_EQ(fx.current_symbol(), 0u);
  EXPECT_EQ(fx.quantizer(0).hysteresis(), 0.5);  // configuration survives reset
  ASSERT_EQ(fx.process(moved, 2, 0, out), 1u);
  EXPECT_EQ(out[0].changed_signal, kInitialEventSignal);
  EXPECT_EQ(out[0].symbol, 0u | (1u << 2));
}

TEST(FeatureExtractor, OnlineThresholdUpdateKeepsLevels) {
  FeatureExtractor fx = make_extractor(2);
  FeatureEventBuffer out{};
  const std::array<double, 2> u{1.5, 1.5};
  fx.process(u, 0, 0, out);
  const std::array<double, 3> shifted{1.6, 2.0, 3.0};
  ASSERT_TRUE(fx.set_thresholds(1, shifted));
  EXPECT_EQ(fx.level(1), 1);                // no event and no level change from the update itself
  EXPECT_EQ(fx.process(u, 1, 0, out), 0u);  // 1.5 is inside the new band [1.35, 1.85]
  const std::array<double, 2> lower{1.5, 1.3};
  ASSERT_EQ(fx.process(lower, 2, 0, out), 1u);  // 1.3 < 1.6 − 0.25
  EXPECT_EQ(out[0].changed_signal, 1);
  EXPECT_EQ(fx.level(1), 0);

  const std::array<double, 2> two{1.0, 2.0};
  EXPECT_FALSE(fx.set_thresholds(1, two));
  EXPECT_FALSE(fx.set_thresholds(2, shifted));
  EXPECT_FALSE(fx.set_thresholds(-1, shifted));
  EXPECT_FALSE(fx.set_hysteresis(5, 0.1));
  EXPECT_FALSE(fx.set_hysteresis(0, -0.1));
}

TEST(FeatureExtractor, ConstructorValidates) {
  const SignalQuantizerConfig three{{1.0, 2.0, 3.0}, 0.1};
  const std::vector<SignalQuantizerConfig> none;
  const std::vector<SignalQuantizerConfig> nine(9, three);
  const std::vector<SignalQuantizerConfig> four(4, three);
  EXPECT_THROW(FeatureExtractor(4, none), std::invalid_argument);
  EXPECT_THROW(FeatureExtractor(4, nine), std::invalid_argument);
  EXPECT_THROW(FeatureExtractor(5, four), std::invalid_argument);  // 3 thresholds, G−1 = 4
  EXPECT_THROW(FeatureExtractor(1, four), std::invalid_argument);
  const std::vector<SignalQuantizerConfig> wide(
      7, SignalQuantizerConfig{
             std::vector<double>{1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15}, 0.0});
  EXPECT_THROW(FeatureExtractor(16, wide), std::invalid_argument);  // 7·4 = 28 bits > 24
  std::vector<SignalQuantizerConfig> bad = four;
  bad[2].hysteresis = -1.0;
  EXPECT_THROW(FeatureExtractor(4, bad), std::invalid_argument);
  bad = four;
  bad[1].thresholds = {1.0, 3.0, 2.0};
  EXPECT_THROW(FeatureExtractor(4, bad), std::invalid_argument);
  const std::vector<SignalQuantizerConfig> eight(8, three);
  EXPECT_NO_THROW(FeatureExtractor(4, eight));  // 8 · 2 = 16 bits
}

// ---------------------------------------------------------------------------------------------
// Hysteresis from steady-state statistics

TEST(FeatureHysteresis, FactorTimesVarianceOrStddev) {
  const std::vector<double> samples{1.0, 2.0, 3.0, 4.0};  // mean 2.5, population variance 1.25
  EXPECT_DOUBLE_EQ(hysteresis_from_steady_state(samples, HysteresisStatistic::variance, 1.5),
                   1.875);
  EXPECT_DOUBLE_EQ(hysteresis_from_steady_state(samples, HysteresisStatistic::stddev, 1.5),
                   1.5 * std::sqrt(1.25));
  const std::vector<double> constant(100, 7.0);
  EXPECT_EQ(hysteresis_from_steady_state(constant, HysteresisStatistic::variance, 1.5), 0.0);
  // Deviation from the average: an offset does not matter.
  std::vector<double> shifted = samples;
  for (double& v : shifted) {
    v += 1e6;
  }
  EXPECT_NEAR(hysteresis_from_steady_state(shifted, HysteresisStatistic::variance, 1.5), 1.875,
              1e-9);
}

TEST(FeatureHysteresis, RejectsInvalidInput) {
  const std::vector<double> empty;
  const std::vector<double> nan{1.0, kNaN};
  const std::vector<double> ok{1.0, 2.0};
  EXPECT_THROW((void)hysteresis_from_steady_state(empty, HysteresisStatistic::variance, 1.5),
               std::invalid_argument);
  EXPECT_THROW((void)hysteresis_from_steady_state(nan, HysteresisStatistic::variance, 1.5),
               std::invalid_argument);
  EXPECT_THROW((void)hysteresis_from_steady_state(ok, HysteresisStatistic::stddev, -1.0),
               std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// RT safety

TEST(FeatureHysteresis, IsBoundedToHalfTheNarrowestBand) {
  const std::vector<double> th = {6.5, 20.0, 30.0};
  // Bands: [0, 6.5], [6.5, 20], [20, 30] → at most 3.25.
  EXPECT_EQ(hysteresis_within_bands(6.6, th, 0.0), 3.25);
  EXPECT_EQ(hysteresis_within_bands(1.0, th, 0.0), 1.0);
  EXPECT_EQ(hysteresis_within_bands(9.0, th, 5.0), 0.75);  // lowest band [5, 6.5]
  EXPECT_EQ(hysteresis_within_bands(9.0, std::vector<double>{1.0, 1.5}, 0.0), 0.25);
  // With the bounded δ a level is left again downwards: 6.6 > th_1 never came back to 0.
  SignalQuantizer bounded(th, hysteresis_within_bands(6.6, th, 0.0));
  EXPECT_EQ(bounded.update(12.0), 1);
  EXPECT_EQ(bounded.update(2.0), 0);
  EXPECT_THROW((void)hysteresis_within_bands(1.0, std::vector<double>{}, 0.0),
               std::invalid_argument);
  EXPECT_THROW((void)hysteresis_within_bands(-1.0, th, 0.0), std::invalid_argument);
}

TEST(FeatureRtSafety, AllocationCounterCountsAllocations) {
  // Positive control: the counter must see an allocation inside an armed scope, otherwise a
  // zero count below would prove nothing.
  std::size_t counted = 0;
  {
    test::AllocationCounter counter;
    void* p = ::operator new(64);  // an explicit call cannot be elided, unlike a new-expression
    ::operator delete(p);
    std::vector<double>* volatile v = new std::vector<double>(100, 1.0);
    delete v;
    counted = counter.count();
  }
  EXPECT_GE(counted, 3u);
}

TEST(FeatureRtSafety, PerSampleCallsDoNotAllocate) {
  constexpr std::size_t kSamples = 100000;
  constexpr std::size_t kSignals = 4;
  std::mt19937_64 rng(2024);
  std::normal_distribution<double> step(0.0, 0.2);
  std::vector<double> values(kSamples * kSignals);
  std::array<double, kSignals> u{2.0, 2.0, 2.0, 2.0};
  for (std::size_t t = 0; t < kSamples; ++t) {
    for (std::size_t d = 0; d < kSignals; ++d) {
      u[d] = std::clamp(u[d] + step(rng), -1.0, 5.0);
      values[t * kSignals + d] = (t % 997 == 0 && d == 1) ? kNaN : u[d];
    }
  }
  FeatureExtractor fx = make_extractor(static_cast<int>(kSignals), 0.1);
  FeatureEventBuffer out{};
  const std::array<std::array<double, 3>, 2> threshold_sets{{{1.0, 2.0, 3.0}, {0.9, 2.1, 3.2}}};

  std::size_t allocations = 0;
  std::size_t events = 0;
  {
    test::AllocationCounter counter;
    for (std::size_t t = 0; t < kSamples; ++t) {
      const std::span<const double> sample(values.data() + t * kSignals, kSignals);
      events += fx.process(sample, t, static_cast<std::int64_t>(t) * 1'000'000, out);
      if (t % 1000 == 500) {
        const auto& th = threshold_sets[(t / 1000) % 2];
        for (int d = 0; d < static_cast<int>(kSignals); ++d) {
          (void)fx.set_thresholds(d, th);
          (void)fx.set_hysteresis(d, (t / 1000) % 2 == 0 ? 0.1 : 0.15);
        }
      }
      if (t == kSamples / 2) {
        fx.reset();
      }
    }
    allocations = counter.count();
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_GT(events, 1000u);  // the loop really exercised the event path
  EXPECT_GT(fx.invalid_samples(), 0u);
}

}  // namespace
}  // namespace teleassist::classifier

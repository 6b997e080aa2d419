#include "teleassist/classifier_service/window_scoring.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

namespace teleassist::classifier {
namespace {
constexpr double kNegInf = -std::numeric_limits<double>::infinity();
// Largest spread of entries within one stored product or vector, and within one M(o), before a
// window is rescored exactly (see WindowProductAlgebra::ScaledMatrix::lossy). Chosen so that a
// product of two in-range entries (≥ 2^-1000) is still a normal double, never flushed to zero.
constexpr double kProductSpread = 0x1p-500;
constexpr double kElementSpread = 0x1p-400;
constexpr double kSmallestTrustedP = 0x1p-900;

std::size_t idx(int i) noexcept {
  return static_cast<std::size_t>(i);
}

// The e of x = f·2^e with f in [0.5, 1) (std::frexp), read from the bits of a normal double
// (IEEE 754 binary64: 11-bit exponent biased by 1023); std::frexp for the rest. frexp and
// ldexp are library calls, and they were a tenth of the incremental scorer's time.
int binary_exponent(double x) noexcept {
  const auto biased = static_cast<int>((std::bit_cast<std::uint64_t>(x) >> 52) & 0x7ffU);
  if (biased == 0 || biased == 0x7ff) {
    int e = 0;
    std::frexp(x, &e);
    return e;
  }
  return biased - 1022;
}

// 2^e, exactly (std::ldexp(1.0, e)); built from the bits when 2^e is a normal double.
double power_of_two(int e) noexcept {
  if (e < -1022 || e > 1023) {
    return std::ldexp(1.0, e);
  }
  return std::bit_cast<double>(static_cast<std::uint64_t>(e + 1023) << 52);
}

// The matrix kernels and the normalisation run once per symbol and model many times over:
// cloned for x86-64-v3 (AVX2, FMA) and picked at load time when the CPU has it; the default
// clone is what the build targets. Both give the same values up to rounding of a fused
// multiply-add, far inside the tolerance of the scores (hmm_test, ghmm_crosscheck_test).
// Not under a sanitizer: the ifunc resolver runs during relocation, before the sanitizer's
// runtime is initialised, and its instrumentation crashed the TSan build at load time.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && \
    !defined(__SANITIZE_THREAD__) && !defined(__SANITIZE_ADDRESS__)
#define TELEASSIST_HOT_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define TELEASSIST_HOT_CLONES
#endif
}  // namespace

std::array<int, kWindowsPerModel> window_lengths(const WindowStatistics& w) noexcept {
  // THMS eq. 12: short, normal and long window around the median training length.
  // Clamped before the conversion, so no statistics can overflow the int.
  const auto len = [](double l) { return static_cast<int>(std::lround(std::clamp(l, 1.0, 1e9))); };
  return {len(w.median - w.stddev), len(w.median), len(w.median + w.stddev)};
}

void select_best_window(ModelScore& s, ScoreMode mode) noexcept {
  s.score = kNegInf;
  s.best_window = 0;
  for (int w = 0; w < kWindowsPerModel; ++w) {
    const int symbols = s.window_symbols[idx(w)];
    if (symbols == 0) {
      continue;
    }
    const double ll = s.window_log_likelihood[idx(w)];
    const double score = mode == ScoreMode::raw ? ll : ll / static_cast<double>(symbols);
    if (score > s.score) {
      s.score = score;
      s.best_window = w;
    }
  }
}

ModelScore score_windows_from_scratch(const DiscreteHmm& hmm,
                                      const std::array<int, kWindowsPerModel>& lengths,
                                      std::span<const Symbol> history, ScoreMode mode,
                                      ForwardWorkspace& ws) noexcept {
  ModelScore s;
  for (int w = 0; w < kWindowsPerModel; ++w) {
    const auto symbols = std::min(history.size(), static_cast<std::size_t>(lengths[idx(w)]));
    s.window_symbols[idx(w)] = static_cast<int>(symbols);
    s.window_log_likelihood[idx(w)] =
        log_likelihood(hmm, history.subspan(history.size() - symbols), ws);
  }
  select_best_window(s, mode);
  return s;
}

namespace {

// Four doubles as one value (GCC/Clang vector extension), loaded and stored unaligned with
// memcpy in place (a function returning one would change the ABI between the clones, -Wpsabi).
using Lanes4 = double __attribute__((vector_size(4 * sizeof(double))));

// N x N kernels; kN > 0 fixes the size at compile time (unrolled, accumulators in registers),
// kN == 0 uses the runtime n. Operands never alias.
template <int kN>
struct FixedKernels {
  static int size(int n) noexcept { return kN > 0 ? kN : n; }
  // out = A·diag(b)
  TELEASSIST_HOT_CLONES static void element(const double* __restrict a, const double* __restrict b,
                                            double* __restrict out, int n_runtime) noexcept {
    const int n = size(n_runtime);
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) {
        out[i * n + j] = a[i * n + j] * b[j];
      }
    }
  }
  // Row i of out = (Σ_k c_k · rhs row k) ∘ scale, with c_k = lhs(i, k) · weight_k.
  static void row_combination(const double* __restrict lhs_row, const double* __restrict weight,
                              const double* __restrict rhs, const double* __restrict scale,
                              double* __restrict out_row, int n) noexcept {
    if constexpr (kN > 0) {
      // Columns in blocks of four lanes (one AVX2 register, two SSE2 ones) plus a scalar tail:
      // the compiler does not vectorise the unrolled 5-wide rows by itself at -O2.
      constexpr int kBlocks = kN / 4;
      constexpr int kTail = kN - 4 * kBlocks;
      std::array<Lanes4, static_cast<std::size_t>(kBlocks)> block{};
      std::array<double, static_cast<std::size_t>(kTail)> tail{};
      for (int k = 0; k < kN; ++k) {
        const double c = weight != nullptr ? lhs_row[k] * weight[k] : lhs_row[k];
        const double* row = rhs + k * kN;
        for (int b = 0; b < kBlocks; ++b) {
          Lanes4 r;
          std::memcpy(&r, row + 4 * b, sizeof r);
          block[static_cast<std::size_t>(b)] += c * r;
        }
        for (int t = 0; t < kTail; ++t) {
          tail[static_cast<std::size_t>(t)] += c * row[4 * kBlocks + t];
        }
      }
      for (int b = 0; b < kBlocks; ++b) {
        Lanes4 v = block[static_cast<std::size_t>(b)];
        if (scale != nullptr) {
          Lanes4 f;
          std::memcpy(&f, scale + 4 * b, sizeof f);
          v *= f;
        }
        std::memcpy(out_row + 4 * b, &v, sizeof v);
      }
      for (int t = 0; t < kTail; ++t) {
        const int j = 4 * kBlocks + t;
        out_row[j] = scale != nullptr ? tail[static_cast<std::size_t>(t)] * scale[j]
                                      : tail[static_cast<std::size_t>(t)];
      }
    } else {
      for (int j = 0; j < n; ++j) {
        out_row[j] = 0.0;
      }
      for (int k = 0; k < n; ++k) {
        const double c = weight != nullptr ? lhs_row[k] * weight[k] : lhs_row[k];
        for (int j = 0; j < n; ++j) {
          out_row[j] += c * rhs[k * n + j];
        }
      }
      if (scale != nullptr) {
        for (int j = 0; j < n; ++j) {
          out_row[j] *= scale[j];
        }
      }
    }
  }
  // out = acc·A·diag(b)
  TELEASSIST_HOT_CLONES static void right(const double* __restrict acc, const double* __restrict a,
                                          const double* __restrict b, double* __restrict out,
                                          int n_runtime) noexcept {
    const int n = size(n_runtime);
    for (int i = 0; i < n; ++i) {
      const std::ptrdiff_t row = static_cast<std::ptrdiff_t>(i) * n;
      row_combination(acc + row, nullptr, a, b, out + row, n);
    }
  }
  TELEASSIST_HOT_CLONES static void extremes(const double* __restrict m, double& largest,
                                             double& smallest, int n_runtime) noexcept {
    const int count = size(n_runtime) * size(n_runtime);
    const int blocks = kN > 0 ? count / 4 : 0;
    constexpr double kInf = std::numeric_limits<double>::infinity();
    const Lanes4 zero{};
    const Lanes4 none{kInf, kInf, kInf, kInf};
    Lanes4 high{};
    Lanes4 low = none;
    for (int b = 0; b < blocks; ++b) {
      Lanes4 v;
      std::memcpy(&v, m + 4 * b, sizeof v);
      high = v > high ? v : high;
      const Lanes4 non_zero = v > zero ? v : none;
      low = non_zero < low ? non_zero : low;
    }
    // Values, not std::max's references: those kept the reduction in memory.
    const auto larger = [](double x, double y) noexcept { return y > x ? y : x; };
    const auto smaller = [](double x, double y) noexcept { return y < x ? y : x; };
    double hi = larger(larger(high[0], high[1]), larger(high[2], high[3]));
    double lo = smaller(smaller(low[0], low[1]), smaller(low[2], low[3]));
    for (int i = 4 * blocks; i < count; ++i) {
      const double v = m[i];
      hi = larger(hi, v);
      lo = v > 0.0 ? smaller(lo, v) : lo;
    }
    largest = hi;
    smallest = lo;
  }
  TELEASSIST_HOT_CLONES static void scale(double* __restrict m, double factor,
                                          int n_runtime) noexcept {
    const int count = size(n_runtime) * size(n_runtime);
    for (int i = 0; i < count; ++i) {
      m[i] *= factor;
    }
  }
  TELEASSIST_HOT_CLONES static void times_vector(const double* __restrict m,
                                                 const double* __restrict u, double* __restrict out,
                                                 int n_runtime) noexcept {
    const int n = size(n_runtime);
    for (int i = 0; i < n; ++i) {
      double sum = 0.0;
      if (u != nullptr) {
        for (int j = 0; j < n; ++j) {
          sum += m[i * n + j] * u[j];
        }
      } else {
        for (int j = 0; j < n; ++j) {
          sum += m[i * n + j];
        }
      }
      out[i] = sum;
    }
  }
  // out = A·diag(b)·rhs
  TELEASSIST_HOT_CLONES static void left(const double* __restrict a, const double* __restrict b,
                                         const double* __restrict rhs, double* __restrict out,
                                         int n_runtime) noexcept {
    const int n = size(n_runtime);
    for (int i = 0; i < n; ++i) {
      const std::ptrdiff_t row = static_cast<std::ptrdiff_t>(i) * n;
      row_combination(a + row, b, rhs, nullptr, out + row, n);
    }
  }
};

}  // namespace

namespace detail {

WindowProductAlgebra::WindowProductAlgebra(const DiscreteHmm& hmm, int max_window)
    : n_(hmm.states()),
      m_(hmm.symbols()),
      hmm_(hmm),
      exact_(hmm.states(), std::max(max_window, 1)),
      window_(idx(std::max(max_window, 1))) {
  if (n_ < 1 || hmm.transition.rows() != n_ || hmm.transition.cols() != n_ ||
      hmm.emission.rows() != n_) {
    throw std::invalid_argument("inconsistent HMM dimensions");
  }
  switch (n_) {
#define TELEASSIST_FIXED_KERNELS(N)                                         \
  case N:                                                                   \
    kernels_ = {&FixedKernels<N>::element, &FixedKernels<N>::right,         \
                &FixedKernels<N>::left,    &FixedKernels<N>::extremes,      \
                &FixedKernels<N>::scale,   &FixedKernels<N>::times_vector}; \
    break;
    TELEASSIST_FIXED_KERNELS(1)
    TELEASSIST_FIXED_KERNELS(2)
    TELEASSIST_FIXED_KERNELS(3)
    TELEASSIST_FIXED_KERNELS(4)
    TELEASSIST_FIXED_KERNELS(5)
    TELEASSIST_FIXED_KERNELS(6)
    TELEASSIST_FIXED_KERNELS(7)
    TELEASSIST_FIXED_KERNELS(8)
#undef TELEASSIST_FIXED_KERNELS
    default:
      kernels_ = {&FixedKernels<0>::element, &FixedKernels<0>::right,
                  &FixedKernels<0>::left,    &FixedKernels<0>::extremes,
                  &FixedKernels<0>::scale,   &FixedKernels<0>::times_vector};
  }
  initial_.assign(hmm.initial.data(), hmm.initial.data() + n_);
  transition_.resize(matrix_size());
  for (int i = 0; i < n_; ++i) {
    for (int j = 0; j < n_; ++j) {
      transition_[idx(i * n_ + j)] = hmm.transition(i, j);
    }
  }
  emission_t_.assign((idx(m_) + 1) * idx(n_), 0.0);
  for (int k = 0; k < m_; ++k) {
    for (int j = 0; j < n_; ++j) {
      emission_t_[idx(k * n_ + j)] = hmm.emission(j, k);
    }
  }
  scratch_.assign(matrix_size(), 0.0);
  // A product can only flush an entry to zero unseen if one step spans more than 2^1074 − 2^500;
  // with every M(o) within 2^400 and stored products within 2^500 (else `lossy`) it cannot.
  extreme_symbol_.assign(idx(m_) + 1, false);
  for (int k = 0; k < m_; ++k) {
    double largest = 0.0;
    double smallest = std::numeric_limits<double>::infinity();
    for (int i = 0; i < n_; ++i) {
      for (int j = 0; j < n_; ++j) {
        const double v = hmm.transition(i, j) * hmm.emission(j, k);
        largest = std::max(largest, v);
        smallest = v > 0.0 ? std::min(smallest, v) : smallest;
      }
    }
    extreme_symbol_[idx(k)] = largest > 0.0 && smallest < largest * kElementSpread;
  }
}

double WindowProductAlgebra::exact_log_likelihood(int count) const noexcept {
  return log_likelihood(hmm_, std::span<const Symbol>(window_.data(), idx(count)), exact_);
}

std::size_t WindowProductAlgebra::matrix_size() const noexcept {
  return idx(n_) * idx(n_);
}

bool WindowProductAlgebra::extreme(Symbol symbol) const noexcept {
  return extreme_symbol_[symbol < static_cast<Symbol>(m_) ? symbol : idx(m_)];
}

const double* WindowProductAlgebra::emission_row(Symbol symbol) const noexcept {
  // A symbol outside the alphabet has probability 0 under every state (the zero last row).
  const std::size_t row = symbol < static_cast<Symbol>(m_) ? symbol : idx(m_);
  return emission_t_.data() + row * idx(n_);
}

void WindowProductAlgebra::normalise(ScaledMatrix& m) const noexcept {
  double largest = 0.0;
  double smallest = 0.0;  // smallest non-zero entry
  kernels_.extremes(m.m, largest, smallest, n_);
  if (largest == 0.0) {
    m.zero = true;  // an impossible subsequence: stays impossible in every product
    return;
  }
  m.lossy = m.lossy || smallest < largest * kProductSpread;
  const int exponent = binary_exponent(largest);
  kernels_.scale(m.m, power_of_two(-exponent), n_);  // exact: a power of two
  m.exponent += exponent;
}

void WindowProductAlgebra::set_element(ScaledMatrix& dst, Symbol symbol) const noexcept {
  kernels_.element(transition_.data(), emission_row(symbol), dst.m, n_);
  dst.exponent = 0;
  dst.zero = false;
  dst.lossy = extreme(symbol);
  normalise(dst);
}

void WindowProductAlgebra::multiply_right(ScaledMatrix& acc, Symbol symbol) noexcept {
  if (acc.zero) {
    return;
  }
  acc.lossy = acc.lossy || extreme(symbol);
  kernels_.right(acc.m, transition_.data(), emission_row(symbol), scratch_.data(), n_);
  std::copy(scratch_.begin(), scratch_.end(), acc.m);
  normalise(acc);
}

void WindowProductAlgebra::multiply_left(Symbol symbol, const ScaledMatrix& rhs,
                                         ScaledMatrix& dst) const noexcept {
  dst.exponent = rhs.exponent;
  dst.zero = rhs.zero;
  dst.lossy = rhs.lossy || extreme(symbol);
  if (rhs.zero) {
    return;
  }
  kernels_.left(transition_.data(), emission_row(symbol), rhs.m, dst.m, n_);
  normalise(dst);
}

namespace {
// Scales v (n entries) so that its largest entry is in [0.5, 1), adding the power of two to
// `exponent`. False when the entries spread over more than kProductSpread (small ones would
// lose precision in what follows) — the caller then rescores exactly.
bool normalise_vector(double* v, int n, std::int64_t& exponent) noexcept {
  double largest = 0.0;
  double smallest = std::numeric_limits<double>::infinity();  // smallest non-zero entry
  for (int i = 0; i < n; ++i) {
    const double x = v[i];
    largest = x > largest ? x : largest;
    smallest = x > 0.0 && x < smallest ? x : smallest;
  }
  if (largest == 0.0) {
    return true;
  }
  const int e = binary_exponent(largest);
  const double factor = power_of_two(-e);
  for (int i = 0; i < n; ++i) {
    v[i] *= factor;
  }
  exponent += e;
  // The scaled smallest entry, exactly as the loop above computed it (a power-of-two factor).
  return !(smallest * factor < kProductSpread);
}
}  // namespace

bool WindowProductAlgebra::back_times_ones(const ScaledMatrix* back, double* u,
                                           std::int64_t& exponent, bool& lossy) const noexcept {
  lossy = false;
  if (back == nullptr) {
    std::fill(u, u + n_, 1.0);
    return true;
  }
  if (back->zero) {
    return false;
  }
  kernels_.times_vector(back->m, nullptr, u, n_);
  exponent += back->exponent;
  lossy = !normalise_vector(u, n_, exponent);
  return true;
}

double WindowProductAlgebra::window_log_likelihood(Symbol first, const ScaledMatrix* front,
                                                   const double* u, std::int64_t exponent,
                                                   double* scratch) const noexcept {
  if (front != nullptr && front->zero) {
    return kNegInf;
  }
  // u comes normalised from back_times_ones; normalising w as well keeps p = (π∘b)ᵀ·S·u from
  // underflowing even when S and B each use most of the double range, and a spread beyond
  // kProductSpread asks for the exact recursion.
  const double* uu = u;
  double* w = scratch;
  if (front != nullptr) {
    kernels_.times_vector(front->m, uu, w, n_);
    exponent += front->exponent;
    if (!normalise_vector(w, n_, exponent)) {
      return std::numeric_limits<double>::quiet_NaN();
    }
  }
  const double* weights = front != nullptr ? w : uu;
  const double* b = emission_row(first);
  double p = 0.0;
  for (int i = 0; i < n_; ++i) {
    p += initial_[idx(i)] * b[i] * weights[i];
  }
  if (p <= 0.0) {
    return kNegInf;
  }
  if (p < kSmallestTrustedP) {
    return std::numeric_limits<double>::quiet_NaN();  // π∘b may have met an underflowed w_i
  }
  return std::log(p) + static_cast<double>(exponent) * std::numbers::ln2;
}

}  // namespace detail

SlidingWindowLikelihood::SlidingWindowLikelihood(const DiscreteHmm& hmm, int window_length)
    : algebra_(hmm, window_length), window_length_(window_length) {
  if (window_length < 1) {
    throw std::invalid_argument("window length must be at least 1, got " +
                                std::to_string(window_length));
  }
  const std::size_t nn = algebra_.matrix_size();
  ring_.assign(idx(window_length) + 1, 0);
  front_storage_.assign(idx(window_length) * nn, 0.0);
  front_.resize(idx(window_length));
  for (int i = 0; i < window_length; ++i) {
    front_[idx(i)].m = front_storage_.data() + idx(i) * nn;
  }
  back_storage_.assign(nn, 0.0);
  back_.m = back_storage_.data();
  vec_a_.assign(idx(algebra_.states()), 0.0);
  vec_b_.assign(2 * idx(algebra_.states()), 0.0);
}

void SlidingWindowLikelihood::reset() noexcept {
  head_ = 0;
  size_ = 0;
  front_begin_ = 0;
  front_count_ = 0;
  back_count_ = 0;
}

Symbol SlidingWindowLikelihood::symbol_at(int window_position) const noexcept {
  const int capacity = window_length_ + 1;
  return ring_[idx((head_ + window_position) % capacity)];
}

void SlidingWindowLikelihood::refill_front() noexcept {
  // Move every back element to the front stack as suffix products: front_[i] holds the
  // product of queue elements i .. back_count_−1 (queue element q sits at window position q+1).
  const int count = back_count_;
  for (int q = count - 1; q >= 0; --q) {
    const Symbol symbol = symbol_at(q + 1);
    if (q == count - 1) {
      algebra_.set_element(front_[idx(q)], symbol);
    } else {
      algebra_.multiply_left(symbol, front_[idx(q + 1)], front_[idx(q)]);
    }
  }
  front_begin_ = 0;
  front_count_ = count;
  back_count_ = 0;
}

void SlidingWindowLikelihood::push(Symbol symbol) noexcept {
  const int capacity = window_length_ + 1;
  ring_[idx((head_ + size_) % capacity)] = symbol;
  ++size_;
  if (size_ == 1) {
    return;  // the first symbol enters through π∘b(o_1), not through a matrix
  }
  const bool drop_oldest = size_ > window_length_;
  ++back_count_;
  if (drop_oldest && front_count_ == 0) {
    refill_front();  // the new element goes straight into the front stack
  } else if (back_count_ == 1) {
    algebra_.set_element(back_, symbol);
  } else {
    algebra_.multiply_right(back_, symbol);
  }
  if (drop_oldest) {
    // Drop the oldest symbol: the queue's first element becomes the window's first symbol.
    ++front_begin_;
    --front_count_;
    head_ = (head_ + 1) % capacity;
    --size_;
  }
}

double SlidingWindowLikelihood::log_likelihood() const noexcept {
  if (size_ == 0) {
    return 0.0;
  }
  const ScaledMatrix* back = back_count_ > 0 ? &back_ : nullptr;
  const ScaledMatrix* front = front_count_ > 0 ? &front_[idx(front_begin_)] : nullptr;
  if ((back != nullptr && back->lossy) || (front != nullptr && front->lossy)) {
    return exact_log_likelihood();
  }
  std::int64_t exponent = 0;
  bool u_lossy = false;
  if (!algebra_.back_times_ones(back, vec_a_.data(), exponent, u_lossy)) {
    return kNegInf;
  }
  if (u_lossy) {
    return exact_log_likelihood();
  }
  const double ll =
      algebra_.window_log_likelihood(symbol_at(0), front, vec_a_.data(), exponent, vec_b_.data());
  return std::isnan(ll) ? exact_log_likelihood() : ll;
}

double SlidingWindowLikelihood::exact_log_likelihood() const noexcept {
  const std::span<Symbol> window = algebra_.window_buffer();
  for (int i = 0; i < size_; ++i) {
    window[idx(i)] = symbol_at(i);
  }
  return algebra_.exact_log_likelihood(size_);
}

MultiWindowLikelihood::MultiWindowLikelihood(const DiscreteHmm& hmm,
                                             std::span<const int> window_lengths)
    : algebra_(hmm, window_lengths.empty()
                        ? 1
                        : *std::max_element(window_lengths.begin(), window_lengths.end())),
      lengths_(window_lengths.begin(), window_lengths.end()) {
  if (lengths_.empty()) {
    throw std::invalid_argument("no window lengths");
  }
  for (const int l : lengths_) {
    if (l < 1) {
      throw std::invalid_argument("window length must be at least 1, got " + std::to_string(l));
    }
  }
  longest_ = *std::max_element(lengths_.begin(), lengths_.end());
  const std::size_t nn = algebra_.matrix_size();
  ring_.assign(idx(longest_), 0);
  front_storage_.assign(idx(longest_) * nn, 0.0);
  front_.resize(idx(longest_));
  for (std::size_t i = 0; i < front_.size(); ++i) {
    front_[i].m = front_storage_.data() + i * nn;
  }
  back_storage_.assign(nn, 0.0);
  back_.m = back_storage_.data();
  u_.assign(idx(algebra_.states()), 1.0);
  ones_.assign(idx(algebra_.states()), 1.0);
  scratch_.assign(2 * idx(algebra_.states()), 0.0);
}

double MultiWindowLikelihood::products_per_push(std::span<const int> window_lengths) noexcept {
  // One product for the back stack, plus (L_max − 1) products every L_min pushes, where L_min
  // is the shortest window that needs products at all (L = 1 is π∘b alone).
  int longest = 1;
  int shortest = 0;
  for (const int l : window_lengths) {
    longest = std::max(longest, l);
    if (l > 1 && (shortest == 0 || l < shortest)) {
      shortest = l;
    }
  }
  if (shortest == 0) {
    return 0.0;
  }
  return 1.0 + static_cast<double>(longest - 1) / static_cast<double>(shortest);
}

void MultiWindowLikelihood::reset() noexcept {
  last_ = -1;
  front_begin_ = 1;
  front_end_ = 1;
  u_exponent_ = 0;
  u_zero_ = false;
  u_lossy_ = false;
}

std::int64_t MultiWindowLikelihood::start(std::size_t k) const noexcept {
  return std::max<std::int64_t>(0, last_ - lengths_[k] + 1);
}

Symbol MultiWindowLikelihood::symbol_at(std::int64_t position) const noexcept {
  return ring_[static_cast<std::size_t>(position % longest_)];
}

void MultiWindowLikelihood::rebuild_front() noexcept {
  // Suffix products from the newest position back to just after the longest window's start.
  std::int64_t earliest = last_;
  for (std::size_t k = 0; k < lengths_.size(); ++k) {
    earliest = std::min(earliest, start(k));
  }
  front_begin_ = earliest + 1;
  front_end_ = last_ + 1;
  for (std::int64_t p = last_; p >= front_begin_; --p) {
    ScaledMatrix& dst = front_[static_cast<std::size_t>(p - front_begin_)];
    if (p == last_) {
      algebra_.set_element(dst, symbol_at(p));
    } else {
      algebra_.multiply_left(symbol_at(p), front_[static_cast<std::size_t>(p + 1 - front_begin_)],
                             dst);
    }
  }
}

void MultiWindowLikelihood::push(Symbol symbol) noexcept {
  ++last_;
  ring_[static_cast<std::size_t>(last_ % longest_)] = symbol;
  if (last_ == 0) {
    return;  // the first symbol enters through π∘b(o_0), not through a matrix
  }
  // A window whose product M(o_{s+1}) ⋯ M(o_last) starts inside the back stack cannot be
  // formed from S and B: rebuild the suffix products to cover every window again.
  bool rebuild = false;
  for (std::size_t k = 0; k < lengths_.size(); ++k) {
    const std::int64_t s = start(k);
    rebuild = rebuild || (s < last_ && s + 1 > front_end_);
  }
  u_exponent_ = 0;
  if (rebuild) {
    rebuild_front();
    u_zero_ = false;
    u_lossy_ = false;
    return;
  }
  if (last_ == front_end_) {
    algebra_.set_element(back_, symbol);
  } else {
    algebra_.multiply_right(back_, symbol);
  }
  u_zero_ = !algebra_.back_times_ones(&back_, u_.data(), u_exponent_, u_lossy_);
}

int MultiWindowLikelihood::size(std::size_t k) const noexcept {
  return last_ < 0 ? 0 : static_cast<int>(last_ - start(k) + 1);
}

double MultiWindowLikelihood::log_likelihood(std::size_t k) const noexcept {
  if (last_ < 0) {
    return 0.0;
  }
  const std::int64_t s = start(k);
  // The product of positions s+1 .. last: S_{s+1}·B, S_{s+1} alone (just after a rebuild),
  // B alone (s+1 == front_end_) or none (a window of one symbol).
  const ScaledMatrix* front = nullptr;
  const double* u = ones_.data();
  std::int64_t exponent = 0;
  if (s < last_) {
    if (s + 1 < front_end_) {
      front = &front_[static_cast<std::size_t>(s + 1 - front_begin_)];
    }
    const bool has_back = last_ >= front_end_;
    if ((front != nullptr && front->lossy) || (has_back && (back_.lossy || u_lossy_))) {
      return exact_log_likelihood(s);
    }
    if (has_back) {
      if (u_zero_) {
        return kNegInf;
      }
      u = u_.data();
      exponent = u_exponent_;
    }
  }
  const double ll =
      algebra_.window_log_likelihood(symbol_at(s), front, u, exponent, scratch_.data());
  return std::isnan(ll) ? exact_log_likelihood(s) : ll;
}

double MultiWindowLikelihood::exact_log_likelihood(std::int64_t start) const noexcept {
  const std::span<Symbol> window = algebra_.window_buffer();
  for (std::int64_t p = start; p <= last_; ++p) {
    window[static_cast<std::size_t>(p - start)] = symbol_at(p);
  }
  return algebra_.exact_log_likelihood(static_cast<int>(last_ - start + 1));
}

IncrementalModelScorer::IncrementalModelScorer(const DiscreteHmm& hmm,
                                               const WindowStatistics& windows)
    : lengths_(window_lengths(windows)) {
  const double separate = 2.0 * kWindowsPerModel;  // ≈ 2 products per push per window
  if (MultiWindowLikelihood::products_per_push(lengths_) < separate) {
    shared_.emplace(hmm, lengths_);
  } else {
    windows_.reserve(kWindowsPerModel);
    for (const int l : lengths_) {
      windows_.emplace_back(hmm, l);
    }
  }
}

void IncrementalModelScorer::reset() noexcept {
  if (shared_) {
    shared_->reset();
  }
  for (auto& w : windows_) {
    w.reset();
  }
}

void IncrementalModelScorer::push(Symbol symbol) noexcept {
  if (shared_) {
    shared_->push(symbol);
  }
  for (auto& w : windows_) {
    w.push(symbol);
  }
}

ModelScore IncrementalModelScorer::score(ScoreMode mode) const noexcept {
  ModelScore s;
  for (std::size_t w = 0; w < static_cast<std::size_t>(kWindowsPerModel); ++w) {
    if (shared()) {
      s.window_symbols[w] = shared_->size(w);
      s.window_log_likelihood[w] = shared_->log_likelihood(w);
    } else {
      s.window_symbols[w] = windows_[w].size();
      s.window_log_likelihood[w] = windows_[w].log_likelihood();
    }
  }
  select_best_window(s, mode);
  return s;
}

}  // namespace teleassist::classifier

#pragma once
// Windowed scoring of the symbol history [THMS §IV-B2, eq. 12]: every model is evaluated on
// three windows of the most recent symbols, L ∈ {round(ȳ−σ), round(ȳ), round(ȳ+σ)}, and its
// score is the best of the three. DESIGN §3.4: window log-likelihoods of different lengths are
// not comparable raw, so the default score is the log-likelihood per symbol.

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "teleassist/classifier_service/hmm.hpp"
#include "teleassist/config/recognition_modes.hpp"

namespace teleassist::classifier {

inline constexpr int kWindowsPerModel = 3;

// per_symbol: log P(O_L|λ)/L (default); raw: log P(O_L|λ), THMS eq. 12 literally.
using ScoreMode = config::ScoreMode;

// Median ȳ and standard deviation σ of the training sequence lengths of one task.
struct WindowStatistics {
  double median = 1.0;
  double stddev = 0.0;
};

// THMS eq. 12: {round(ȳ−σ), round(ȳ), round(ȳ+σ)}, each at least 1 (short, normal, long).
[[nodiscard]] std::array<int, kWindowsPerModel> window_lengths(const WindowStatistics& w) noexcept;

// Scores of one model after the latest symbol.
struct ModelScore {
  std::array<double, kWindowsPerModel> window_log_likelihood{};  // log P(O_L | λ) per window
  std::array<int, kWindowsPerModel> window_symbols{};  // L capped by the symbols seen so far
  double score = 0.0;   // best window score (per_symbol: log P / L; raw: log P)
  int best_window = 0;  // index of the best window (ties: shortest window first)
};

// Per-window score and the best of the three (−inf before the first symbol).
void select_best_window(ModelScore& s, ScoreMode mode) noexcept;

// Reference: scores one model on the last symbols of `history` from scratch with the scaled
// forward recursion.
ModelScore score_windows_from_scratch(const DiscreteHmm& hmm,
                                      const std::array<int, kWindowsPerModel>& lengths,
                                      std::span<const Symbol> history, ScoreMode mode,
                                      ForwardWorkspace& ws) noexcept;

namespace detail {

// The algebra shared by the incremental window scorers: the forward recursion written as
// matrix products, P(o_1..o_L) = (π∘b(o_1))ᵀ · M(o_2) ⋯ M(o_L) · 1 with M(o) = A·diag(b(o)).
// Products are kept as row-major N x N matrices scaled by 2^exponent: normalising by a power
// of two is exact and needs no logarithm, and log P is formed once per query. Genuine zeros
// stay exactly zero, so an impossible window is −inf here as in the forward recursion.
// Allocates in the constructor only.
class WindowProductAlgebra {
 public:
  struct ScaledMatrix {
    double* m = nullptr;  // largest entry in [0.5, 1), or all zero (`zero`)
    std::int64_t exponent = 0;
    bool zero = false;
    // Entries spread over more than 2^500 (or a factor of such a spread): small entries may
    // underflow in later products, so a window that uses this product is rescored exactly.
    bool lossy = false;
  };

  // `max_window`: the longest window that exact_log_likelihood() must handle.
  WindowProductAlgebra(const DiscreteHmm& hmm, int max_window);
  [[nodiscard]] int states() const noexcept { return n_; }
  [[nodiscard]] std::size_t matrix_size() const noexcept;  // N·N

  // RT-safe. dst = M(o); acc = acc·M(o); dst = M(o)·rhs.
  void set_element(ScaledMatrix& dst, Symbol symbol) const noexcept;
  void multiply_right(ScaledMatrix& acc, Symbol symbol) noexcept;
  void multiply_left(Symbol symbol, const ScaledMatrix& rhs, ScaledMatrix& dst) const noexcept;
  // RT-safe. u = back·1 (all ones when `back` is null), normalised, its scale added to
  // `exponent`; false when `back` is zero. `lossy`: u spreads beyond what a query may trust.
  bool back_times_ones(const ScaledMatrix* back, double* u, std::int64_t& exponent,
                       bool& lossy) const noexcept;
  // RT-safe. log((π∘b(first))ᵀ · front · u · 2^exponent); `front` null means identity.
  // `u` as from back_times_ones; `scratch` holds N doubles. NaN when the result would lose
  // precision: the caller then uses exact_log_likelihood().
  [[nodiscard]] double window_log_likelihood(Symbol first, const ScaledMatrix* front,
                                             const double* u, std::int64_t exponent,
                                             double* scratch) const noexcept;
  // RT-safe. The scaled forward recursion over the first `count` symbols of window_buffer()
  // (count ≤ max_window): the fallback for windows whose products are lossy.
  [[nodiscard]] std::span<Symbol> window_buffer() const noexcept { return window_; }
  [[nodiscard]] double exact_log_likelihood(int count) const noexcept;

 private:
  struct Kernels {
    void (*element)(const double* a, const double* b, double* out, int n);  // A·diag(b)
    void (*right)(const double* acc, const double* a, const double* b, double* out, int n);
    void (*left)(const double* a, const double* b, const double* rhs, double* out, int n);
    // Largest entry and smallest non-zero entry (+inf if none) of an N x N matrix.
    void (*extremes)(const double* m, double& largest, double& smallest, int n);
    void (*scale)(double* m, double factor, int n);  // m *= factor
    // out = m·u (u = nullptr: the row sums, m·1).
    void (*times_vector)(const double* m, const double* u, double* out, int n);
  };
  [[nodiscard]] const double* emission_row(Symbol symbol) const noexcept;
  [[nodiscard]] bool extreme(Symbol symbol) const noexcept;
  void normalise(ScaledMatrix& m) const noexcept;

  int n_;
  int m_;
  Kernels kernels_{};               // compile-time sizes for N = 1..8, chosen at construction
  std::vector<double> initial_;     // π
  std::vector<double> transition_;  // A, row-major
  std::vector<double> emission_t_;  // Bᵀ, (M + 1) x N: b(o) contiguous; last row zero (o ≥ M)
  std::vector<double> scratch_;
  std::vector<bool> extreme_symbol_;  // M(o) itself spans more than 2^400 (per symbol, + o ≥ M)
  DiscreteHmm hmm_;
  mutable ForwardWorkspace exact_;
  mutable std::vector<Symbol> window_;
};

}  // namespace detail

// log P(last L symbols | λ), updated with each new symbol in amortised O(N³) instead of the
// O(L·N²) of rescoring the window from scratch.
//
// The window likelihood is a product of matrices (detail::WindowProductAlgebra), and matrix
// products are associative, so the product of the sliding window is kept in a two-stack queue:
// the back stack holds the running product of newly pushed matrices, the front stack the
// suffix products of older ones; dropping the oldest symbol pops the front, and an empty front
// is refilled from the back once every L pushes.
//
// All storage is allocated in the constructor; push() and log_likelihood() are RT-safe.
class SlidingWindowLikelihood {
 public:
  // `hmm` is copied (π, A and Bᵀ), the window length must be ≥ 1.
  SlidingWindowLikelihood(const DiscreteHmm& hmm, int window_length);

  void reset() noexcept;
  // RT-safe. A symbol ≥ M makes the windows containing it impossible (−inf), as in the
  // forward recursion.
  void push(Symbol symbol) noexcept;
  // RT-safe. log P(current window | λ); 0 for an empty window, −inf when impossible.
  [[nodiscard]] double log_likelihood() const noexcept;
  // Symbols in the current window: min(L, symbols pushed since reset).
  [[nodiscard]] int size() const noexcept { return size_; }
  [[nodiscard]] int window_length() const noexcept { return window_length_; }

 private:
  using ScaledMatrix = detail::WindowProductAlgebra::ScaledMatrix;
  void refill_front() noexcept;
  [[nodiscard]] Symbol symbol_at(int window_position) const noexcept;
  [[nodiscard]] double exact_log_likelihood() const noexcept;

  detail::WindowProductAlgebra algebra_;
  int window_length_;
  std::vector<Symbol> ring_;           // window symbols, capacity L + 1
  int head_ = 0;                       // ring index of the window's first symbol
  int size_ = 0;                       // symbols in the window
  std::vector<double> front_storage_;  // L suffix products
  std::vector<ScaledMatrix> front_;    // front_[i]: product of queue elements i .. front end
  int front_begin_ = 0;
  int front_count_ = 0;
  std::vector<double> back_storage_;
  ScaledMatrix back_{};
  int back_count_ = 0;
  mutable std::vector<double> vec_a_;
  mutable std::vector<double> vec_b_;
};

// The three windows of one model sharing one product structure: suffix products of the stream
// positions from the longest window's start (front) and the running product of the positions
// after them (back). A window starting at s is (π∘b(o_s))ᵀ · S_{s+1} · B · 1, so one push costs
// one N x N product for B, plus a rebuild of the suffix products whenever the shortest window's
// start leaves them: (L_max − 1) products every L_min pushes. For window lengths close to each
// other (the usual ȳ ± σ) that is well under the 2 products per window of three separate
// SlidingWindowLikelihoods; IncrementalModelScorer picks whichever is cheaper.
// Allocates in the constructor only; push() and log_likelihood() are RT-safe.
class MultiWindowLikelihood {
 public:
  MultiWindowLikelihood(const DiscreteHmm& hmm, std::span<const int> window_lengths);
  // Amortised N x N products per push of the shared structure (for choosing it).
  [[nodiscard]] static double products_per_push(std::span<const int> window_lengths) noexcept;

  void reset() noexcept;
  void push(Symbol symbol) noexcept;
  // log P(window k | λ) over its last min(L_k, pushed) symbols.
  [[nodiscard]] double log_likelihood(std::size_t k) const noexcept;
  [[nodiscard]] int size(std::size_t k) const noexcept;
  [[nodiscard]] std::size_t windows() const noexcept { return lengths_.size(); }

 private:
  using ScaledMatrix = detail::WindowProductAlgebra::ScaledMatrix;
  [[nodiscard]] std::int64_t start(std::size_t k) const noexcept;  // first position of window k
  [[nodiscard]] Symbol symbol_at(std::int64_t position) const noexcept;
  [[nodiscard]] double exact_log_likelihood(std::int64_t start) const noexcept;
  void rebuild_front() noexcept;

  detail::WindowProductAlgebra algebra_;
  std::vector<int> lengths_;
  int longest_;
  std::vector<Symbol> ring_;  // the last `longest_` symbols, by position modulo longest_
  std::int64_t last_ = -1;    // position of the newest symbol (−1: none)
  // Suffix products S_p = M(o_p) ⋯ M(o_{front_end_−1}) for p in [front_begin_, front_end_),
  // stored at front_[p − front_begin_]; back_ = M(o_front_end_) ⋯ M(o_last_) (empty when
  // front_end_ > last_).
  std::int64_t front_begin_ = 1;
  std::int64_t front_end_ = 1;
  std::vector<double> front_storage_;
  std::vector<ScaledMatrix> front_;
  std::vector<double> back_storage_;
  ScaledMatrix back_{};
  std::vector<double> u_;  // back_·1 after the last push
  std::vector<double> ones_;
  std::int64_t u_exponent_ = 0;
  bool u_zero_ = false;
  bool u_lossy_ = false;
  mutable std::vector<double> scratch_;
};

// One model's three windows, updated incrementally (RT-safe after construction).
class IncrementalModelScorer {
 public:
  IncrementalModelScorer(const DiscreteHmm& hmm, const WindowStatistics& windows);
  void reset() noexcept;
  void push(Symbol symbol) noexcept;
  [[nodiscard]] ModelScore score(ScoreMode mode) const noexcept;
  [[nodiscard]] const std::array<int, kWindowsPerModel>& lengths() const noexcept {
    return lengths_;
  }
  // Whether the three windows share one MultiWindowLikelihood (else one
  // SlidingWindowLikelihood each).
  [[nodiscard]] bool shared() const noexcept { return shared_.has_value(); }

 private:
  std::array<int, kWindowsPerModel> lengths_;
  std::optional<MultiWindowLikelihood> shared_;
  std::vector<SlidingWindowLikelihood> windows_;
};

}  // namespace teleassist::classifier

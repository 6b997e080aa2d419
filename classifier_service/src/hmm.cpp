#include "teleassist/classifier_service/hmm.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include "teleassist/classifier_service/hmm_sampling.hpp"

namespace teleassist::classifier {

namespace {

constexpr double kNegativeInfinity = -std::numeric_limits<double>::infinity();

// The forward recursion multiplies the per-step normalisers s_t = 1/c_t into one running
// product and takes a logarithm only when that product leaves [kFlushLow, kFlushHigh], instead
// of one log per symbol [Rabiner eq. 103: log P = −Σ log c_t = Σ log s_t]. The log dominated the
// per-symbol cost for small N. A step factor below kDirectLogBelow is logged on its own, so
// the product never comes closer than 1e-300 to the underflow threshold (s_t ≤ 1 for a
// stochastic model, so the product only shrinks; the upper bound is a guard for models that
// are stochastic only to rounding).
constexpr double kFlushLow = 1e-200;
constexpr double kFlushHigh = 1e200;
constexpr double kDirectLogBelow = 1e-100;

std::string probability_error(const std::string& where, double value) {
  return fmt::format("{} = {:.12g} is not a probability in [0, 1]", where, value);
}

bool is_probability(double p) noexcept {
  return std::isfinite(p) && p >= 0.0 && p <= 1.0;
}

// A flat Dirichlet draw is a vector of i.i.d. Exp(1) variables divided by their sum. The
// affine map p ← (1 − K·min)·p + min then lifts every entry to at least `min` while keeping
// the row stochastic (the same form as the Baum-Welch emission floor).
Eigen::VectorXd dirichlet_row(Eigen::Index size, std::mt19937_64& rng, double min_probability) {
  Eigen::VectorXd row(size);
  for (Eigen::Index k = 0; k < size; ++k) {
    row[k] = -std::log(open_uniform01(rng));  // u in (0, 1): finite and positive
  }
  row /= row.sum();
  if (min_probability > 0.0) {
    const double keep = 1.0 - static_cast<double>(size) * min_probability;
    row = (keep * row).array() + min_probability;
  }
  return row;
}

// Rabiner's statistics of one E-step pooled over the usable sequences [Rabiner eq. 109-110]:
// with the scaled variables of §V-A every ξ and γ is already normalised by its own P(O_k | λ),
// so the per-sequence factors 1/P_k of eq. 109 are implicit and the sums simply add up.
struct Statistics {
  Eigen::VectorXd initial;  // Σ_k γ_1^k(i)
  Eigen::MatrixXd transitions;  // Σ_k Σ_{t<T} α̂_t(i)·b_j(o_{t+1})·β̂_{t+1}(j)  (ξ without a_ij)
  Eigen::MatrixXd emissions;  // Σ_k Σ_{t: o_t = k} γ_t^k(j), N x M
  double total_log_likelihood = 0.0;
  int used = 0;
  int skipped = 0;
};

struct EStepWorkspace {
  EStepWorkspace(int states, int max_length)
      : forward(states, max_length),
        beta(states, max_length),
        weighted_beta(states, std::max(max_length - 1, 0)) {}
  ForwardWorkspace forward;
  Eigen::MatrixXd beta;
  Eigen::MatrixXd weighted_beta;  // column t = b(o_{t+1}) ∘ β̂_{t+1}
};

// One E-step over all sequences. With `accumulate` false only the total log-likelihood is
// computed (the final evaluation after the last re-estimation).
void expectation_step(const DiscreteHmm& hmm, std::span<const SymbolSequence> sequences,
                      EStepWorkspace& ws, bool accumulate, Statistics& stats) {
  const Eigen::Index n = hmm.initial.size();
  stats.initial.setZero(n);
  stats.transitions.setZero(n, n);
  stats.emissions.setZero(n, hmm.emission.cols());
  stats.total_log_likelihood = 0.0;
  stats.used = 0;
  stats.skipped = 0;

  for (const SymbolSequence& sequence : sequences) {
    if (sequence.empty()) {
      continue;
    }
    const double log_p = log_likelihood(hmm, sequence, ws.forward);
    if (!std::isfinite(log_p)) {
      // Rabiner's re-estimation divides by P(O_k | λ); an impossible sequence has no
      // posterior, so it cannot contribute to this step.
      ++stats.skipped;
      continue;
    }
    stats.total_log_likelihood += log_p;
    ++stats.used;
    if (!accumulate) {
      continue;
    }
    scaled_backward(hmm, sequence, ws.forward, ws.beta);

    const auto length = static_cast<Eigen::Index>(sequence.size());
    const auto alpha = ws.forward.alpha.leftCols(length);
    const auto beta = ws.beta.leftCols(length);
    const auto& c = ws.forward.scale;
    // γ_t = α̂_t ∘ β̂_t / c_t [Rabiner eq. 27 with α̂_t β̂_t = c_t α_t β_t / P].
    stats.initial += alpha.col(0).cwiseProduct(beta.col(0)) / c[0];
    for (Eigen::Index t = 0; t < length; ++t) {
      const auto symbol = static_cast<Eigen::Index>(sequence[static_cast<std::size_t>(t)]);
      stats.emissions.col(symbol) += alpha.col(t).cwiseProduct(beta.col(t)) / c[t];
    }
    if (length > 1) {
      // Σ_t ξ_t(i, j) / a_ij = Σ_t α̂_t(i)·[b_j(o_{t+1}) β̂_{t+1}(j)] [Rabiner eq. 37 scaled]:
      // one matrix product over the whole sequence instead of T outer products.
      for (Eigen::Index t = 0; t + 1 < length; ++t) {
        const auto next = static_cast<Eigen::Index>(sequence[static_cast<std::size_t>(t + 1)]);
        ws.weighted_beta.col(t) = hmm.emission.col(next).cwiseProduct(beta.col(t + 1));
      }
      stats.transitions.noalias() +=
          alpha.leftCols(length - 1) * ws.weighted_beta.leftCols(length - 1).transpose();
    }
  }
}

// M-step [Rabiner eq. 40a-c, pooled over sequences as in eq. 109-110]. Each row is divided by
// the sum of its own numerators: that equals Rabiner's denominator Σ_t γ_t(i) (eq. 38) and keeps
// the row stochastic to rounding.
void maximisation_step(DiscreteHmm& hmm, const Statistics& stats, double emission_floor) {
  const Eigen::Index n = hmm.initial.size();
  const Eigen::Index m = hmm.emission.cols();

  // π̄_i = Σ_k γ_1^k(i) / K: the average first-step posterior over the used sequences.
  const double initial_total = stats.initial.sum();
  if (initial_total > 0.0) {
    hmm.initial = stats.initial / initial_total;
  }

  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::RowVectorXd numerator =
        hmm.transition.row(i).cwiseProduct(stats.transitions.row(i));
    const double occupancy = numerator.sum();
    // A state never occupied before the last symbol has no outgoing evidence: keep its row
    // rather than divide 0 by 0.
    if (occupancy > 0.0) {
      hmm.transition.row(i) = numerator / occupancy;
    }
  }

  for (Eigen::Index j = 0; j < n; ++j) {
    const double occupancy = stats.emissions.row(j).sum();
    if (occupancy > 0.0) {
      hmm.emission.row(j) = stats.emissions.row(j) / occupancy;
    }
  }

  if (emission_floor > 0.0) {
    // (1 − M·floor)·b + floor: every entry ≥ floor and rows still sum to 1, so symbols never
    // seen in training keep a non-zero probability (DESIGN §3.4).
    const double keep = 1.0 - static_cast<double>(m) * emission_floor;
    hmm.emission = (keep * hmm.emission).array() + emission_floor;
  }
}

void validate_training_input(const DiscreteHmm& hmm, std::span<const SymbolSequence> sequences,
                             const BaumWelchOptions& options) {
  if (sequences.empty()) {
    throw std::invalid_argument("baum_welch: empty training set");
  }
  if (const std::string error = hmm.validation_error(); !error.empty()) {
    throw std::invalid_argument("baum_welch: invalid model: " + error);
  }
  if (options.max_iterations < 0) {
    throw std::invalid_argument(
        fmt::format("baum_welch: max_iterations = {} is negative", options.max_iterations));
  }
  if (!(options.tolerance >= 0.0) || !std::isfinite(options.tolerance)) {
    throw std::invalid_argument(
        fmt::format("baum_welch: tolerance = {} must be finite and >= 0", options.tolerance));
  }
  const auto symbols = static_cast<double>(hmm.symbols());
  if (!(options.emission_floor >= 0.0) || !(symbols * options.emission_floor < 1.0)) {
    throw std::invalid_argument(
        fmt::format("baum_welch: emission_floor = {} needs 0 <= floor and M·floor < 1 (M = {})",
                    options.emission_floor, hmm.symbols()));
  }
  const auto m = static_cast<Symbol>(hmm.symbols());
  for (std::size_t s = 0; s < sequences.size(); ++s) {
    const SymbolSequence& sequence = sequences[s];
    for (std::size_t t = 0; t < sequence.size(); ++t) {
      if (sequence[t] >= m) {
        throw std::invalid_argument(
            fmt::format("baum_welch: sequence {} position {}: symbol {} is out of range (M = {})",
                        s, t, sequence[t], m));
      }
    }
  }
}

// The forward recursion of log_likelihood; kN > 0 fixes the number of states at compile time
// (unrolled inner loops: the runtime-N loops were most of Baum-Welch's time), kN = 0 is any N.
// Same operations in the same order either way, so the same result.
struct ForwardInput {
  const double* pi;
  const double* a;  // column-major N x N
  const double* b;  // column-major N x M
  Eigen::Index m;
};

template <int kN>
double forward_recursion(const ForwardInput& in, Eigen::Index n_runtime,
                         std::span<const Symbol> sequence, double* alpha, double* scale) noexcept {
  const double* pi = in.pi;
  const double* a = in.a;
  const double* b = in.b;
  const Eigen::Index m = in.m;
  const Eigen::Index n = kN > 0 ? kN : n_runtime;
  const auto length = static_cast<Eigen::Index>(sequence.size());

  double log_p = 0.0;
  double product = 1.0;
  const auto accumulate = [&log_p, &product](double s) noexcept {
    if (s < kDirectLogBelow) {
      log_p += std::log(s);
      return;
    }
    product *= s;
    if (product < kFlushLow || product > kFlushHigh) {
      log_p += std::log(product);
      product = 1.0;
    }
  };

  // Initialisation α_1(i) = π_i b_i(o_1) [Rabiner eq. 19], then scaled to sum 1 (§V-A).
  if (sequence[0] >= static_cast<Symbol>(m)) {
    return kNegativeInfinity;
  }
  const double* b0 = b + static_cast<Eigen::Index>(sequence[0]) * n;
  double s = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    alpha[i] = pi[i] * b0[i];
    s += alpha[i];
  }
  if (!(s > 0.0)) {
    return kNegativeInfinity;
  }
  double c = 1.0 / s;
  scale[0] = c;
  for (Eigen::Index i = 0; i < n; ++i) {
    alpha[i] *= c;
  }
  accumulate(s);

  // Induction α_{t+1}(j) = [Σ_i α̂_t(i) a_ij] b_j(o_{t+1}) [Rabiner eq. 20], scaled by
  // c_{t+1} = 1 / Σ_j α_{t+1}(j) [Rabiner §V-A], so no α̂ underflows however long O is.
  for (Eigen::Index t = 1; t < length; ++t) {
    const Symbol symbol = sequence[static_cast<std::size_t>(t)];
    if (symbol >= static_cast<Symbol>(m)) {
      return kNegativeInfinity;
    }
    const double* bt = b + static_cast<Eigen::Index>(symbol) * n;
    const double* previous = alpha + (t - 1) * n;
    double* current = alpha + t * n;
    s = 0.0;
    for (Eigen::Index j = 0; j < n; ++j) {
      const double* aj = a + j * n;
      double v = 0.0;
      for (Eigen::Index i = 0; i < n; ++i) {
        v += previous[i] * aj[i];
      }
      v *= bt[j];
      current[j] = v;
      s += v;
    }
    if (!(s > 0.0)) {
      return kNegativeInfinity;
    }
    c = 1.0 / s;
    scale[t] = c;
    for (Eigen::Index j = 0; j < n; ++j) {
      current[j] *= c;
    }
    accumulate(s);
  }
  // log P(O | λ) = −Σ_t log c_t [Rabiner eq. 103].
  return log_p + std::log(product);
}

// The backward recursion of scaled_backward, with kN as in forward_recursion.
template <int kN>
void backward_recursion(const ForwardInput& in, Eigen::Index n_runtime,
                        std::span<const Symbol> sequence, const double* c, double* out) noexcept {
  const double* a = in.a;
  const double* b = in.b;
  const Eigen::Index n = kN > 0 ? kN : n_runtime;
  const auto length = static_cast<Eigen::Index>(sequence.size());

  // β̂_T(i) = c_T: β_T = 1 [Rabiner eq. 24] scaled with the same factor as α̂_T, so that
  // α̂_t(i) a_ij b_j β̂_{t+1}(j) is ξ_t(i, j) without further normalisation (§V-A).
  double* last = out + (length - 1) * n;
  for (Eigen::Index i = 0; i < n; ++i) {
    last[i] = c[length - 1];
  }
  // β̂_t(i) = c_t Σ_j a_ij b_j(o_{t+1}) β̂_{t+1}(j) [Rabiner eq. 25, scaled]. Accumulating
  // column by column of A keeps the inner loop contiguous and needs no scratch vector.
  for (Eigen::Index t = length - 2; t >= 0; --t) {
    const double* bt = b + static_cast<Eigen::Index>(sequence[static_cast<std::size_t>(t + 1)]) * n;
    const double* next = out + (t + 1) * n;
    double* current = out + t * n;
    for (Eigen::Index i = 0; i < n; ++i) {
      current[i] = 0.0;
    }
    for (Eigen::Index j = 0; j < n; ++j) {
      const double w = bt[j] * next[j];
      const double* aj = a + j * n;
      for (Eigen::Index i = 0; i < n; ++i) {
        current[i] += aj[i] * w;
      }
    }
    for (Eigen::Index i = 0; i < n; ++i) {
      current[i] *= c[t];
    }
  }
}

}  // namespace

std::string DiscreteHmm::validation_error(double tolerance) const {
  const Eigen::Index n = initial.size();
  if (n == 0) {
    return "model has no states (initial is empty)";
  }
  if (transition.rows() != n || transition.cols() != n) {
    return fmt::format("transition is {}x{}, expected {}x{}", transition.rows(), transition.cols(),
                       n, n);
  }
  if (emission.rows() != n) {
    return fmt::format("emission has {} rows, expected {} (one per state)", emission.rows(), n);
  }
  if (emission.cols() == 0) {
    return "emission has no symbols (0 columns)";
  }
  const auto sum_error = [tolerance](const std::string& what, double sum) -> std::string {
    if (std::abs(sum - 1.0) <= tolerance) {
      return {};
    }
    return fmt::format("{} sums to {:.12g}, expected 1 within {:g}", what, sum, tolerance);
  };

  for (Eigen::Index i = 0; i < n; ++i) {
    if (!is_probability(initial[i])) {
      return probability_error(fmt::format("initial[{}]", i), initial[i]);
    }
  }
  if (std::string e = sum_error("initial", initial.sum()); !e.empty()) {
    return e;
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j) {
      if (!is_probability(transition(i, j))) {
        return probability_error(fmt::format("transition({}, {})", i, j), transition(i, j));
      }
    }
    if (std::string e = sum_error(fmt::format("transition row {}", i), transition.row(i).sum());
        !e.empty()) {
      return e;
    }
  }
  for (Eigen::Index j = 0; j < n; ++j) {
    for (Eigen::Index k = 0; k < emission.cols(); ++k) {
      if (!is_probability(emission(j, k))) {
        return probability_error(fmt::format("emission({}, {})", j, k), emission(j, k));
      }
    }
    if (std::string e = sum_error(fmt::format("emission row {}", j), emission.row(j).sum());
        !e.empty()) {
      return e;
    }
  }
  return {};
}

DiscreteHmm random_hmm(int states, int symbols, std::mt19937_64& rng, double min_probability) {
  if (states < 1 || symbols < 1) {
    throw std::invalid_argument(fmt::format(
        "random_hmm: need states >= 1 and symbols >= 1, got {} and {}", states, symbols));
  }
  const auto widest = static_cast<double>(std::max(states, symbols));
  if (!(min_probability >= 0.0) || !(min_probability * widest <= 1.0)) {
    throw std::invalid_argument(
        fmt::format("random_hmm: min_probability = {} needs 0 <= p and p·max(N, M) <= 1 "
                    "(N = {}, M = {})",
                    min_probability, states, symbols));
  }
  DiscreteHmm hmm;
  hmm.initial = dirichlet_row(states, rng, min_probability);
  hmm.transition.resize(states, states);
  for (int i = 0; i < states; ++i) {
    hmm.transition.row(i) = dirichlet_row(states, rng, min_probability).transpose();
  }
  hmm.emission.resize(states, symbols);
  for (int j = 0; j < states; ++j) {
    hmm.emission.row(j) = dirichlet_row(symbols, rng, min_probability).transpose();
  }
  return hmm;
}

ForwardWorkspace::ForwardWorkspace(int states, int max_length)
    : alpha(Eigen::MatrixXd::Zero(states, max_length)), scale(Eigen::VectorXd::Zero(max_length)) {}

double log_likelihood(const DiscreteHmm& hmm, std::span<const Symbol> sequence,
                      ForwardWorkspace& ws) noexcept {
  const Eigen::Index n = hmm.initial.size();
  const Eigen::Index m = hmm.emission.cols();
  const auto length = static_cast<Eigen::Index>(sequence.size());
  if (length == 0) {
    return 0.0;  // P(empty | λ) = 1
  }
  if (n == 0 || hmm.transition.rows() != n || hmm.transition.cols() != n ||
      hmm.emission.rows() != n) {
    return std::numeric_limits<double>::quiet_NaN();  // not a model; nothing to evaluate
  }
  if (ws.alpha.rows() != n || ws.alpha.cols() < length) {
    ws.alpha.resize(n, std::max(length, ws.alpha.cols()));
  }
  if (ws.scale.size() < length) {
    ws.scale.resize(length);
  }

  // Raw column-major storage: a_ij = a[i + j·n] (column j contiguous, which is what the
  // induction sums over), b_j(k) = b[j + k·n] (one symbol's column contiguous).
  const ForwardInput in{hmm.initial.data(), hmm.transition.data(), hmm.emission.data(), m};
  switch (n) {
#define TELEASSIST_FORWARD(N) \
  case N:                     \
    return forward_recursion<N>(in, n, sequence, ws.alpha.data(), ws.scale.data());
    TELEASSIST_FORWARD(1)
    TELEASSIST_FORWARD(2)
    TELEASSIST_FORWARD(3)
    TELEASSIST_FORWARD(4)
    TELEASSIST_FORWARD(5)
    TELEASSIST_FORWARD(6)
    TELEASSIST_FORWARD(7)
    TELEASSIST_FORWARD(8)
#undef TELEASSIST_FORWARD
    default:
      return forward_recursion<0>(in, n, sequence, ws.alpha.data(), ws.scale.data());
  }
}

double log_likelihood(const DiscreteHmm& hmm, std::span<const Symbol> sequence) {
  ForwardWorkspace ws(hmm.states(), static_cast<int>(sequence.size()));
  return log_likelihood(hmm, sequence, ws);
}

void scaled_backward(const DiscreteHmm& hmm, std::span<const Symbol> sequence,
                     const ForwardWorkspace& forward, Eigen::MatrixXd& beta) noexcept {
  const Eigen::Index n = hmm.initial.size();
  const auto length = static_cast<Eigen::Index>(sequence.size());
  if (length == 0) {
    return;
  }
  if (beta.rows() != n || beta.cols() < length) {
    beta.resize(n, std::max(length, beta.cols()));
  }
  const ForwardInput in{hmm.initial.data(), hmm.transition.data(), hmm.emission.data(),
                        hmm.emission.cols()};
  switch (n) {
#define TELEASSIST_BACKWARD(N)                                                 \
  case N:                                                                      \
    backward_recursion<N>(in, n, sequence, forward.scale.data(), beta.data()); \
    return;
    TELEASSIST_BACKWARD(1)
    TELEASSIST_BACKWARD(2)
    TELEASSIST_BACKWARD(3)
    TELEASSIST_BACKWARD(4)
    TELEASSIST_BACKWARD(5)
    TELEASSIST_BACKWARD(6)
    TELEASSIST_BACKWARD(7)
    TELEASSIST_BACKWARD(8)
#undef TELEASSIST_BACKWARD
    default:
      backward_recursion<0>(in, n, sequence, forward.scale.data(), beta.data());
  }
}

double state_posteriors(const DiscreteHmm& hmm, std::span<const Symbol> sequence,
                        Eigen::MatrixXd& gamma) {
  const auto length = static_cast<Eigen::Index>(sequence.size());
  gamma.setZero(hmm.states(), length);
  ForwardWorkspace forward(hmm.states(), static_cast<int>(length));
  const double log_p = log_likelihood(hmm, sequence, forward);
  if (length == 0 || !std::isfinite(log_p)) {
    return log_p;
  }
  Eigen::MatrixXd beta(hmm.states(), length);
  scaled_backward(hmm, sequence, forward, beta);
  for (Eigen::Index t = 0; t < length; ++t) {
    // γ_t = α̂_t ∘ β̂_t / c_t [Rabiner eq. 27 in scaled variables].
    gamma.col(t) = forward.alpha.col(t).cwiseProduct(beta.col(t)) / forward.scale[t];
  }
  return log_p;
}

BaumWelchReport baum_welch(DiscreteHmm& hmm, std::span<const SymbolSequence> sequences,
                           const BaumWelchOptions& options,
                           const std::function<void(int iteration, double total)>& progress) {
  validate_training_input(hmm, sequences, options);

  std::size_t longest = 0;
  for (const SymbolSequence& sequence : sequences) {
    longest = std::max(longest, sequence.size());
  }
  EStepWorkspace ws(hmm.states(), static_cast<int>(longest));
  Statistics stats;

  BaumWelchReport report;
  const bool train = options.max_iterations > 0;
  expectation_step(hmm, sequences, ws, train, stats);
  report.total_log_likelihood.push_back(stats.total_log_likelihood);
  report.skipped_sequences.push_back(stats.skipped);

  for (int k = 1; k <= options.max_iterations; ++k) {
    if (stats.used == 0) {
      break;  // every sequence is impossible (or empty): there is nothing to re-estimate from
    }
    maximisation_step(hmm, stats, options.emission_floor);
    // The E-step of the new model gives both its likelihood (for the report and the stopping
    // rule) and the statistics of the next step; after the last step only the likelihood.
    const bool more = k < options.max_iterations;
    expectation_step(hmm, sequences, ws, more, stats);
    report.total_log_likelihood.push_back(stats.total_log_likelihood);
    report.skipped_sequences.push_back(stats.skipped);
    report.iterations = k;
    if (progress) {
      progress(k, stats.total_log_likelihood);
    }
    const double previous = report.total_log_likelihood[static_cast<std::size_t>(k - 1)];
    const double improvement = stats.total_log_likelihood - previous;
    // Relative stopping rule, like GHMM's: improvement < tolerance·|log P| (0 disables it).
    if (options.tolerance > 0.0 &&
        improvement < options.tolerance * std::abs(stats.total_log_likelihood)) {
      report.converged = true;
      break;
    }
  }
  return report;
}

DiscreteHmm train_with_restarts(int states, int symbols, std::span<const SymbolSequence> sequences,
                                const BaumWelchOptions& options, int restarts,
                                std::mt19937_64& rng) {
  if (restarts < 1) {
    throw std::invalid_argument(
        fmt::format("train_with_restarts: restarts = {} must be >= 1", restarts));
  }
  DiscreteHmm best;
  double best_total = kNegativeInfinity;
  int best_skipped = std::numeric_limits<int>::max();
  bool have_best = false;
  for (int r = 0; r < restarts; ++r) {
    // One seed per restart, drawn in order: restart r sees the same start model whatever the
    // total number of restarts, which makes "more restarts" a superset of "fewer restarts".
    std::mt19937_64 restart_rng(rng());
    DiscreteHmm candidate = random_hmm(states, symbols, restart_rng);
    const BaumWelchReport report = baum_welch(candidate, sequences, options);
    const double total = report.total_log_likelihood.back();
    const int skipped = report.skipped_sequences.back();
    // A NaN total (a degenerate restart) never wins against a number.
    const bool higher = total > best_total || (std::isnan(best_total) && !std::isnan(total));
    const bool better = !have_best || skipped < best_skipped || (skipped == best_skipped && higher);
    if (better) {
      best = std::move(candidate);
      best_total = total;
      best_skipped = skipped;
      have_best = true;
    }
  }
  return best;
}

}  // namespace teleassist::classifier

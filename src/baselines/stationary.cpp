// The two stationary baselines of Section 3, both executed under persistence (Eq. 4) through
// stationary_policy() and evaluated exactly:
//   naive       the optimal policy of the same model with every c_k = 1 (standard PI on the
//               model's own transitions), then forced to respect persistence;
//   stationary  the best stationary deterministic policy under persistence: all |A|^|S| of
//               them when that is at most enumeration_limit, otherwise coordinate ascent
//               (one state's action at a time, first improvement, until no single change
//               helps) from the naive policy and from `restarts` seeded random policies.
#include <chrono>
#include <random>

#include "baselines/common.hpp"

namespace apsolve {

using namespace baseline_detail;

namespace {

double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::vector<std::uint32_t> naive_actions(const Model& model, const BaselineOptions& o,
                                         StandardPiResult* out = nullptr) {
  StandardPiResult r = solve_standard_pi(model.transitions, model.reward, model.discount, {o.limits});
  std::vector<std::uint32_t> a = r.choice;  // every group has |A| rows: the choice is the action
  if (out) *out = std::move(r);
  return a;
}

BaselineSize model_size(const Model& m) {
  return {m.num_states(), m.transitions.num_rows(), m.transitions.nnz(), m.transitions.bytes()};
}

// Exact objective of the persistent execution of a stationary policy.
double score(const Model& model, const std::vector<std::uint32_t>& a, const BaselineOptions& o) {
  return evaluate_policy(model, stationary_policy(model.schedule, a), {o.limits}).objective;
}

// What naive and stationary hold besides the model: the induced periodic policy, the
// evaluation's tables and workspace, and a few per-state vectors (choices, standard PI values).
BaselineSize stationary_size(const Model& m, const BaselineOptions& o) {
  BaselineSize z = model_size(m);
  z.bytes = add_sat(add_sat(value_table_bytes(m), solver_bytes(m, o.limits)), mul_sat(m.num_states(), 4 * 3 + 8 + 4));
  return z;
}

}  // namespace

BaselineResult solve_naive(const Model& model, const BaselineOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  check_budget("naive", stationary_size(model, options), options);
  BaselineResult res;
  res.method = "naive";
  StandardPiResult pi;
  const auto actions = naive_actions(model, options, &pi);
  res.solved = model_size(model);
  res.policy = stationary_policy(model.schedule, actions);
  double unconstrained = 0;
  for (std::uint32_t s = 0; s < model.num_states(); ++s) unconstrained += model.initial[s] * pi.values[s];
  res.extra["unconstrained_objective"] = unconstrained;  // what it promises without persistence
  evaluate_into(model, options, pi.outcome, res);
  res.outcome.seconds = since(t0);
  return res;
}

BaselineResult solve_stationary(const Model& model, const BaselineOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  check_budget("stationary", stationary_size(model, options), options);
  const std::uint32_t S = model.num_states(), A = model.num_actions();
  BaselineResult res;
  res.method = "stationary";
  res.solved = model_size(model);
  std::vector<std::uint32_t> best;
  double best_value = -INFINITY;
  std::uint64_t evaluations = 0;
  // |A|^|S| <= limit, computed without overflow.
  std::uint64_t count = 1;
  for (std::uint32_t s = 0; s < S && count <= options.enumeration_limit; ++s) count = mul_sat(count, A);
  const bool enumerate = count <= options.enumeration_limit;
  if (enumerate) {
    std::vector<std::uint32_t> a(S, 0);
    for (std::uint64_t code = 0; code < count; ++code) {
      std::uint64_t c = code;
      for (std::uint32_t s = 0; s < S; ++s) a[s] = static_cast<std::uint32_t>(c % A), c /= A;
      const double v = score(model, a, options);
      ++evaluations;
      if (best.empty() || v > best_value + 1e-12 * std::max(1.0, std::abs(best_value))) best_value = v, best = a;
    }
  } else {
    std::mt19937_64 rng(options.seed);
    for (std::uint32_t start = 0; start <= options.restarts; ++start) {
      std::vector<std::uint32_t> a;
      if (start == 0) {
        a = naive_actions(model, options);
      } else {
        a.resize(S);
        for (auto& x : a) x = static_cast<std::uint32_t>(rng() % A);
      }
      double v = score(model, a, options);
      ++evaluations;
      for (bool improved = true; improved;) {
        improved = false;
        for (std::uint32_t s = 0; s < S; ++s) {
          if (options.limits.stop && options.limits.stop->load()) break;
          for (std::uint32_t b = 0; b < A; ++b) {
            if (b == a[s]) continue;
            const std::uint32_t keep = a[s];
            a[s] = b;
            const double w = score(model, a, options);
            ++evaluations;
            if (w > v + 1e-12 * std::max(1.0, std::abs(v))) { v = w, improved = true; }
            else a[s] = keep;
          }
        }
      }
      if (best.empty() || v > best_value) best_value = v, best = a;
    }
  }
  res.extra["search"] = enumerate ? "enumeration" : "coordinate ascent";
  res.extra["evaluations"] = evaluations;
  res.extra["stationary_policy"] = best;
  res.policy = stationary_policy(model.schedule, best);
  // The search itself always ends (at the best policy it found); the evaluations report the rest.
  Outcome search;
  search.status = Status::converged;
  search.iterations = evaluations;
  evaluate_into(model, options, search, res);
  res.outcome.seconds = since(t0);
  return res;
}

}  // namespace apsolve

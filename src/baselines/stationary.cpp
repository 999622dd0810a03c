// The two stationary baselines of Section 3, both executed under persistence (Eq. 4) through
// stationary_policy() and evaluated exactly:
//   naive       the optimal policy of the same model with every c_k = 1 (standard PI on the
//               model's own transitions), then forced to respect persistence;
//   stationary  the best stationary deterministic policy under persistence: all |A|^|S| of
//               them when that is at most enumeration_limit, otherwise coordinate ascent
//               (one state's action at a time, first improvement, until no single change
//               helps) from the naive policy and from `restarts` seeded random policies.
#include <chrono>
#include <cmath>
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

BaselineSize solved_size(const Model& m) {
  return {m.num_states(), m.transitions.num_rows(), m.transitions.nnz(), m.transitions.bytes()};
}

// The search's caps (--max-iterations: evaluations, --max-sweeps: their sweeps together), its
// stop flag and its progress line (at most ten a second; the evaluations report none).
class Search {
public:
  Search(const Model& model, const BaselineOptions& o)
      : model_(model), o_(o), t0_(std::chrono::steady_clock::now()) {
    limits_ = o.limits;
    limits_.progress = nullptr;
  }
  // Whether another evaluation may run; when not, status() says why.
  bool may_evaluate() {
    if (o_.limits.stop && o_.limits.stop->load()) status_ = Status::interrupted;
    else if (o_.limits.max_iterations && evaluations_ >= *o_.limits.max_iterations) status_ = Status::iteration_limit;
    else if (o_.limits.max_sweeps && sweeps_ >= *o_.limits.max_sweeps) status_ = Status::sweep_limit;
    return status_ == Status::converged;
  }
  // Exact objective of the persistent execution of a stationary policy; false (status() set)
  // when the evaluation could not certify it within what is left of the caps.
  bool score(const std::vector<std::uint32_t>& a, double* value) {
    if (o_.limits.max_sweeps) limits_.max_sweeps = *o_.limits.max_sweeps - sweeps_;
    const EvaluationResult ev = evaluate_policy(model_, stationary_policy(model_.schedule, a), {limits_});
    ++evaluations_;
    sweeps_ = add_sat(sweeps_, ev.outcome.sweeps);
    report();
    if (!ev.outcome.converged()) {
      status_ = ev.outcome.status;
      return false;
    }
    *value = ev.objective;
    return true;
  }
  Status status() const { return status_; }
  std::uint64_t evaluations() const { return evaluations_; }
  std::uint64_t sweeps() const { return sweeps_; }

private:
  void report() {
    if (!o_.limits.progress) return;
    const double now = since(t0_);
    if (now < last_ + 0.1) return;
    last_ = now;
    o_.limits.progress({"stationary", evaluations_, sweeps_, NAN, INFINITY, now, 0});
  }
  const Model& model_;
  const BaselineOptions& o_;
  Limits limits_;
  std::chrono::steady_clock::time_point t0_;
  std::uint64_t evaluations_ = 0, sweeps_ = 0;
  Status status_ = Status::converged;
  double last_ = -1.0;
};

// What naive and stationary hold besides the model: the induced periodic policy, the
// evaluation's tables and workspace, and a few per-state vectors (choices, standard PI values).
BaselineSize stationary_size(const Model& m, const BaselineOptions& o) {
  BaselineSize z = solved_size(m);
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
  res.solved = solved_size(model);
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
  res.solved = solved_size(model);
  std::vector<std::uint32_t> best;
  double best_value = -INFINITY;
  Search search(model, options);
  // |A|^|S| <= limit, computed without overflow.
  std::uint64_t count = 1;
  for (std::uint32_t s = 0; s < S && count <= options.enumeration_limit; ++s) count = mul_sat(count, A);
  const bool enumerate = count <= options.enumeration_limit;
  if (enumerate) {
    std::vector<std::uint32_t> a(S, 0);
    double v = 0;
    for (std::uint64_t code = 0; code < count && search.may_evaluate(); ++code) {
      std::uint64_t c = code;
      for (std::uint32_t s = 0; s < S; ++s) a[s] = static_cast<std::uint32_t>(c % A), c /= A;
      if (!search.score(a, &v)) break;
      if (best.empty() || v > best_value + 1e-12 * std::max(1.0, std::abs(best_value))) best_value = v, best = a;
    }
  } else {
    std::mt19937_64 rng(options.seed);
    for (std::uint32_t start = 0; start <= options.restarts && search.may_evaluate(); ++start) {
      std::vector<std::uint32_t> a;
      if (start == 0) {
        a = naive_actions(model, options);
      } else {
        a.resize(S);
        for (auto& x : a) x = static_cast<std::uint32_t>(rng() % A);
      }
      double v = 0;
      if (!search.score(a, &v)) break;
      // A cap or a signal ends the ascent where it is: the best policy so far is kept.
      for (bool improved = true; improved;) {
        improved = false;
        for (std::uint32_t s = 0; s < S && search.status() == Status::converged; ++s) {
          for (std::uint32_t b = 0; b < A && search.may_evaluate(); ++b) {
            if (b == a[s]) continue;
            const std::uint32_t keep = a[s];
            a[s] = b;
            double w = 0;
            if (search.score(a, &w) && w > v + 1e-12 * std::max(1.0, std::abs(v))) { v = w, improved = true; }
            else a[s] = keep;
          }
        }
        if (search.status() != Status::converged) improved = false;
      }
      if (best.empty() || v > best_value) best_value = v, best = a;
    }
  }
  if (best.empty()) best.assign(S, 0);  // stopped before the first evaluation finished
  res.extra["search"] = enumerate ? "enumeration" : "coordinate ascent";
  res.extra["evaluations"] = search.evaluations();
  res.extra["stationary_policy"] = best;
  res.policy = stationary_policy(model.schedule, best);
  // The search ends at the best policy it found (converged), or where a cap or a signal
  // stopped it; the final evaluation reports the rest.
  Outcome searched;
  searched.status = search.status();
  searched.iterations = search.evaluations();
  searched.sweeps = search.sweeps();
  evaluate_into(model, options, searched, res);
  res.outcome.seconds = since(t0);
  return res;
}

}  // namespace apsolve

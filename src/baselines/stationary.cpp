// The two stationary baselines of Section 3, both executed under persistence (Eq. 4) through
// stationary_policy(model, .) (under a mask, the rule's executed_action) and evaluated exactly:
//   naive       the optimal policy of the same model with every c_k = 1 (standard PI on the
//               model's own transitions, over its available pairs), then forced to respect
//               persistence;
//   stationary  the best stationary deterministic policy under persistence: all of them (one
//               available action per state) when that is at most enumeration_limit, otherwise
//               coordinate ascent (one state's action at a time, until no single change helps)
//               from the naive policy and from `restarts` seeded random policies.
// The ascent evaluates a move warm-started from the incumbent's tables, and only where it can
// gain: by the performance-difference identity J' - J = sum over the changed entries (t, s, x)
// of the new policy's discounted occupancy times the advantage Q_t(s, a') - W_t(s, x) under
// the incumbent, a move whose changed entries all lose cannot improve J, and moves whose changed
// entries all gain improve it together (policy improvement restricted to stationary policies).
#include <chrono>
#include <cmath>
#include <random>

#include "apsolve/backup.hpp"
#include "apsolve/operators.hpp"
#include "baselines/common.hpp"

namespace apsolve {

using namespace baseline_detail;

namespace {

double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::vector<std::uint32_t> naive_actions(const Model& model, const BaselineOptions& o,
                                         StandardPiResult* out = nullptr) {
  StandardPiOptions po{o.limits, &model.available};
  StandardPiResult r = solve_standard_pi(model.transitions, model.reward, model.discount, po);
  std::vector<std::uint32_t> a = r.choice;  // every group has |A| rows: the choice is the action
  if (out) *out = std::move(r);
  return a;
}

BaselineSize solved_size(const Model& m) {
  return {m.num_states(), m.transitions.num_rows(), m.transitions.nnz(), m.transitions.bytes()};
}

// The available actions of each state (all of them without a mask): what pi(s) may be.
std::vector<std::vector<std::uint32_t>> available_actions(const Model& m) {
  std::vector<std::vector<std::uint32_t>> out(m.num_states());
  for (std::uint32_t s = 0; s < m.num_states(); ++s)
    for (std::uint32_t a = 0; a < m.num_actions(); ++a)
      if (m.is_available(m.row(s, a))) out[s].push_back(a);
  return out;
}

// The search's evaluations on one set of operators and one workspace, each warm-started from
// the tables it is handed; its caps (--max-iterations: evaluations, --max-sweeps: their sweeps
// together), stop flag and progress line (at most ten a second; the evaluations report none).
class Search {
public:
  Search(const Model& model, const BaselineOptions& o)
      : model_(model), o_(o), ops_(model, o.limits.threads), ws_(ops_.workspace()),
        choice_(choose_evaluation(model, o.limits.memory_bytes())),
        sweeps_per_evaluation_(solve_caps(model, o.limits).sweeps), t0_(std::chrono::steady_clock::now()) {
    if (o.limits.max_iterations || o.limits.max_sweeps || o.search_entries == 0) return;  // the user's caps rule
    // One cycle reads sum_t |S| X_t rows of mean length nnz / (|S| |A|).
    std::uint64_t rows = 0;
    for (std::uint32_t t = 0; t < model.period(); ++t) rows = add_sat(rows, mul_sat(model.num_states(), model.schedule.fixed_count(t)));
    const double per_cycle = std::max(1.0, double(rows) * double(model.transitions.nnz()) / double(std::max<std::uint64_t>(1, model.transitions.num_rows())));
    default_sweeps_ = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(double(o.search_entries) / per_cycle));
  }
  // Whether another evaluation may run; when not, status() says why.
  bool may_evaluate() {
    if (o_.limits.stop && o_.limits.stop->load()) status_ = Status::interrupted;
    else if (o_.limits.max_iterations && evaluations_ >= *o_.limits.max_iterations) status_ = Status::iteration_limit;
    else if (o_.limits.max_sweeps && sweeps_ >= *o_.limits.max_sweeps) status_ = Status::sweep_limit;
    else if (default_sweeps_ && sweeps_ >= default_sweeps_) status_ = Status::sweep_limit, default_reached_ = true;
    return status_ == Status::converged;
  }
  std::uint64_t default_sweeps() const { return default_sweeps_; }  // 0: the user's caps apply
  bool default_reached() const { return default_reached_; }
  // Exact objective of the persistent execution pi, from the tables W (replaced by pi's, and
  // `table_bound` by their certified bound); false (status() set) when the evaluation could not
  // certify it within what is left of the caps.
  bool score(const PeriodicPolicy& pi, ValueTables& W, double* value, double* table_bound = nullptr) {
    std::uint64_t budget = sweeps_per_evaluation_;
    if (o_.limits.max_sweeps) budget = std::min(budget, *o_.limits.max_sweeps - sweeps_);
    if (default_sweeps_) budget = std::min(budget, default_sweeps_ - std::min(default_sweeps_, sweeps_));
    const EvaluationStep step = evaluate_in_place(ops_, pi, W, choice_, o_.limits.tolerance, budget, o_.limits.stop,
                                                  o_.limits.memory_bytes(), ws_);
    ++evaluations_;
    sweeps_ = add_sat(sweeps_, step.sweeps);
    report();
    if (step.status != Status::converged) {
      status_ = step.status;
      default_reached_ = default_sweeps_ && sweeps_ >= default_sweeps_;
      return false;
    }
    *value = 0.0;
    for (std::uint32_t s = 0; s < model_.num_states(); ++s) *value += model_.initial[s] * W[0][s];
    if (table_bound) *table_bound = step.table_bound;
    return true;
  }
  const PhaseOperators& ops() const { return ops_; }
  Status status() const { return status_; }
  std::uint64_t evaluations() const { return evaluations_; }
  std::uint64_t sweeps() const { return sweeps_; }
  std::uint64_t screened() const { return screened_; }
  void count_screened() { ++screened_; }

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
  const PhaseOperators ops_;
  PhaseOperators::Workspace ws_;
  const EvaluationChoice choice_;
  const std::uint64_t sweeps_per_evaluation_;
  std::chrono::steady_clock::time_point t0_;
  std::uint64_t evaluations_ = 0, sweeps_ = 0, screened_ = 0, default_sweeps_ = 0;
  Status status_ = Status::converged;
  bool default_reached_ = false;
  double last_ = -1.0;
};

// Coordinate ascent from `a` (changed in place to the local optimum or where a cap stopped it);
// returns the objective of the final `a`, -inf when not even the start could be evaluated.
double ascend(const Model& model, const std::vector<std::vector<std::uint32_t>>& avail, Search& search,
              std::vector<std::uint32_t>& a) {
  const PhaseOperators& ops = search.ops();
  const Schedule& sc = model.schedule;
  const std::uint32_t S = model.num_states(), L = model.period(), A = model.num_actions();
  const double g = model.discount;
  PeriodicPolicy pi = stationary_policy(model, a);
  ValueTables W = ops.layout().zero_tables(), trial;
  double v = 0, bound = 0;
  if (!search.may_evaluate() || !search.score(pi, W, &v, &bound)) return -INFINITY;
  const auto margin = [](double value) { return 1e-12 * std::max(1.0, std::abs(value)); };
  std::vector<double> q(std::uint64_t{L} * A);
  struct Entry {
    std::uint32_t t;
    std::uint64_t i;
    std::uint32_t action;
  };
  std::vector<Entry> moved, undo;
  // The entries that pi(s) = b changes, with the range of their advantages under W.
  const auto changes = [&](std::uint32_t s, std::uint32_t b, double& low, double& high) {
    moved.clear();
    low = INFINITY, high = -INFINITY;
    for (std::uint32_t t = 0; t < L; ++t) {
      const std::uint32_t X = sc.fixed_count(t);
      for (std::uint32_t x = 0; x < X; ++x) {
        const std::uint64_t i = std::uint64_t{s} * X + x;
        const std::uint32_t act = executed_action(model, t, s, x, b);
        if (act == pi.actions[t][i]) continue;
        const double adv = q[std::uint64_t{t} * A + act] - W[t][i];
        low = std::min(low, adv), high = std::max(high, adv);
        moved.push_back({t, i, act});
      }
    }
  };
  const auto q_rows = [&](std::uint32_t s) {  // Q_t(s, .) = T_t W_{t+1} for every phase
    for (std::uint32_t t = 0; t < L; ++t) {
      const std::uint32_t u = ops.next_phase(t);
      const PhaseTables& next = ops.phase_tables(u);
      backup_state(model.transitions, model.reward.data(), g, s, W[u].data(), next.fixed_count, next.fixed_of.data(),
                   q.data() + std::uint64_t{t} * A);
    }
  };
  // Trial of the entries in `undo`'s complement: evaluates pi as changed, keeps it if it gains.
  const auto trial_gains = [&]() {
    trial = W;
    double w = 0, wb = 0;
    if (search.score(pi, trial, &w, &wb) && w > v + margin(v)) {
      std::swap(W, trial), v = w, bound = wb;
      return true;
    }
    for (const Entry& e : undo) pi.actions[e.t][e.i] = e.action;
    return false;
  };
  for (bool improved = true; improved && search.status() == Status::converged;) {
    improved = false;
    // Error of a computed advantage: W and the Q backed up from it are each within `bound`.
    const double slack = (1 + g) * bound;
    // 1. Every state's best move whose changed entries all gain, taken together.
    std::vector<std::uint32_t> next = a;
    undo.clear();
    for (std::uint32_t s = 0; s < S; ++s) {
      q_rows(s);
      double best_high = 0;
      for (std::uint32_t b : avail[s]) {
        double low, high;
        if (b == a[s]) continue;
        changes(s, b, low, high);
        if (moved.empty() || low < slack || high <= best_high) continue;
        best_high = high, next[s] = b;
      }
      if (next[s] == a[s]) continue;
      double low, high;
      changes(s, next[s], low, high);
      for (const Entry& e : moved) undo.push_back({e.t, e.i, pi.actions[e.t][e.i]}), pi.actions[e.t][e.i] = e.action;
    }
    if (!undo.empty() && search.may_evaluate()) {
      if (trial_gains()) {
        a = next, improved = true;
        continue;
      }
    } else {
      for (const Entry& e : undo) pi.actions[e.t][e.i] = e.action;
    }
    // 2. One state's action at a time, first improvement; a move that cannot gain is not evaluated.
    for (std::uint32_t s = 0; s < S && search.status() == Status::converged; ++s) {
      q_rows(s);
      for (std::uint32_t b : avail[s]) {
        if (b == a[s]) continue;
        double low, high;
        changes(s, b, low, high);
        if (moved.empty() || high + (1 + g) * bound <= (1 - g) * margin(v)) {
          search.count_screened();
          continue;
        }
        if (!search.may_evaluate()) break;
        undo.clear();
        for (const Entry& e : moved) undo.push_back({e.t, e.i, pi.actions[e.t][e.i]}), pi.actions[e.t][e.i] = e.action;
        if (trial_gains()) {
          a[s] = b, improved = true;
          q_rows(s);  // W moved: the next moves of s are screened against the new tables
        }
      }
    }
  }
  return v;
}

// What naive and stationary hold besides the model: the induced periodic policy, the
// evaluation's tables (two sets: the incumbent's and a trial's) and workspace, and a few
// per-state vectors (choices, standard PI values).
BaselineSize stationary_size(const Model& m, const BaselineOptions& o) {
  BaselineSize z = solved_size(m);
  z.bytes = add_sat(add_sat(mul_sat(value_table_bytes(m), 2), solver_bytes(m, o.limits)), mul_sat(m.num_states(), 4 * 3 + 8 + 4));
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
  res.policy = stationary_policy(model, actions);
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
  const std::uint32_t S = model.num_states();
  const std::vector<std::vector<std::uint32_t>> avail = available_actions(model);
  BaselineResult res;
  res.method = "stationary";
  res.solved = solved_size(model);
  std::vector<std::uint32_t> best;
  double best_value = -INFINITY;
  Search search(model, options);
  // prod_s |available(s)| <= limit, computed without overflow.
  std::uint64_t count = 1;
  for (std::uint32_t s = 0; s < S && count <= options.enumeration_limit; ++s) count = mul_sat(count, avail[s].size());
  const bool enumerate = count <= options.enumeration_limit;
  if (enumerate) {
    std::vector<std::uint32_t> a(S, 0);
    ValueTables W;
    double v = 0;
    for (std::uint64_t code = 0; code < count && search.may_evaluate(); ++code) {
      std::uint64_t c = code;
      for (std::uint32_t s = 0; s < S; ++s) a[s] = avail[s][c % avail[s].size()], c /= avail[s].size();
      W = search.ops().layout().zero_tables();  // from zero: ties between policies resolve alike on every run
      if (!search.score(stationary_policy(model, a), W, &v)) break;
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
        for (std::uint32_t s = 0; s < S; ++s) a[s] = avail[s][rng() % avail[s].size()];
      }
      // A cap or a signal ends the ascent where it is: the best policy so far is kept.
      const double v = ascend(model, avail, search, a);
      if (v > best_value) best_value = v, best = a;
    }
  }
  if (best.empty())  // stopped before the first evaluation finished
    for (std::uint32_t s = 0; s < S; ++s) best.push_back(avail[s][0]);
  res.extra["search"] = enumerate ? "enumeration" : "coordinate ascent";
  res.extra["evaluations"] = search.evaluations();
  if (!enumerate) res.extra["moves_screened_out"] = search.screened();
  res.extra["search_sweeps"] = search.sweeps();
  if (search.default_sweeps())  // no cap of the user's: the default one, and whether it stopped the search
    res.extra["search_cap"] = {{"sweeps", search.default_sweeps()}, {"entries", options.search_entries},
                               {"reached", search.default_reached()}};
  res.extra["stationary_policy"] = best;
  res.policy = stationary_policy(model, best);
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

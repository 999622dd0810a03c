#include "apsolve/operators.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <stdexcept>

#include <fmt/format.h>

#include "apsolve/backup.hpp"

namespace apsolve {

namespace {
constexpr std::uint64_t kParallelEntries = 1u << 15;

// States ahead of the evaluation sweep whose selected rows are prefetched: enough to cover
// DRAM latency at about 20 entries per row, few enough to stay in L1.
constexpr std::uint32_t kPrefetchAhead = 6;

// always_inline: GCC 12 finds an out-of-line prefetch-only function pure and deletes its calls.
[[gnu::always_inline]] inline void prefetch_rows(const TransitionMatrix& P, std::uint64_t first_row, const std::uint32_t* actions,
                   std::uint32_t count) {
  for (std::uint32_t k = 0; k < count; ++k) {
    const std::uint64_t r = first_row + actions[k];
    const std::uint64_t j0 = P.row_start[r], j1 = P.row_start[r + 1];
    for (std::uint64_t j = j0; j < j1; j += 16) __builtin_prefetch(P.column.data() + j);
    for (std::uint64_t j = j0; j < j1; j += 8) __builtin_prefetch(P.value.data() + j);
  }
}

// max over the free parts f of q[compose(t, x, f)]: the inner step of Eq. 8 and Eq. 11.
double best_free(const double* q, const PhaseTables& cur, std::uint32_t x) {
  const double* qx = q + cur.fixed_base[x];
  double best = -std::numeric_limits<double>::infinity();
  for (std::uint32_t f = 0; f < cur.free_count; ++f) best = std::max(best, qx[cur.free_offset[f]]);
  return best;
}
}  // namespace

// Q_t(s, .) for every action from the next phase's table (the kernel over a whole group).
std::uint64_t PhaseOperators::q_row(const PhaseTables& next, std::uint32_t s, const double* Wn, double* q) const {
  backup_state(model_->transitions, model_->reward.data(), model_->discount, s, Wn,
               next.fixed_count, next.fixed_of.data(), q);
  const auto& rs = model_->transitions.row_start;
  const std::uint64_t A = model_->num_actions();
  return rs[(s + 1) * A] - rs[s * A];  // the group's entries, every one read by the kernel
}

PhaseOperators::PhaseOperators(const Model& model, unsigned threads, std::uint32_t columns)
    : model_(&model), threads_(threads == 0 ? std::max(1, omp_get_max_threads()) : threads),
      columns_(columns == 0 ? model.num_states() : columns) {
  if (columns_ < model.num_states())
    throw std::invalid_argument(fmt::format("{} table columns for {} states", columns_, model.num_states()));
  const Schedule& sc = model.schedule;
  std::map<std::uint64_t, std::uint32_t> class_of_mask;
  class_of_.resize(sc.period());
  for (std::uint32_t t = 0; t < sc.period(); ++t) {
    const std::uint64_t mask = sc.free_mask(t);
    auto [it, inserted] = class_of_mask.try_emplace(mask, static_cast<std::uint32_t>(tables_.size()));
    if (inserted) tables_.emplace_back().fill(sc, t);
    class_of_[t] = it->second;
  }
  const TransitionMatrix& P = model.transitions;
  for (std::uint64_t r = 0; r < P.num_rows(); ++r)
    max_row_nnz_ = std::max(max_row_nnz_, P.row_start[r + 1] - P.row_start[r]);
  for (double r : model.reward) max_abs_reward_ = std::max(max_abs_reward_, std::abs(r));
  q_.assign(std::uint64_t{threads_} * model.num_actions(), 0.0);
  if (sc.period() == 1) scratch_.resize(columns_);
}

double PhaseOperators::contraction_modulus() const { return std::pow(model_->discount, period()); }

PeriodicPolicy PhaseOperators::initial_policy() const {
  PeriodicPolicy pi;
  pi.actions.resize(period());
  for (std::uint32_t t = 0; t < period(); ++t) {
    const PhaseTables& cur = phase_tables(t);
    pi.actions[t].resize(std::uint64_t{model_->num_states()} * cur.fixed_count);
    for (std::uint64_t i = 0; i < pi.actions[t].size(); ++i) pi.actions[t][i] = cur.fixed_base[i % cur.fixed_count];
  }
  return pi;
}

PeriodicPolicy PhaseOperators::random_policy(std::uint64_t seed) const {
  std::mt19937_64 rng(seed);
  PeriodicPolicy pi = initial_policy();
  for (std::uint32_t t = 0; t < period(); ++t) {
    const PhaseTables& cur = phase_tables(t);
    for (std::uint32_t& a : pi.actions[t]) a += cur.free_offset[rng() % cur.free_count];
  }
  return pi;
}

void PhaseOperators::check_shape(const PeriodicPolicy& pi) const {
  if (pi.period() != period())
    throw std::invalid_argument(fmt::format("policy has {} phase tables, the model's period is {}", pi.period(), period()));
  for (std::uint32_t t = 0; t < period(); ++t) {
    const std::uint64_t want = std::uint64_t{model_->num_states()} * fixed_count(t);
    if (pi.actions[t].size() != want)
      throw std::invalid_argument(fmt::format("policy table of phase {} has {} entries, expected {}", t, pi.actions[t].size(), want));
    for (std::uint32_t a : pi.actions[t])
      if (a >= model_->num_actions())
        throw std::invalid_argument(fmt::format("policy table of phase {} holds action {} >= |A| = {}", t, a, model_->num_actions()));
  }
}

// With L = 1 a phase reads the table it writes; a snapshot keeps the sweep race-free.
const double* PhaseOperators::snapshot(const std::vector<double>& table) const {
  if (scratch_.size() < table.size()) scratch_.resize(table.size());
  std::copy(table.begin(), table.end(), scratch_.begin());
  return scratch_.data();
}

std::uint64_t PhaseOperators::workspace_bytes(const Model& model, unsigned threads) {
  const Schedule& sc = model.schedule;
  const std::uint64_t per_class = (std::uint64_t{sc.num_actions()} * 3 + 2) * 4;
  const std::uint64_t classes = std::min<std::uint64_t>(sc.period(), 64);
  return std::uint64_t{std::max(threads, 2u)} * sc.num_actions() * 8 + classes * per_class +
         std::uint64_t{model.num_states()} * 8;
}

ValueTables PhaseOperators::zero_tables() const {
  ValueTables W(period());
  for (std::uint32_t t = 0; t < period(); ++t)
    W[t].assign(std::uint64_t{columns_} * fixed_count(t), 0.0);
  return W;
}

// O(1) per phase: the tables handed in have this operator's layout (a wrong one would be read
// out of bounds by the loops below).
void PhaseOperators::check_phase(std::uint32_t t, const ValueTables& W, const PeriodicPolicy* pi) const {
  const std::uint64_t S = model_->num_states(), C = columns_;
  const std::uint32_t u = next_phase(t);
  if (t >= period() || u >= period() || W.size() != period() || W[t].size() != C * fixed_count(t) ||
      W[u].size() != C * fixed_count(u) || (pi && (pi->period() != period() || pi->actions[t].size() != S * fixed_count(t))))
    throw std::invalid_argument(fmt::format("phase {}: value or policy table does not match the operators' layout", t));
}

// Runs fn(s, q) for every state in parallel; fn returns the stats of its state.
template <class RowFn>
SweepStats PhaseOperators::for_states(RowFn&& fn) const {
  const std::int64_t S = model_->num_states();
  const std::uint64_t A = model_->num_actions();
  double max_change = 0.0, max_gain = 0.0;
  std::uint64_t changed = 0, entries = 0, candidates = 0;
  // Small phases run on one thread: a parallel region costs more than their whole sweep.
  const bool parallel = threads_ > 1 && model_->transitions.nnz() >= kParallelEntries;
#pragma omp parallel if (parallel) num_threads(threads_) reduction(max : max_change, max_gain) \
    reduction(+ : changed, entries, candidates)
  {
    double* q = q_.data() + std::uint64_t(omp_get_thread_num()) * A;
#pragma omp for schedule(static)
    for (std::int64_t s = 0; s < S; ++s) {
      const SweepStats st = fn(static_cast<std::uint32_t>(s), q);
      max_change = std::max(max_change, st.max_change);
      max_gain = std::max(max_gain, st.max_gain);
      changed += st.changed;
      entries += st.entries;
      candidates += st.candidates;
    }
  }
  return {max_change, changed, max_gain, entries, candidates};
}

WorkCounts WorkCounts::since(const WorkCounts& b) const {
  return {evaluation_phases - b.evaluation_phases, optimal_phases - b.optimal_phases,
          improvement_phases - b.improvement_phases, evaluation_entries - b.evaluation_entries,
          optimal_entries - b.optimal_entries, improvement_entries - b.improvement_entries,
          candidates - b.candidates};
}

SweepStats PhaseOperators::evaluate_phase(std::uint32_t t, const PeriodicPolicy& pi,
                                          ValueTables& W, const SelectedRows* rows) const {
  check_phase(t, W, &pi);
  const std::uint32_t u = next_phase(t);
  const PhaseTables& next = phase_tables(u);
  const std::uint32_t X = fixed_count(t);
  const Model& m = *model_;
  const std::uint64_t A = m.num_actions();
  const double* Wn = u == t ? snapshot(W[u]) : W[u].data();
  double* Wt = W[t].data();
  const std::uint32_t* act = pi.actions[t].data();
  const std::uint32_t S = m.num_states();
  const SelectedRows::Phase* sel = rows && !rows->phase.empty() ? &rows->phase.at(t) : nullptr;
  if (sel && sel->rows.num_rows() != std::uint64_t{S} * X)
    throw std::invalid_argument(fmt::format("phase {}: the selected rows do not match the policy's layout", t));
  const auto& rs = m.transitions.row_start;
  const SweepStats all = for_states([&](std::uint32_t s, double* q) {
    const std::uint64_t i0 = std::uint64_t{s} * X;
    SweepStats st;
    if (sel) {
      backup_state(sel->rows, sel->reward.data(), m.discount, s, Wn, next.fixed_count, sel->next_fixed.data() + i0, q);
      st.entries += sel->rows.row_start[i0 + X] - sel->rows.row_start[i0];
    } else {
      // The policy picks one row in every group, so the rows it reads are not contiguous and
      // the hardware prefetcher loses the stream at each: fetch a later state's rows now.
      if (s + kPrefetchAhead < S) prefetch_rows(m.transitions, (s + kPrefetchAhead) * A, act + std::uint64_t{s + kPrefetchAhead} * X, X);
      for (std::uint32_t x = 0; x < X; ++x) {
        const std::uint32_t a = act[i0 + x];
        q[x] = backup_row(m.transitions, m.reward.data(), m.discount, s * A + a, Wn + next.fixed_of[a], next.fixed_count);
        st.entries += rs[s * A + a + 1] - rs[s * A + a];
      }
    }
    for (std::uint64_t i = i0, ie = i0 + X; i < ie; ++i) {
      const double v = q[i - i0];
      st.max_change = std::max(st.max_change, std::abs(v - Wt[i]));
      Wt[i] = v;
    }
    return st;
  });
  ++work_.evaluation_phases, work_.evaluation_entries += all.entries;
  return all;
}

bool PhaseOperators::select_rows(const PeriodicPolicy& pi, SelectedRows& rows, std::uint64_t max_bytes) const {
  check_shape(pi);
  const Model& m = *model_;
  const TransitionMatrix& P = m.transitions;
  const std::uint64_t A = m.num_actions(), S = m.num_states();
  std::vector<std::uint64_t> entries(period(), 0);
  std::uint64_t bytes = 0;
  for (std::uint32_t t = 0; t < period(); ++t) {
    const std::uint64_t X = fixed_count(t);
    for (std::uint64_t k = 0; k < S * X; ++k) {
      const std::uint64_t r = (k / X) * A + pi.actions[t][k];
      entries[t] += P.row_start[r + 1] - P.row_start[r];
    }
    // columns and probabilities; row offsets, rewards and column offsets; group offsets
    bytes += entries[t] * 12 + (S * X + 1) * 20 + (S + 1) * 8;
  }
  if (bytes > max_bytes) {
    rows.phase.clear();
    return false;
  }
  rows.phase.resize(period());
  for (std::uint32_t t = 0; t < period(); ++t) {
    const std::uint64_t X = fixed_count(t);
    const PhaseTables& next = phase_tables(next_phase(t));
    SelectedRows::Phase& ph = rows.phase[t];
    TransitionMatrix& Q = ph.rows;
    Q.group_start.resize(S + 1);
    for (std::uint64_t s = 0; s <= S; ++s) Q.group_start[s] = s * X;
    Q.row_start.resize(S * X + 1);
    Q.column.resize(entries[t]);
    Q.value.resize(entries[t]);
    ph.reward.resize(S * X);
    ph.next_fixed.resize(S * X);
    std::uint64_t j = 0;
    Q.row_start[0] = 0;
    for (std::uint64_t k = 0; k < S * X; ++k) {
      const std::uint32_t a = pi.actions[t][k];
      const std::uint64_t r = (k / X) * A + a, j0 = P.row_start[r], j1 = P.row_start[r + 1];
      std::copy(P.column.begin() + j0, P.column.begin() + j1, Q.column.begin() + j);
      std::copy(P.value.begin() + j0, P.value.begin() + j1, Q.value.begin() + j);
      j += j1 - j0;
      Q.row_start[k + 1] = j;
      ph.reward[k] = m.reward[r];
      ph.next_fixed[k] = next.fixed_of[a];
    }
  }
  return true;
}

SweepStats PhaseOperators::optimal_phase(std::uint32_t t, ValueTables& W) const {
  check_phase(t, W, nullptr);
  const std::uint32_t u = next_phase(t);
  const PhaseTables& next = phase_tables(u);
  const PhaseTables& cur = phase_tables(t);
  const double* Wn = u == t ? snapshot(W[u]) : W[u].data();
  double* Wt = W[t].data();
  const SweepStats all = for_states([&](std::uint32_t s, double* q) {
    SweepStats st;
    st.entries = q_row(next, s, Wn, q);
    for (std::uint32_t x = 0; x < cur.fixed_count; ++x) {
      const double best = best_free(q, cur, x);
      st.candidates += cur.free_count;
      double& w = Wt[std::uint64_t{s} * cur.fixed_count + x];
      st.max_change = std::max(st.max_change, std::abs(best - w));
      w = best;
    }
    return st;
  });
  ++work_.optimal_phases, work_.optimal_entries += all.entries, work_.candidates += all.candidates;
  return all;
}

SweepStats PhaseOperators::improve_phase(std::uint32_t t, const ValueTables& W,
                                         PeriodicPolicy& pi, double tie,
                                         bool keep_incumbent) const {
  check_phase(t, W, &pi);
  const std::uint32_t u = next_phase(t);
  const PhaseTables& next = phase_tables(u);
  const PhaseTables& cur = phase_tables(t);
  const double* Wn = W[u].data();
  std::uint32_t* act = pi.actions[t].data();
  const SweepStats all = for_states([&](std::uint32_t s, double* q) {
    SweepStats st;
    st.entries = q_row(next, s, Wn, q);
    for (std::uint32_t x = 0; x < cur.fixed_count; ++x) {
      const std::uint32_t base = cur.fixed_base[x];
      const double best = best_free(q, cur, x);
      st.candidates += cur.free_count;
      std::uint32_t& a = act[std::uint64_t{s} * cur.fixed_count + x];
      st.max_gain = std::max(st.max_gain, best - q[a]);
      if (keep_incumbent && q[a] >= best - tie) continue;
      std::uint32_t f = 0;
      while (q[base + cur.free_offset[f]] < best - tie) ++f;
      const std::uint32_t chosen = base + cur.free_offset[f];
      st.changed += chosen != a;
      a = chosen;
    }
    return st;
  });
  ++work_.improvement_phases, work_.improvement_entries += all.entries, work_.candidates += all.candidates;
  return all;
}

SweepStats PhaseOperators::improve_phase_plain(std::uint32_t t, const ValueTables& W,
                                               PeriodicPolicy& pi) const {
  check_phase(t, W, &pi);
  const std::uint32_t u = next_phase(t);
  const PhaseTables& next = phase_tables(u);
  const Schedule& sc = model_->schedule;
  const Model& m = *model_;
  const std::uint32_t A = m.num_actions(), X = fixed_count(t);
  if (pi.actions[t].size() != std::uint64_t{m.num_states()} * sc.fixed_count(t) || X != sc.fixed_count(t))
    throw std::invalid_argument("improve_phase_plain: the policy's layout is not the model schedule's");
  const double* Wn = W[u].data();
  std::uint32_t* act = pi.actions[t].data();
  const SweepStats all = for_states([&](std::uint32_t s, double* q) {
    SweepStats st;
    st.entries = q_row(next, s, Wn, q);
    st.candidates = std::uint64_t{A} * A;
    for (std::uint32_t prev = 0; prev < A; ++prev) {
      std::uint32_t best_a = 0;
      double best = -std::numeric_limits<double>::infinity();
      for (std::uint32_t proposal = 0; proposal < A; ++proposal) {
        const std::uint32_t a = sc.project_action(t, prev, proposal);
        if (q[a] > best) best = q[a], best_a = a;
      }
      std::uint32_t& slot = act[std::uint64_t{s} * X + sc.fixed_part(t, prev)];
      st.changed += slot != best_a;
      slot = best_a;
    }
    return st;
  });
  ++work_.improvement_phases, work_.improvement_entries += all.entries, work_.candidates += all.candidates;
  return all;
}

void PhaseOperators::q_table(std::uint32_t t, const ValueTables& W, std::vector<double>& Q) const {
  check_phase(t, W, nullptr);
  const std::uint32_t u = next_phase(t);
  const PhaseTables& next = phase_tables(u);
  const Model& m = *model_;
  const std::uint64_t A = m.num_actions();
  Q.resize(std::uint64_t{m.num_states()} * A);
  for (std::uint32_t s = 0; s < m.num_states(); ++s) q_row(next, s, W[u].data(), Q.data() + s * A);
}

double PhaseOperators::evaluation_cycle(const PeriodicPolicy& pi, ValueTables& W, const SelectedRows* rows) const {
  double change = 0.0;
  for (std::uint32_t t = period(); t-- > 0;) change = evaluate_phase(t, pi, W, rows).max_change;
  return change;
}

double PhaseOperators::optimal_cycle(ValueTables& W) const {
  double change = 0.0;
  for (std::uint32_t t = period(); t-- > 0;) change = optimal_phase(t, W).max_change;
  return change;
}

double PhaseOperators::rounding_allowance(double scale) const {
  const double u = std::numeric_limits<double>::epsilon() / 2;  // unit roundoff
  const double gL = contraction_modulus();
  // u * R + u * V rather than u * (R + V): rewards near the largest double must not overflow.
  return double(max_row_nnz_ + 3) * period() * (u * max_abs_reward_ + u * scale) / (1.0 - gL);
}

}  // namespace apsolve

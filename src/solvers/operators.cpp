#include "apsolve/operators.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <stdexcept>
#include <type_traits>

#include <fmt/format.h>

#include "apsolve/backup.hpp"
#include "apsolve/big_memory.hpp"
#include "solvers/elimination.hpp"
#include "solvers/reduction.hpp"

namespace apsolve {

namespace {
constexpr std::uint64_t kParallelEntries = 1u << 15;

// States ahead of the evaluation sweep whose selected rows are prefetched: enough to cover
// DRAM latency at about 20 entries per row, few enough to stay in L1.
constexpr std::uint32_t kPrefetchAhead = 6;
// Where the table an evaluation sweep gathers from is beyond the caches (10^7 states: 80 MB),
// the gathers of the rows kGatherAhead states ahead are prefetched: the out-of-order window
// holds about three states' 20 gathers, too few to cover DRAM latency; 2-4 states ahead took
// 12 % less CPU time per sweep over the model's rows at 10^7 states and 20 % over the copy, 6
// and 10 ahead less, and at 10^6 states (8 MB, in cache) the prefetches cost a quarter more
// CPU time (bench/results/ladder.md, run 13). The rows
// themselves are then prefetched kGatherAhead states further ahead, so that the gathers'
// columns are in cache when their prefetch reads them.
constexpr std::uint32_t kGatherAhead = 4;
constexpr std::uint64_t kGatherPrefetchBytes = std::uint64_t{32} << 20;

// always_inline: GCC 12 finds an out-of-line prefetch-only function pure and deletes its calls.
[[gnu::always_inline]] inline void prefetch_row(const TransitionMatrix& P, std::uint64_t r) {
  const std::uint64_t j0 = P.row_start()[r], j1 = P.row_start()[r + 1];
  if (j0 == j1) return;
  for (std::uint64_t j = j0; j < j1; j += 16) __builtin_prefetch(P.column().data() + j);
  for (std::uint64_t j = j0; j < j1; j += 8) __builtin_prefetch(P.value().data() + j);
  __builtin_prefetch(P.column().data() + j1 - 1), __builtin_prefetch(P.value().data() + j1 - 1);  // a row's last line
}
[[gnu::always_inline]] inline void prefetch_rows(const TransitionMatrix& P, std::uint64_t first_row, const std::uint32_t* actions,
                   std::uint32_t count) {
  for (std::uint32_t k = 0; k < count; ++k) prefetch_row(P, first_row + actions[k]);
}

// The model row of policy entry k = s X + x (pi's action a at state s): s |A| + a. X = 1 (every
// factor free) needs no division, which small models' row copies would wait on.
std::uint64_t model_row(std::int64_t k, std::uint64_t X, std::uint64_t A, const std::uint32_t* act) {
  return (X == 1 ? std::uint64_t(k) : std::uint64_t(k) / X) * A + act[k];
}

// One state's (or thread's) sweep statistics into a phase's.
void merge(SweepStats& into, const SweepStats& st) {
  into.change.low = std::min(into.change.low, st.change.low), into.change.high = std::max(into.change.high, st.change.high);
  into.max_gain = std::max(into.max_gain, st.max_gain);
  into.changed += st.changed, into.entries += st.entries, into.candidates += st.candidates;
  into.eliminated_entries += st.eliminated_entries, into.eliminated_candidates += st.eliminated_candidates;
}

// The per-thread row buffers start a cache-line pair apart: adjacent threads writing q[] into
// one line would make every state's backup a coherence miss (false sharing).
constexpr std::uint64_t kRowStride = 16;  // doubles: 128 bytes
std::uint64_t row_stride(std::uint64_t actions) { return (actions + kRowStride - 1) / kRowStride * kRowStride; }
}  // namespace

// Q_t(s, .) for every action from the next phase's table (the kernel over a whole group).
std::uint64_t PhaseOperators::q_row(const PhaseTables& next, std::uint32_t s, const double* Wn, double* q) const {
  backup_state(model_->transitions, model_->reward.data(), model_->discount, s, Wn,
               next.fixed_count, next.fixed_of.data(), q);
  const auto& rs = model_->transitions.row_start();
  const std::uint64_t A = model_->num_actions();
  if (model_->has_mask())  // an unavailable pair is never a candidate (contract, "next": null)
    for (std::uint64_t a = 0, r = s * A; a < A; ++a, ++r)
      if (!model_->available[r]) q[a] = -std::numeric_limits<double>::infinity();
  return rs[(s + 1) * A] - rs[s * A];  // the group's entries, every one read by the kernel
}

// Q_t(s, a) for the actions `skips` does not skip at s (`local`: its pass-local test applies)
// and the incumbents; -inf for the rest, which no max or choice then picks.
void PhaseOperators::q_row_surviving(const PhaseTables& next, std::uint32_t s, const double* Wn, const RowSkips& skips,
                                     bool local, double* q, SweepStats& st) const {
  const Model& m = *model_;
  const TransitionMatrix& P = m.transitions;
  const auto& rs = P.row_start();
  const std::uint32_t A = m.num_actions();
  const std::uint64_t r0 = std::uint64_t{s} * A;
  const auto row = [&](std::uint32_t a) {
    q[a] = backup_row(P, m.reward.data(), m.discount, r0 + a, Wn + next.fixed_of[a], next.fixed_count);
    st.entries += rs[r0 + a + 1] - rs[r0 + a];
    ++st.candidates;
  };
  for (std::uint32_t a = 0; a < A; ++a) {
    if (skips.skipped(s, a, local)) q[a] = -std::numeric_limits<double>::infinity();
    else row(a);
  }
  const std::uint32_t* incumbents = skips.incumbents + std::uint64_t{s} * skips.X;
  for (std::uint32_t x = 0; x < skips.X; ++x)  // an eliminated incumbent is still compared: its gain is real
    if (const std::uint32_t a = incumbents[x]; skips.skipped(s, a, local)) row(a);
  st.eliminated_entries = rs[r0 + A] - rs[r0] - st.entries;
  st.eliminated_candidates = A - st.candidates;
}

PhaseOperators::PhaseOperators(const Model& model, unsigned threads, std::uint32_t columns)
    : model_(&model), threads_(threads == 0 ? std::max(1, omp_get_max_threads()) : threads),
      layout_(model.schedule, model.num_states(), columns) {
  const Schedule& sc = model.schedule;
  std::map<std::uint64_t, std::uint32_t> class_of_mask;
  class_of_.resize(sc.period());
  for (std::uint32_t t = 0; t < sc.period(); ++t) {
    const std::uint64_t mask = sc.free_mask(t);
    auto [it, inserted] = class_of_mask.try_emplace(mask, static_cast<std::uint32_t>(tables_.size()));
    if (inserted) tables_.emplace_back().fill(sc, t);
    class_of_[t] = it->second;
  }
  max_row_nnz_ = model.transitions.max_row_length();
  if (model.has_mask()) {
    every_action_.resize(sc.num_actions());
    for (std::uint32_t a = 0; a < sc.num_actions(); ++a) every_action_[a] = a;
  }
  for (double r : model.reward) max_abs_reward_ = std::max(max_abs_reward_, std::abs(r));
  modulus_ = std::pow(model.discount, model.period());  // every cycle's bound needs it
}

PhaseOperators::Workspace PhaseOperators::workspace() const {
  Workspace ws;
  ws.rows.assign(std::uint64_t{threads_} * row_stride(model_->num_actions()), 0.0);
  // Huge pages as for W itself, collapsed where the faults did not get them: with 4 KiB pages
  // the sweeps' and the pass's random gathers from the snapshot (80 MB at 10^7 states) miss
  // the TLB at nearly every entry (bench/results/evaluation-sweep.md, ladder.md run 11).
  if (period() == 1) resize_big(ws.scratch, layout_.columns(), threads_, BigAccess::gathered);
  return ws;
}

double PhaseOperators::contraction_modulus() const { return modulus_; }

// With L = 1 a phase reads the table it writes; a snapshot keeps the sweep race-free. for_states
// fills it on the sweep's own threads (a serial copy of W_0 cost the cycle a few percent).
const double* PhaseOperators::snapshot(std::span<const double> table, Workspace& ws) const {
  if (ws.scratch.size() < table.size())
    throw std::invalid_argument("the workspace was not made by these operators' workspace()");
  return ws.scratch.data();
}

std::uint64_t PhaseOperators::workspace_bytes(const Model& model, unsigned threads, bool elimination) {
  const Schedule& sc = model.schedule;
  const std::uint64_t per_class = (std::uint64_t{sc.num_actions()} * 3 + 2) * 4;
  const std::uint64_t classes = std::min<std::uint64_t>(sc.period(), 64);
  // Elimination: two ceil(|A| / 8)-byte masks (eliminated, chosen) and |A| gap codes per phase
  // and state, |A| codes per state that a pass writes, and a copy of the value tables (sum over
  // phases of |S| X_t doubles).
  std::uint64_t masks = 0;
  if (elimination) {
    masks = (2 * ((std::uint64_t{sc.num_actions()} + 7) / 8) + sc.num_actions()) * sc.period() * model.num_states() +
            std::uint64_t{sc.num_actions()} * model.num_states();  // the codes a pass writes
    for (std::uint32_t t = 0; t < sc.period(); ++t) masks += std::uint64_t{model.num_states()} * sc.fixed_count(t) * 8;
  }
  return std::uint64_t{std::max(threads, 2u)} * row_stride(sc.num_actions()) * 8 + classes * per_class +
         std::uint64_t{model.num_states()} * 8 + masks;
}

// O(1) per phase call (L may be 10^6): the tables this phase reads and writes have the
// layout's shapes, and the phase tables the loops below index them by agree with it (either
// mismatch would be read out of bounds). On a mismatch the layout's check says which; the
// policy's entries are checked once per evaluation or solve, not per sweep.
void PhaseOperators::check_phase(std::uint32_t t, const ValueTables& W, const PeriodicPolicy* pi) const {
  const std::uint32_t u = next_phase(t);
  if (t >= period() || u >= period() || fixed_count(t) != layout_.fixed_count(t) || fixed_count(u) != layout_.fixed_count(u))
    throw std::invalid_argument(fmt::format("phase {}: the operators' phase tables do not follow their table layout", t));
  const bool shaped = W.size() == period() && W[t].size() == layout_.table_size(t) && W[u].size() == layout_.table_size(u) &&
                      (!pi || (pi->period() == period() && pi->actions[t].size() == layout_.policy_size(t)));
  if (shaped) return;
  layout_.check(W);
  if (pi) layout_.check(*pi, false);
}

// Runs fn(s, q) for every state in parallel; fn returns the stats of its state.
template <class RowFn>
SweepStats PhaseOperators::for_states(Workspace& ws, RowFn&& fn, std::span<const double> snap) const {
  const std::int64_t S = model_->num_states();
  const std::uint64_t A = row_stride(model_->num_actions());
  if (ws.rows.size() < threads_ * A)
    throw std::invalid_argument("the workspace was not made by these operators' workspace()");
  SweepStats all;
  // Small phases run on one thread, outside any parallel region: entering one (even with one
  // thread) costs more than their whole sweep, and a tiny solve makes hundreds of them.
  if (threads_ == 1 || model_->transitions.nnz() < kParallelEntries) {
    if (!snap.empty()) std::copy(snap.begin(), snap.end(), ws.scratch.begin());
    SweepStats mine;  // not the returned object, so its fields can stay in registers
    for (std::int64_t s = 0; s < S; ++s) merge(mine, fn(static_cast<std::uint32_t>(s), ws.rows.data()));
    return mine;
  }
#pragma omp parallel num_threads(threads_)
  {
    SweepStats mine;  // merged in any order: minima, maxima and integer sums
    double* q = ws.rows.data() + std::uint64_t(omp_get_thread_num()) * A;
    if (!snap.empty()) {
      const std::int64_t n = std::int64_t(snap.size());
      double* to = ws.scratch.data();
#pragma omp for schedule(static)
      for (std::int64_t i = 0; i < n; ++i) to[i] = snap[i];  // the implied barrier: copied before read
    }
#pragma omp for schedule(static) nowait
    for (std::int64_t s = 0; s < S; ++s) merge(mine, fn(static_cast<std::uint32_t>(s), q));
#pragma omp critical(apsolve_for_states)
    merge(all, mine);
  }
  return all;
}

SweepStats PhaseOperators::evaluate_phase(std::uint32_t t, const PeriodicPolicy& pi,
                                          ValueTables& W, Workspace& ws, const SelectedRows* rows) const {
  check_phase(t, W, &pi);
  const std::uint32_t u = next_phase(t);
  const PhaseTables& next = phase_tables(u);
  const std::uint32_t X = fixed_count(t);
  const Model& m = *model_;
  const std::uint64_t A = m.num_actions();
  const double* Wn = u == t ? snapshot(W[u], ws) : W[u].data();
  const std::span<const double> snap = u == t ? std::span<const double>(W[u]) : std::span<const double>();
  double* Wt = W[t].data();
  const std::uint32_t* act = pi.actions[t].data();
  const std::uint32_t S = m.num_states();
  const SelectedRows::Phase* sel = rows && !rows->phase.empty() ? &rows->phase.at(t) : nullptr;
  if (sel && sel->rows.num_rows() != std::uint64_t{S} * X)
    throw std::invalid_argument(fmt::format("phase {}: the selected rows do not match the policy's layout", t));
  const auto& rs = m.transitions.row_start();
  const std::uint32_t ahead = W[u].size() * sizeof(double) >= kGatherPrefetchBytes ? kGatherAhead : 0;
  // Inlined into for_states' loops (GCC 12 keeps it out of line): a call and a returned
  // SweepStats per state cost as much as a short row's backup (20 % of a 200-state solve).
  const SweepStats all = for_states(ws, [&](std::uint32_t s, double* q) __attribute__((always_inline)) {
    const std::uint64_t i0 = std::uint64_t{s} * X;
    SweepStats st;
    if (sel) {
      if (ahead && s + ahead < S)
        for (std::uint64_t r = std::uint64_t{s + ahead} * X, re = r + X; r < re; ++r)
          prefetch_gathers(sel->rows, r, Wn + sel->next_fixed[r], next.fixed_count);
      backup_state(sel->rows, sel->reward.data(), m.discount, s, Wn, next.fixed_count, sel->next_fixed.data() + i0, q);
      st.entries += sel->rows.row_start()[i0 + X] - sel->rows.row_start()[i0];
    } else {
      // The policy picks one row in every group, so the rows it reads are not contiguous and
      // the hardware prefetcher loses the stream at each: fetch a later state's rows now.
      if (const std::uint32_t far = s + kPrefetchAhead + ahead; far < S) prefetch_rows(m.transitions, std::uint64_t{far} * A, act + std::uint64_t{far} * X, X);
      if (ahead && s + ahead < S)
        for (std::uint64_t k = std::uint64_t{s + ahead} * X, ke = k + X; k < ke; ++k)
          prefetch_gathers(m.transitions, std::uint64_t{s + ahead} * A + act[k], Wn + next.fixed_of[act[k]], next.fixed_count);
      for (std::uint32_t x = 0; x < X; ++x) {
        const std::uint32_t a = act[i0 + x];
        q[x] = backup_row(m.transitions, m.reward.data(), m.discount, s * A + a, Wn + next.fixed_of[a], next.fixed_count);
        st.entries += rs[s * A + a + 1] - rs[s * A + a];
      }
    }
    for (std::uint64_t i = i0, ie = i0 + X; i < ie; ++i) {
      const double v = q[i - i0];
      st.change.add(v - Wt[i]);
      Wt[i] = v;
    }
    return st;
  }, snap);
  ++ws.work.evaluation_phases, ws.work.evaluation_entries += all.entries;
  return all;
}

namespace {
// Where a copy of the policy's rows (SelectedRows::Phase) is written.
struct CopyTarget {
  std::uint32_t* column;
  double* value;
  double* reward;
  std::uint32_t* next_fixed;
  std::uint32_t* actions;
};

// Phase t's copy for S states of X rows with room for `entries` entries, in the arrays of the
// previous copy (fresh ones would page-fault through all of it again, every iteration).
CopyTarget shape_copy(TransitionMatrix::Arrays& Q, SelectedRows::Phase& ph, std::uint64_t S, std::uint64_t X,
                      std::uint64_t entries, unsigned touch) {
  resize_big(Q.group_start, S + 1, touch);
  for (std::uint64_t s = 0; s <= S; ++s) Q.group_start[s] = s * X;
  resize_big(Q.row_start, S * X + 1, touch);
  resize_big(Q.column, entries, touch);
  resize_big(Q.value, entries, touch);
  resize_big(ph.reward, S * X, touch);
  resize_big(ph.next_fixed, S * X, touch);
  resize_big(ph.actions, S * X, touch);
  Q.row_start[0] = 0;
  return {Q.column.data(), Q.value.data(), ph.reward.data(), ph.next_fixed.data(), ph.actions.data()};
}

// The one copy of a selected row: model row r (action a) as entry k of the copy, its entries
// from j on; returns their number. An element loop: rows are a few entries long, where two
// memmove calls per row cost more than the copy (a third of a 200-state solve's copies).
inline std::uint64_t copy_row(const Model& m, const PhaseTables& next, std::uint64_t r, std::uint32_t a,
                              std::uint64_t k, std::uint64_t j, const CopyTarget& to) {
  const std::uint64_t j0 = m.transitions.row_start()[r], len = m.transitions.row_start()[r + 1] - j0;
  const std::uint32_t* col = m.transitions.column().data();
  const double* val = m.transitions.value().data();
  for (std::uint64_t e = 0; e < len; ++e) to.column[j + e] = col[j0 + e], to.value[j + e] = val[j0 + e];
  to.reward[k] = m.reward[r];
  to.next_fixed[k] = next.fixed_of[a];
  to.actions[k] = a;
  return len;
}

// The bytes of a copy of X_t rows per state holding `entries` entries: columns and
// probabilities; row offsets, rewards, column offsets and actions; group offsets.
std::uint64_t copy_bytes(std::uint64_t entries, std::uint64_t S, std::uint64_t X) {
  return entries * 12 + (S * X + 1) * 24 + (S + 1) * 8;
}
}  // namespace

bool PhaseOperators::select_rows(const PeriodicPolicy& pi, SelectedRows& rows, std::uint64_t max_bytes) const {
  layout_.check(pi, true, model_);
  const Model& m = *model_;
  const auto& rs = m.transitions.row_start();
  const std::uint64_t A = m.num_actions(), S = m.num_states();
  // At 10^9 entries the copy is gigabytes: it runs on the sweeps' threads.
  const bool parallel = threads_ > 1 && m.transitions.nnz() >= kParallelEntries;
  std::vector<std::uint64_t> entries(period(), 0);
  std::uint64_t bytes = 0;
  for (std::uint32_t t = 0; t < period(); ++t) {
    const std::uint64_t X = fixed_count(t);
    const std::int64_t n = std::int64_t(S * X);
    const std::uint32_t* act = pi.actions[t].data();
    std::uint64_t e = 0;
    const auto count = [&](std::int64_t k) {
      const std::uint64_t r = model_row(k, X, A, act);
      return rs[r + 1] - rs[r];
    };
    if (parallel) {
#pragma omp parallel for num_threads(threads_) schedule(static) reduction(+ : e)
      for (std::int64_t k = 0; k < n; ++k) e += count(k);
    } else {  // no OpenMP region (see for_states)
      for (std::int64_t k = 0; k < n; ++k) e += count(k);
    }
    entries[t] = e;
    bytes += copy_bytes(e, S, X);
  }
  if (bytes > max_bytes) {
    rows.phase.clear();
    return false;
  }
  rows.phase.resize(period());
  for (std::uint32_t t = 0; t < period(); ++t) {
    const std::uint64_t X = fixed_count(t);
    const std::int64_t n = std::int64_t(S * X);
    const std::uint32_t* act = pi.actions[t].data();
    const PhaseTables& next = phase_tables(next_phase(t));
    SelectedRows::Phase& ph = rows.phase[t];
    TransitionMatrix::Arrays Q = std::move(ph.rows).release();  // copies of checked rows
    const CopyTarget to = shape_copy(Q, ph, S, X, entries[t], parallel ? threads_ : 1);
    for (std::uint64_t k = 0, j = 0; k < std::uint64_t(n); ++k) {
      const std::uint64_t r = model_row(std::int64_t(k), X, A, act);
      Q.row_start[k + 1] = j += rs[r + 1] - rs[r];
    }
    const auto copy = [&](std::int64_t k) { copy_row(m, next, model_row(k, X, A, act), act[k], k, Q.row_start[k], to); };
    if (parallel) {
#pragma omp parallel for num_threads(threads_) schedule(static)
      for (std::int64_t k = 0; k < n; ++k) copy(k);
    } else {
      for (std::int64_t k = 0; k < n; ++k) copy(k);
    }
    ph.rows = TransitionMatrix::from_checked_arrays(std::move(Q));
  }
  return true;
}

std::uint64_t PhaseOperators::pass_copy_bytes() const {
  const TransitionMatrix& P = model_->transitions;
  const std::uint64_t S = model_->num_states();
  std::uint64_t bytes = P.uniform_groups() ? 0 : (S + 1) * 8;  // SelectedRows::longest_before
  for (std::uint32_t t = 0; t < period(); ++t) bytes += copy_bytes(fixed_count(t) * P.longest_rows(), S, fixed_count(t));
  return bytes;
}

namespace {
// An improvement pass's copy of the rows it chooses (Workspace::copy_choices): select_rows'
// phase t, bit for bit, each row written while the pass has it in cache. The pass's threads
// take contiguous ranges of states (for_states); a range from state s packs its rows from
// X * longest(s) on, longest(s) the sum of the longest row of every state before s: where
// select_rows puts them when every group's rows have one length (the random models: nothing
// more to do; and over an earlier copy only the changed entries), else past them, and
// finish() moves each range down to close the gaps.
class PassCopy {
public:
  PassCopy(const Model& m, const PhaseTables& next, std::uint32_t X, unsigned threads, SelectedRows& rows,
           std::uint32_t t, unsigned touch)
      : m_(m), next_(next), X_(X), ranges_(threads), rows_(rows), t_(t) {
    const TransitionMatrix& P = m.transitions;
    const std::uint32_t S = m.num_states();
    if (!P.uniform_groups() && rows.longest_before.size() != S + std::size_t{1}) {
      rows.longest_before.assign(S + std::size_t{1}, 0);
      for (std::uint32_t s = 0; s < S; ++s) {
        std::uint64_t longest = 0;
        for (std::uint64_t r = P.group_start()[s]; r < P.group_start()[s + 1]; ++r) longest = std::max(longest, P.row_length(r));
        rows.longest_before[s + 1] = rows.longest_before[s] + longest;
      }
    }
    if (rows.phase.size() != m.period()) rows.phase.resize(m.period());
    SelectedRows::Phase& ph = rows.phase[t];
    // Where every group's rows have one length, a row's place does not depend on the choice:
    // over an earlier copy of phase t only the entries whose action changed are written.
    update_ = P.uniform_groups() && ph.actions.size() == std::uint64_t{S} * X && ph.rows.nnz() == X * P.longest_rows();
    if (!update_) ph.actions.clear();  // no policy's until finish()
    Q_ = std::move(ph.rows).release();
    to_ = update_ ? CopyTarget{Q_.column.data(), Q_.value.data(), ph.reward.data(), ph.next_fixed.data(), ph.actions.data()}
                  : shape_copy(Q_, ph, S, X, X * P.longest_rows(), touch);
  }
  // Entry i = s X + x of the thread with `slot` (its row buffer's index) chose action a.
  void write(unsigned slot, std::uint32_t s, std::uint64_t i, std::uint32_t a) {
    if (update_) {
      if (to_.actions[i] != a) copy_row(m_, next_, m_.row(s, a), a, i, Q_.row_start[i], to_);
      return;
    }
    std::vector<Range>& mine = ranges_[slot];
    // A state's entries come in order from one thread: at its first, the thread's first state or a new range.
    if (i == std::uint64_t{s} * X_ && (mine.empty() || mine.back().next != s)) {
      const std::uint64_t j = X_ * longest(s);
      mine.push_back({s, s, j, j});
    }
    Range& r = mine.back();
    r.next = s + 1;
    r.end += copy_row(m_, next_, m_.row(s, a), a, i, r.end, to_);
    Q_.row_start[i + 1] = r.end;
  }
  void finish() {
    if (update_) {
      rows_.phase[t_].rows = TransitionMatrix::from_checked_arrays(std::move(Q_));
      return;
    }
    std::vector<Range> all;
    for (const auto& mine : ranges_) all.insert(all.end(), mine.begin(), mine.end());
    std::sort(all.begin(), all.end(), [](const Range& a, const Range& b) { return a.first < b.first; });
    std::uint64_t end = 0;  // where the rows of the states before this range end
    for (const Range& r : all) {
      if (const std::uint64_t shift = r.begin - end; shift != 0) {
        std::copy(Q_.column.begin() + r.begin, Q_.column.begin() + r.end, Q_.column.begin() + end);
        std::copy(Q_.value.begin() + r.begin, Q_.value.begin() + r.end, Q_.value.begin() + end);
        for (std::uint64_t i = std::uint64_t{r.first} * X_; i < std::uint64_t{r.next} * X_; ++i) Q_.row_start[i + 1] -= shift;
      }
      end += r.end - r.begin;
    }
    Q_.column.resize(end), Q_.value.resize(end);
    rows_.phase[t_].rows = TransitionMatrix::from_checked_arrays(std::move(Q_));
  }

private:
  struct alignas(64) Range {  // a cache line each: every entry writes its thread's
    std::uint32_t first, next;  // states [first, next)
    std::uint64_t begin, end;   // their entries
  };
  std::uint64_t longest(std::uint32_t s) const {
    const TransitionMatrix& P = m_.transitions;
    return P.uniform_groups() ? P.row_start()[P.group_start()[s]] / m_.num_actions() : rows_.longest_before[s];
  }
  const Model& m_;
  const PhaseTables& next_;
  std::uint64_t X_;
  std::vector<std::vector<Range>> ranges_;  // per thread
  SelectedRows& rows_;
  std::uint32_t t_;
  bool update_ = false;  // only the changed entries are written
  TransitionMatrix::Arrays Q_;
  CopyTarget to_;
};
}  // namespace

// The one per-phase reduction of Eq. 8 and Eq. 11: Q_t(s, .) = T_t W_{t+1} row by row, then for
// every (state s, fixed part x) entry i = s X_t + x the max over its free parts, handed with
// the row and the candidates to `entry(s, i, q, candidates, best, stats)`, the backend.
// With `skips` (improvement under elimination), the rows it skips are not read (q_row_surviving).
template <class EntryFn>
SweepStats PhaseOperators::reduce_phase(std::uint32_t t, const double* Wn, Workspace& ws, EntryFn&& entry,
                                        const RowSkips* skips, std::span<const double> snap) const {
  const PhaseTables& next = phase_tables(next_phase(t));
  const PhaseTables& cur = phase_tables(t);
  // Elimination's row skipping is for unmasked models (a masked one reads every row).
  if (model_->has_mask()) skips = nullptr;
  const std::uint32_t S = model_->num_states(), A = model_->num_actions();
  return for_states(ws, [&](std::uint32_t s, double* q) {
    SweepStats st;
    // The surviving rows are one or two of a state's group, so the hardware prefetcher loses
    // the stream at each: fetch a later state's survivors now (its whole group streams anyway).
    if (skips && s + kPrefetchAhead < S) {
      // Only what no thread writes during the pass is read here (the masks, the last codes):
      // the incumbents ahead may be another thread's to change, so the pass-local test is
      // taken to apply (a wrong guess costs a prefetch, never a result).
      const std::uint32_t s6 = s + kPrefetchAhead;
      if (skips->any(s6, skips->local))
        for (std::uint32_t a = 0; a < A; ++a)
          if (!skips->skipped(s6, a, skips->local)) prefetch_row(model_->transitions, std::uint64_t{s6} * A + a);
    }
    const bool local = skips && skips->local_at(s);
    if (skips && skips->any(s, local)) {
      q_row_surviving(next, s, Wn, *skips, local, q, st);
    } else {
      st.entries = q_row(next, s, Wn, q);
      st.candidates = std::uint64_t{cur.fixed_count} * cur.free_count;
    }
    double released = NAN;  // the max over the state's row, once a hold is released
    for (std::uint32_t x = 0; x < cur.fixed_count; ++x) {
      const FreeParts c{cur.free_offset.data(), cur.free_count, cur.fixed_base[x]};
      const double best = best_value(q, c);
      if (best == -std::numeric_limits<double>::infinity() && !every_action_.empty()) {
        // No available free part keeps x (only under a mask): every available action is a candidate.
        const FreeParts all{every_action_.data(), static_cast<std::uint32_t>(every_action_.size()), 0};
        if (std::isnan(released)) released = best_value(q, all), st.candidates += all.count;
        entry(s, std::uint64_t{s} * cur.fixed_count + x, q, all, released, st);
        continue;
      }
      entry(s, std::uint64_t{s} * cur.fixed_count + x, q, c, best, st);
    }
    return st;
  }, snap);
}

namespace {
// The value backend's write (Eq. 11): W_t(s, x) <- the max, its change recorded. Shared by
// optimal_phase and improve_optimal_phase, so that the fused pass writes what the cycle writes.
inline void write_max(double* Wt, std::uint64_t i, double best, SweepStats& st) {
  st.change.add(best - Wt[i]);
  Wt[i] = best;
}
}  // namespace

SweepStats PhaseOperators::optimal_phase(std::uint32_t t, ValueTables& W, Workspace& ws) const {
  check_phase(t, W, nullptr);
  const std::uint32_t u = next_phase(t);
  const double* Wn = u == t ? snapshot(W[u], ws) : W[u].data();
  const std::span<const double> snap = u == t ? std::span<const double>(W[u]) : std::span<const double>();
  double* Wt = W[t].data();
  const SweepStats all = reduce_phase(t, Wn, ws, [Wt](std::uint32_t, std::uint64_t i, const double*, const FreeParts&, double best, SweepStats& st) {
    write_max(Wt, i, best, st);
  }, nullptr, snap);
  ++ws.work.optimal_phases, ws.work.optimal_entries += all.entries, ws.work.candidates += all.candidates;
  return all;
}

template <class Tables>
SweepStats PhaseOperators::choice_phase(std::uint32_t t, Tables& W, PeriodicPolicy& pi, double tie,
                                        bool keep_incumbent, Workspace& ws) const {
  check_phase(t, W, &pi);
  double* write = nullptr;  // W_t, when the tables may be written
  if constexpr (!std::is_const_v<Tables>) write = W[t].data();
  std::uint32_t* act = pi.actions[t].data();
  const double* Wt = W[t].data();
  const std::uint32_t u = next_phase(t);
  // Writing with L = 1, the phase reads the table it writes: from the snapshot, as optimal_phase.
  const bool snapped = write && u == t;
  const double* Wn = snapped ? snapshot(W[u], ws) : W[u].data();
  const std::span<const double> snap = snapped ? std::span<const double>(W[u]) : std::span<const double>();
  // Elimination records every candidate's gap below the best (one gap code per action, so a
  // pass rewrites all of its state's codes; a skipped row's code is lowered by the allowance)
  // and each entry's choice; settle_elimination compares the codes with the pass's threshold.
  Elimination& el = ws.elimination;
  const std::uint32_t A = model_->num_actions();
  RowSkips skips{};
  if (el.enabled()) {
    double scale = 0.0;
    // W_u as this phase reads it (the fused pass has not written it yet in this phase).
    const ChangeRange moved = advance_previous(u, W, ws, scale);
    const double allowance = skip_allowance(moved, el.last_tie.at(t), rounding_allowance(scale));
    skips = RowSkips{el.eliminated.at(t).data(), el.pending.at(t).data(), el.chosen.at(t).data(), act, A,
                     el.bytes_per_state, fixed_count(t)};
    skips.local = std::isfinite(allowance);
    for (int c = 0; c < 256; ++c) {
      const double floor = c == 0 ? 0.0 : gap_floor(std::uint8_t(c)) - allowance;
      skips.skip[c] = skips.local && floor > tie;
      skips.next[c] = skips.local ? gap_code(floor) : std::uint8_t(c);
    }
  }
  // The copy of the rows this pass chooses, for the evaluation after it (writing only).
  std::optional<PassCopy> copy;
  if (write && ws.copy_choices)
    copy.emplace(*model_, phase_tables(u), fixed_count(t), threads_, ws.selected, t,
                 threads_ > 1 && model_->transitions.nnz() >= kParallelEntries ? threads_ : 1);
  const double* rows0 = ws.rows.data();
  const std::uint64_t stride = row_stride(A);
  const std::uint8_t* last = el.enabled() ? el.pending.at(t).data() : nullptr;
  std::uint8_t* gaps = el.enabled() ? el.fresh.data() : nullptr;
  std::uint8_t* chosen_bits = el.enabled() ? el.chosen.at(t).data() : nullptr;
  const PhaseTables& cur = phase_tables(t);
  // Choice backend: pi_t(x, s) <- the choice under the one tie rule (and, writing, W_t <- the max).
  const SweepStats all = reduce_phase(t, Wn, ws,
                      [&](std::uint32_t s, std::uint64_t i, const double* q, const FreeParts& c, double best, SweepStats& st) {
    std::uint32_t& a = act[i];
    if (write) write_max(write, i, best, st);
    else st.change.add(best - Wt[i]);
    st.max_gain = std::max(st.max_gain, best - q[a]);
    const std::uint32_t chosen = choose(q, c, best, keep_incumbent ? a : kNoIncumbent, tie);
    if (gaps) {
      std::uint8_t* g = gaps + std::uint64_t{s} * A;
      const std::uint8_t* g0 = last + std::uint64_t{s} * A;
      std::uint8_t* bits = chosen_bits + std::uint64_t{s} * el.bytes_per_state;
      if (i == std::uint64_t{s} * cur.fixed_count)  // the state's first entry: its choices are rewritten
        std::fill(bits, bits + el.bytes_per_state, std::uint8_t{0});
      for (std::uint32_t f = 0; f < c.count; ++f) {
        const std::uint32_t b = c[f];
        const std::uint8_t fresh = gap_code(best - q[b]);
        g[b] = q[b] == -std::numeric_limits<double>::infinity() ? skips.next[g0[b]] : fresh;
      }
      bits[chosen >> 3] |= std::uint8_t(1u << (chosen & 7));
    }
    st.changed += chosen != a;
    a = chosen;
    if (copy) copy->write(unsigned((q - rows0) / stride), s, i, chosen);  // q is the thread's row buffer
  }, el.enabled() ? &skips : nullptr, snap);
  if (copy) copy->finish();
  if (el.enabled()) el.last_tie[t] = tie, el.pending[t].swap(el.fresh);
  ++ws.work.improvement_phases, ws.work.improvement_entries += all.entries, ws.work.candidates += all.candidates;
  ws.work.improvement_candidates += all.candidates;
  ws.work.eliminated_entries += all.eliminated_entries, ws.work.eliminated_candidates += all.eliminated_candidates;
  return all;
}

SweepStats PhaseOperators::improve_phase(std::uint32_t t, const ValueTables& W,
                                         PeriodicPolicy& pi, double tie,
                                         bool keep_incumbent, Workspace& ws) const {
  return choice_phase(t, W, pi, tie, keep_incumbent, ws);
}

SweepStats PhaseOperators::improve_optimal_phase(std::uint32_t t, ValueTables& W, PeriodicPolicy& pi, double tie,
                                                 Workspace& ws) const {
  return choice_phase(t, W, pi, tie, true, ws);
}

SweepStats PhaseOperators::improve_phase_plain(std::uint32_t t, const ValueTables& W,
                                               PeriodicPolicy& pi, Workspace& ws) const {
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
  const SweepStats all = for_states(ws, [&](std::uint32_t s, double* q) {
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
      // No available action keeps prev's fixed factors (a mask): the hold is released.
      for (std::uint32_t a = 0; a < A && best == -std::numeric_limits<double>::infinity(); ++a)
        if (q[a] > best) best = q[a], best_a = a;
      std::uint32_t& slot = act[std::uint64_t{s} * X + sc.fixed_part(t, prev)];
      st.changed += slot != best_a;
      slot = best_a;
    }
    return st;
  });
  ++ws.work.improvement_phases, ws.work.improvement_entries += all.entries, ws.work.candidates += all.candidates;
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

ChangeRange PhaseOperators::evaluation_cycle(const PeriodicPolicy& pi, ValueTables& W, Workspace& ws, const SelectedRows* rows) const {
  ChangeRange change;
  for (std::uint32_t t = period(); t-- > 0;) change = evaluate_phase(t, pi, W, ws, rows).change;
  return change;
}

ChangeRange PhaseOperators::optimal_cycle(ValueTables& W, Workspace& ws) const {
  ChangeRange change;
  for (std::uint32_t t = period(); t-- > 0;) change = optimal_phase(t, W, ws).change;
  return change;
}

double PhaseOperators::rounding_allowance(double scale) const {
  const double u = std::numeric_limits<double>::epsilon() / 2;  // unit roundoff
  const double gL = contraction_modulus();
  // u * R + u * V rather than u * (R + V): rewards near the largest double must not overflow.
  return double(max_row_nnz_ + 3) * period() * (u * max_abs_reward_ + u * scale) / (1.0 - gL);
}

}  // namespace apsolve

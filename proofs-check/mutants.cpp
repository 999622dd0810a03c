#include "mutants.hpp"

#include <cmath>
#include <limits>

namespace proofs {

namespace {

using apsolve::Model;
using apsolve::PeriodicPolicy;
using apsolve::PhaseOperators;
using apsolve::PhaseTables;
using apsolve::SweepStats;
using apsolve::ValueTables;

// Gamma at phase t projects with phase t+1's free factors: the whole schedule is read one
// phase late (tables, layout and all), a consistent solver of the wrong problem.
class GammaPhaseOffByOne final : public PhaseOperators {
public:
  using PhaseOperators::PhaseOperators;
  const PhaseTables& phase_tables(std::uint32_t t) const override {
    return PhaseOperators::phase_tables((t + 1) % period());
  }
};

// Q_t = T_t W_t: the head of Eq. 5 reads the table of the phase being written.
class NextPhaseIsT final : public PhaseOperators {
public:
  using PhaseOperators::PhaseOperators;
  std::uint32_t next_phase(std::uint32_t t) const override { return t; }
};

// The certified bound uses gamma^(2L) where Theorem 1 / Lemma 2 give gamma^L.
class BoundDiscountPower final : public PhaseOperators {
public:
  using PhaseOperators::PhaseOperators;
  double contraction_modulus() const override { return std::pow(model().discount, 2.0 * period()); }
};

// Improvement that is not Eq. 8: every (state, fixed part) gets the action that `pick` selects
// from the full row Q_t(s, .) for the given fixed part (through the public q_table).
template <class Pick>
SweepStats improve_by(const PhaseOperators& ops, std::uint32_t t, const ValueTables& W,
                      PeriodicPolicy& pi, double tie, bool keep_incumbent, Pick&& pick) {
  std::vector<double> Q;
  ops.q_table(t, W, Q);
  const std::uint32_t A = ops.model().num_actions(), X = ops.fixed_count(t);
  SweepStats st;
  for (std::uint64_t i = 0; i < pi.actions[t].size(); ++i) {
    const double* q = Q.data() + (i / X) * A;
    const std::uint32_t chosen = pick(q, static_cast<std::uint32_t>(i % X));
    std::uint32_t& a = pi.actions[t][i];
    st.max_gain = std::max(st.max_gain, q[chosen] - q[a]);
    if (keep_incumbent && q[a] >= q[chosen] - tie) continue;
    st.changed += chosen != a;
    a = chosen;
  }
  return st;
}

// AP-PI's fused pass with a faulty choice: the mutant's improve_phase, then the true write of
// the max (optimal_phase reads the same table, so this is the fused phase of that choice).
SweepStats improve_then_write(const PhaseOperators& ops, std::uint32_t t, ValueTables& W, PeriodicPolicy& pi,
                              double tie, PhaseOperators::Workspace& ws) {
  SweepStats st = ops.improve_phase(t, W, pi, tie, true, ws);
  st.change = ops.optimal_phase(t, W, ws).change;
  return st;
}

// The maximum of Eq. 8 taken over all |A| joint actions instead of the free factors only.
class ImproveAllFactors final : public PhaseOperators {
public:
  using PhaseOperators::PhaseOperators;
  SweepStats improve_optimal_phase(std::uint32_t t, ValueTables& W, PeriodicPolicy& pi, double tie,
                                   Workspace& ws) const override {
    return improve_then_write(*this, t, W, pi, tie, ws);
  }
  SweepStats improve_phase(std::uint32_t t, const ValueTables& W, PeriodicPolicy& pi, double tie,
                           bool keep_incumbent, Workspace&) const override {
    const std::uint32_t A = model().num_actions();
    return improve_by(*this, t, W, pi, tie, keep_incumbent, [A](const double* q, std::uint32_t) {
      std::uint32_t best = 0;
      for (std::uint32_t a = 1; a < A; ++a)
        if (q[a] > q[best]) best = a;
      return best;
    });
  }
};

// Eq. 8 with the comparison reversed: the worst free part instead of the best.
class ImproveArgmin final : public PhaseOperators {
public:
  using PhaseOperators::PhaseOperators;
  SweepStats improve_optimal_phase(std::uint32_t t, ValueTables& W, PeriodicPolicy& pi, double tie,
                                   Workspace& ws) const override {
    return improve_then_write(*this, t, W, pi, tie, ws);
  }
  SweepStats improve_phase(std::uint32_t t, const ValueTables& W, PeriodicPolicy& pi, double,
                           bool, Workspace&) const override {
    const PhaseTables& cur = phase_tables(t);
    return improve_by(*this, t, W, pi, 0.0, false, [&cur](const double* q, std::uint32_t x) {
      std::uint32_t worst = cur.fixed_base[x];
      for (std::uint32_t f = 0; f < cur.free_count; ++f) {
        const std::uint32_t a = cur.fixed_base[x] + cur.free_offset[f];
        if (q[a] < q[worst]) worst = a;
      }
      return worst;
    });
  }
};

// Over-eager action elimination: a threshold of rounding only, as if the tables were exact
// (W* - W taken as 0): every candidate below its entry's best is eliminated after one pass.
class EliminationNoEnclosure final : public PhaseOperators {
public:
  using PhaseOperators::PhaseOperators;
  double elimination_threshold(const apsolve::ChangeRange& delta, double, double rounding) const override {
    return delta.empty() ? std::numeric_limits<double>::infinity() : 2.0 * rounding;
  }
};

// Over-eager pass-local skipping: the allowance forgets that the tables moved since the last
// pass (only its tie and rounding), so a row that became the best can be skipped.
class SkipIgnoresMove final : public PhaseOperators {
public:
  using PhaseOperators::PhaseOperators;
  double skip_allowance(const apsolve::ChangeRange& moved, double last_tie, double rounding) const override {
    return moved.empty() || !std::isfinite(last_tie) ? std::numeric_limits<double>::infinity() : last_tie + 4.0 * rounding;
  }
};

template <class Ops>
OperatorFactory factory() {
  return [](const Model& m) -> std::unique_ptr<PhaseOperators> { return std::make_unique<Ops>(m, 1); };
}

}  // namespace

OperatorFactory real_operators() { return factory<PhaseOperators>(); }

const std::vector<Mutant>& mutants() {
  static const std::vector<Mutant> all{
      {"gamma-phase-off-by-one", "Gamma_t (Eq. 4) frees the factors of phase t+1 instead of phase t",
       factory<GammaPhaseOffByOne>()},
      {"improve-all-factors", "improvement (Eq. 8) maximises over all factors, fixed ones included",
       factory<ImproveAllFactors>()},
      {"next-phase-is-t", "Q_t = T_t W_t: the next phase's head is taken as t instead of (t+1) mod L",
       factory<NextPhaseIsT>()},
      {"bound-discount-power", "the certified bound uses gamma^(2L) instead of gamma^L",
       factory<BoundDiscountPower>()},
      {"elimination-no-enclosure",
       "action elimination takes the tables as exact (threshold: rounding only), so it is over-eager",
       factory<EliminationNoEnclosure>()},
      {"elimination-skip-ignores-move",
       "a pass skips rows by their last gap alone, as if the tables had not moved since (over-eager)",
       factory<SkipIgnoresMove>()},
      {"improve-argmin", "improvement (Eq. 8) picks the worst free part instead of the best",
       factory<ImproveArgmin>()},
  };
  return all;
}

const Mutant* find_mutant(const std::string& name) {
  for (const Mutant& m : mutants())
    if (m.name == name) return &m;
  return nullptr;
}

}  // namespace proofs

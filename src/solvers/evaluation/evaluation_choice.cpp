// Which evaluation `automatic` runs (docs/algorithms.md, "Choosing the evaluation").
//
// A sweep cycle reads the policy's rows once (streamed from select_rows' copy) and contracts
// the error by g = gamma^L, so one evaluation needs about k_s = ln(1e-3) / ln(g) cycles per
// three digits. A BiCGSTAB solve of the L-cyclic system costs, in such passes:
//   kKrylovPasses * (1 + kVectorWork / row length) * L * (1 + system bytes / kWorkingSet)
// - a roughly constant number of matrix products plus vector work on every unknown, which
//   weighs more when rows are short;
// - times L: the L-cyclic matrix spreads its spectrum around a circle (the L-th roots of the
//   L-step operator's eigenvalues), so BiCGSTAB needs about L times the iterations, while k_s
//   already shrinks as 1/L;
// - times a working-set term: its system (16 bytes per nonzero, 8-byte indices) falls out of
//   cache sooner than the sweeps' 12 bytes per entry, and its vector work with it.
// The constants come from the apcomplexity axes (bench/results/auto.csv) and the 10^7-entry
// random model of issue 15; the rule picks whichever of the two costs is smaller.
#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "apsolve/limits.hpp"
#include "apsolve/solvers.hpp"

namespace apsolve {

namespace {
constexpr double kKrylovPasses = 12.0;
constexpr double kVectorWork = 6.0;
constexpr double kWorkingSet = 8.0 * 1048576.0;  // bytes of system at which it costs twice as much
constexpr double kSystemBytesPerNonzero = 16.0;
}  // namespace

EvaluationChoice choose_evaluation(double discount, std::uint32_t period, double row_length, double unknowns) {
  const double g = std::pow(discount, double(period));
  if (!(g > 0.0)) return {Evaluation::sweeps, "gamma^L = 0: one cycle is exact"};
  const double sweeps = std::log(1e-3) / std::log(g);
  const double ell = std::max(row_length, 1.0);
  const double system = unknowns * (ell + 1.0) * kSystemBytesPerNonzero;
  const double krylov = kKrylovPasses * (1.0 + kVectorWork / ell) * double(std::max(period, 1u)) *
                        (1.0 + system / kWorkingSet);
  if (sweeps <= krylov)
    return {Evaluation::sweeps, fmt::format("gamma^L = {:.3g}: {:.0f} cycles per 3 digits < {:.0f} for Krylov", g, sweeps, krylov)};
  return {Evaluation::krylov,
          fmt::format("gamma^L = {:.3g}: {:.0f} cycles per 3 digits > {:.0f} for Krylov, unless {} probing cycles contract faster",
                      g, sweeps, krylov, kProbeCycles),
          true, krylov};
}

EvaluationChoice choose_evaluation(const Model& model, std::uint64_t memory_limit) {
  memory_limit = memory_limit_or_default(memory_limit);
  const double rows = double(model.transitions.num_rows());
  // sum_t |S| X_t: the system's size, the sweeps' rows per cycle
  const double unknowns = double(TableLayout(model.schedule, model.num_states()).entries());
  EvaluationChoice c = choose_evaluation(model.discount, model.period(),
                                         rows > 0 ? double(model.transitions.nnz()) / rows : 1.0, unknowns);
  if (c.method != Evaluation::krylov) return c;
  const std::uint64_t needs = add_sat(add_sat(linear_system_bytes(model, Evaluation::krylov), model.bytes()),
                                      value_table_bytes(model));
  if (needs > memory_limit)
    return {Evaluation::sweeps, fmt::format("{} favours Krylov, but its linear system would need {} (limit {})",
                                            c.reason.substr(0, c.reason.find(':')), format_bytes(needs),
                                            format_bytes(memory_limit))};
  return c;
}

}  // namespace apsolve

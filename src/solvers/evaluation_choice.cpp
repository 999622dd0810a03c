// Which evaluation `automatic` runs (docs/algorithms.md, "Choosing the evaluation").
//
// A sweep cycle reads the policy's rows once and contracts the error by g = gamma^L, so one
// evaluation needs about k_s = ln(1e-3) / ln(g) cycles per three digits. A BiCGSTAB solve of the
// L-cyclic system needs a roughly constant number of matrix products, each also one pass over
// those rows, plus vector work on every unknown that weighs more when rows are short. On the
// committed apcomplexity run (bench/results) that is about kKrylovPasses * (1 + kVectorWork /
// row length) passes; the rule picks whichever of the two is smaller.
#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "apsolve/limits.hpp"
#include "apsolve/solvers.hpp"

namespace apsolve {

namespace {
constexpr double kKrylovPasses = 35.0;
constexpr double kVectorWork = 6.0;
}  // namespace

EvaluationChoice choose_evaluation(double discount, std::uint32_t period, double row_length) {
  const double g = std::pow(discount, double(period));
  if (!(g > 0.0)) return {Evaluation::sweeps, "gamma^L = 0: one cycle is exact"};
  const double sweeps = std::log(1e-3) / std::log(g);
  const double krylov = kKrylovPasses * (1.0 + kVectorWork / std::max(row_length, 1.0));
  if (sweeps <= krylov)
    return {Evaluation::sweeps, fmt::format("gamma^L = {:.3g}: {:.0f} cycles per 3 digits < {:.0f} for Krylov", g, sweeps, krylov)};
  return {Evaluation::krylov, fmt::format("gamma^L = {:.3g}: {:.0f} cycles per 3 digits > {:.0f} for Krylov", g, sweeps, krylov)};
}

EvaluationChoice choose_evaluation(const Model& model, std::uint64_t memory_limit) {
  if (memory_limit == 0) memory_limit = default_memory_limit();
  const double rows = double(model.transitions.num_rows());
  EvaluationChoice c = choose_evaluation(model.discount, model.period(),
                                         rows > 0 ? double(model.transitions.nnz()) / rows : 1.0);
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

#include "solvers/evaluation/linear_system.hpp"

#include <algorithm>
#include <stdexcept>

#include <fmt/format.h>

#include "apsolve/limits.hpp"
#include "apsolve/solvers.hpp"

namespace apsolve {

std::uint64_t cyclic_system_nnz(const Model& model) {
  const std::uint64_t longest = model.transitions.max_row_length();
  const std::uint64_t unknowns = TableLayout(model.schedule, model.num_states()).entries();
  return mul_sat(unknowns, longest + 1);
}

// Per entry: the assembled CSR (index, value) and its copy (Krylov: Eigen's matrix, 32 bytes
// at the peak, plus slack; direct: UMFPACK's, whose fill-in is checked on its own). Per
// unknown (Krylov): BiCGSTAB's ten vectors, the right-hand side, the two offset arrays and the
// guess, 112 bytes (measured: 123.6 MB peak RSS for 1.44 million entries, 160,000 unknowns).
std::uint64_t linear_system_bytes(const Model& model, Evaluation method) {
  if (method == Evaluation::direct) return mul_sat(cyclic_system_nnz(model), 64);
  std::uint64_t unknowns = 0;
  for (std::uint32_t t = 0; t < model.period(); ++t)
    unknowns += std::uint64_t{model.num_states()} * model.schedule.fixed_count(t);
  return add_sat(mul_sat(cyclic_system_nnz(model), 48), mul_sat(unknowns, 112));
}

// Successor columns map monotonically, and the diagonal is merged in place (a self-loop when
// L = 1), so every row is sorted and duplicate-free.
CyclicSystem assemble_cyclic_system(const PhaseOperators& ops, const PeriodicPolicy& pi) {
  const Model& m = ops.model();
  const TableLayout& layout = ops.layout();
  if (layout.columns() != layout.states())
    throw std::invalid_argument(fmt::format("the L-cyclic system needs tables of {} states, not {} columns",
                                            layout.states(), layout.columns()));
  for (std::uint32_t t = 0; t < m.period(); ++t)
    if (ops.fixed_count(t) != layout.fixed_count(t))
      throw std::invalid_argument(fmt::format("phase {}: the operators' phase tables do not follow their table layout", t));
  CyclicSystem sys;
  sys.n = layout.entries();
  const std::uint64_t A = m.num_actions();
  const TransitionMatrix& P = m.transitions;
  sys.rhs.resize(sys.n);
  sys.start.assign(sys.n + 1, 0);
  std::uint64_t nnz = 0;
  for (std::uint32_t t = 0; t < m.period(); ++t)
    for (std::uint64_t k = 0, X = ops.fixed_count(t); k < pi.actions[t].size(); ++k) {
      const std::uint64_t r = (k / X) * A + pi.actions[t][k];
      nnz += 1 + P.row_start()[r + 1] - P.row_start()[r];
    }
  sys.index.reserve(nnz);
  sys.val.reserve(nnz);
  for (std::uint32_t t = 0; t < m.period(); ++t) {
    const std::uint32_t u = ops.next_phase(t), X = ops.fixed_count(t);
    const PhaseTables& next = ops.phase_tables(u);
    for (std::uint64_t s = 0; s < m.num_states(); ++s)
      for (std::uint32_t x = 0; x < X; ++x) {
        const std::uint64_t i = layout.offset(t) + s * X + x;
        const std::uint32_t a = pi.actions[t][s * X + x];
        const std::uint64_t r = s * A + a;
        sys.rhs[i] = m.reward[r];
        bool diagonal = false;
        for (std::uint64_t j = P.row_start()[r]; j < P.row_start()[r + 1]; ++j) {
          const auto c = static_cast<SuiteSparse_long>(layout.offset(u) + std::uint64_t{P.column()[j]} * next.fixed_count + next.fixed_of[a]);
          double v = -m.discount * P.value()[j];
          if (!diagonal && c >= SuiteSparse_long(i)) {
            diagonal = true;
            if (c == SuiteSparse_long(i)) v += 1.0;
            else sys.index.push_back(SuiteSparse_long(i)), sys.val.push_back(1.0);
          }
          sys.index.push_back(c), sys.val.push_back(v);
        }
        if (!diagonal) sys.index.push_back(SuiteSparse_long(i)), sys.val.push_back(1.0);
        sys.start[i + 1] = SuiteSparse_long(sys.index.size());
      }
  }
  return sys;
}

}  // namespace apsolve

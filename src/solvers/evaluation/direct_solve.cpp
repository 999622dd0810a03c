// The direct evaluation: the L-cyclic system factorised by UMFPACK and solved into the tables.
#include <memory>
#include <stdexcept>
#include <vector>

#include <fmt/format.h>

#include "apsolve/errors.hpp"
#include "apsolve/limits.hpp"
#include "solvers/evaluation/evaluation_paths.hpp"
#include "solvers/evaluation/linear_system.hpp"
#include "solvers/evaluation/umfpack.hpp"

namespace apsolve {

namespace {
// About a minute of factorisation on this class of machine; beyond it sweeps win anyway.
constexpr double kDirectFlopLimit = 2e11;
}  // namespace

struct SparseLu::Factors {
  std::vector<SuiteSparse_long> col_start, row_index;
  std::vector<double> col_value;
  std::unique_ptr<UmfpackLu> lu;  // reads the arrays above, which never move
  bool singular = false;
};

SparseLu::SparseLu(CyclicSystem& sys, std::uint64_t memory_limit, const std::string& what, const std::string& advice)
    : f_(std::make_unique<Factors>()) {
  // UMFPACK takes CSC: transpose the CSR by a counting pass (factorising A^T instead would
  // order the columns differently and fill in several times more on these systems).
  const std::size_t nz = sys.val.size();
  f_->col_start.assign(sys.n + 1, 0), f_->row_index.resize(nz), f_->col_value.resize(nz);
  for (std::size_t k = 0; k < nz; ++k) ++f_->col_start[sys.index[k] + 1];
  for (std::uint64_t c = 0; c < sys.n; ++c) f_->col_start[c + 1] += f_->col_start[c];
  {
    std::vector<SuiteSparse_long> next(f_->col_start.begin(), f_->col_start.end() - 1);
    for (std::uint64_t r = 0; r < sys.n; ++r)
      for (SuiteSparse_long k = sys.start[r]; k < sys.start[r + 1]; ++k) {
        const SuiteSparse_long dst = next[sys.index[k]]++;
        f_->row_index[dst] = SuiteSparse_long(r), f_->col_value[dst] = sys.val[k];
      }
  }
  sys.index = {}, sys.val = {};
  f_->lu = std::make_unique<UmfpackLu>(static_cast<SuiteSparse_long>(sys.n), f_->col_start.data(),
                                       f_->row_index.data(), f_->col_value.data());
  UmfpackLu& lu = *f_->lu;
  SuiteSparse_long st = lu.analyse();
  // The symbolic analysis predicts the factorisation's peak memory: refuse before fill-in
  // (cyclic systems of well-mixing chains fill in badly) rather than exhaust the machine.
  if (st == UMFPACK_OK) {
    const double peak = lu.info(UMFPACK_PEAK_MEMORY_ESTIMATE) * lu.info(UMFPACK_SIZE_OF_UNIT);
    const double flops = lu.info(UMFPACK_FLOPS_ESTIMATE);
    if (flops > kDirectFlopLimit)
      throw ResourceError(fmt::format(
          "{} of {} unknowns would need {:.2g} floating-point operations and {} (limit {:.0g} operations){}",
          what, sys.n, flops, format_bytes(static_cast<std::uint64_t>(peak)), kDirectFlopLimit, advice));
    if (peak > double(memory_limit))
      throw ResourceError(fmt::format("{} of {} unknowns", what, sys.n), static_cast<std::uint64_t>(peak),
                          memory_limit);
  }
  if (st == UMFPACK_OK) st = lu.factorise();
  if (st == UMFPACK_ERROR_out_of_memory)
    throw ResourceError(what, static_cast<std::uint64_t>(lu.info(UMFPACK_PEAK_MEMORY) * lu.info(UMFPACK_SIZE_OF_UNIT)),
                        memory_limit);
  if (st != UMFPACK_OK && st != UMFPACK_WARNING_singular_matrix)
    throw std::runtime_error(fmt::format("UMFPACK failed with status {}", st));
  f_->singular = st == UMFPACK_WARNING_singular_matrix;
}

SparseLu::~SparseLu() = default;

bool SparseLu::solve(double* x, const double* b) {
  if (f_->singular) return false;
  const SuiteSparse_long st = f_->lu->solve(x, b);
  if (st != UMFPACK_OK && st != UMFPACK_WARNING_singular_matrix)
    throw std::runtime_error(fmt::format("UMFPACK failed with status {}", st));
  return st == UMFPACK_OK;
}

bool solve_sparse_lu(CyclicSystem& sys, double* x, std::uint64_t memory_limit, const std::string& what,
                     const std::string& advice) {
  SparseLu lu(sys, memory_limit, what, advice);
  return lu.solve(x, sys.rhs.data());
}

void solve_direct(const PhaseOperators& ops, const PeriodicPolicy& pi, ValueTables& W,
                  std::uint64_t memory_limit) {
  CyclicSystem sys = assemble_cyclic_system(ops, pi);
  ops.layout().check(W);
  // The unknowns are the tables: the solution lands in W's own storage.
  (void)solve_sparse_lu(sys, W.flat().data(), memory_limit, "the direct (UMFPACK) evaluation",
                        "; use --evaluation sweeps or krylov");
}

}  // namespace apsolve

// The gain and relative values (bias) of the chain one row per product node induces: the
// long-run average's h + g = r + P h (Puterman, Sec. 8.2), exact by one sparse LU solve where
// the chain has a single recurrent class, and the count of its classes otherwise (a multichain
// chain has one gain per class and h is not determined by one equation).
#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "apsolve/limits.hpp"
#include "detail.hpp"
#include "solvers/evaluation/linear_system.hpp"

namespace apsolve::property_detail {

ChainBias chain_bias(const Product& p, const std::vector<std::uint64_t>& choice, std::uint64_t ref,
                     std::uint64_t memory_limit) {
  const std::uint64_t N = p.nodes();
  const auto& gs = p.M.group_start();
  const auto& rs = p.M.row_start();
  const auto& col = p.M.column();
  const auto& val = p.M.value();
  std::vector<std::uint64_t> row(N);
  Mask chosen(p.rows(), 0);
  std::uint64_t nnz = 0;
  for (std::uint64_t v = 0; v < N; ++v) {
    row[v] = choice[v] == kNoRow ? gs[v] : choice[v];
    chosen[row[v]] = 1;
    nnz += rs[row[v] + 1] - rs[row[v]] + 2;
  }
  ChainBias out;
  // With one row per node, the end components are the chain's closed classes.
  (void)end_components(p, Mask(N, 1), chosen, out.recurrent_classes);
  if (out.recurrent_classes != 1) return out;
  check_memory("the relative values' linear system", mul_sat(nnz, 64), memory_limit);
  // Unknowns: h(v) for v != ref, and g in column ref (h(ref) = 0):
  //   h(v) - sum_w P(v, w) h(w) + g = r(v).
  CyclicSystem sys;
  sys.n = N;
  sys.start.assign(N + 1, 0);
  sys.rhs.resize(N);
  sys.index.reserve(nnz), sys.val.reserve(nnz);
  std::vector<std::pair<SuiteSparse_long, double>> entries;
  for (std::uint64_t v = 0; v < N; ++v) {
    const std::uint64_t r = row[v];
    entries.clear();
    entries.emplace_back(SuiteSparse_long(ref), 1.0);
    if (v != ref) entries.emplace_back(SuiteSparse_long(v), 1.0);
    for (std::uint64_t j = rs[r]; j < rs[r + 1]; ++j)
      if (col[j] != ref) entries.emplace_back(SuiteSparse_long(col[j]), -val[j]);
    std::sort(entries.begin(), entries.end());
    for (std::size_t k = 0; k < entries.size(); ++k) {
      if (k > 0 && entries[k].first == entries[k - 1].first) sys.val.back() += entries[k].second;
      else sys.index.push_back(entries[k].first), sys.val.push_back(entries[k].second);
    }
    sys.start[v + 1] = SuiteSparse_long(sys.index.size());
    sys.rhs[v] = p.reward[r];
  }
  std::vector<double> x(N, 0.0);
  // Nonsingular for a unichain chain; a numerically singular factorisation leaves gain NaN.
  if (!solve_sparse_lu(sys, x.data(), memory_limit, "the relative values' sparse LU (UMFPACK)")) return out;
  out.gain = x[ref];
  x[ref] = 0.0;
  out.h = std::move(x);
  return out;
}

}  // namespace apsolve::property_detail

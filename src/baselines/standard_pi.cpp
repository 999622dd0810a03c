// Standard policy iteration for a general MDP in row-grouped CSR form (groups = states,
// rows = actions), the solver every baseline shares. It uses the one backup kernel with
// next_stride = 1 and next_fixed = nullptr, i.e. the plain Bellman backup.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "apsolve/backup.hpp"
#include "apsolve/baselines.hpp"
#include "apsolve/operators.hpp"
#include "apsolve/solvers.hpp"
#include "solvers/reduction.hpp"

namespace apsolve {

StandardPiResult solve_standard_pi(const TransitionMatrix& P, const std::vector<double>& reward,
                                   double discount, const StandardPiOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const Limits& limits = options.limits;
  const std::uint32_t S = P.num_states();
  StandardPiResult res;
  Outcome& out = res.outcome;
  res.values.assign(S, 0.0);
  res.choice.assign(S, 0);
  std::uint64_t widest = 0;
  for (std::uint32_t s = 0; s < S; ++s) widest = std::max(widest, P.group_size(s));
  std::vector<double> q(widest);
  std::vector<double>& V = res.values;
  const std::vector<bool>* mask = options.available && !options.available->empty() ? options.available : nullptr;
  for (std::uint32_t s = 0; s < S && mask; ++s)  // start from each state's first row that may be chosen
    while (!(*mask)[P.group_start()[s] + res.choice[s]]) ++res.choice[s];
  const double g = discount, one_minus = 1.0 - g;
  // Evaluation stops when the Gauss-Seidel change implies about tolerance/4 of error; the
  // final bound does not rely on this: it is the optimality residual, valid for any V.
  double eval_change = limits.tolerance * one_minus / 4;
  const double floor_change = 1e-15;

  double reward_scale = 0.0;
  for (double r : reward) reward_scale = std::max(reward_scale, std::abs(r));
  const std::uint64_t max_iterations = limits.max_iterations.value_or(
      cycles_to_certify(discount, 1, reward_scale, limits.tolerance) + 64);
  const std::uint64_t max_sweeps = limits.max_sweeps.value_or(UINT64_MAX);
  out.status = Status::iteration_limit;
  while (out.iterations < max_iterations) {
    if (limits.stop && limits.stop->load()) { out.status = Status::interrupted; break; }
    if (out.sweeps >= max_sweeps) { out.status = Status::sweep_limit; break; }
    for (std::uint64_t sweep = 0; sweep < 100'000'000 && out.sweeps < max_sweeps; ++sweep) {
      double change = 0.0;
      for (std::uint32_t s = 0; s < S; ++s) {
        const double v = backup_row(P, reward.data(), g, P.group_start()[s] + res.choice[s], V.data(), 1);
        change = std::max(change, std::abs(v - V[s]));
        V[s] = v;
      }
      ++out.sweeps;
      if (change <= eval_change) break;
    }
    ++out.iterations;
    double scale = 1.0;
    for (double v : V) scale = std::max(scale, std::abs(v));
    const double tie = 1e-12 * scale;
    std::uint64_t changed = 0;
    ChangeRange residual;  // the Bellman optimality residual T* V - V
    for (std::uint32_t s = 0; s < S; ++s) {
      backup_state(P, reward.data(), g, s, V.data(), 1, nullptr, q.data());
      for (std::uint64_t k = 0, n = P.group_size(s); mask && k < n; ++k)
        if (!(*mask)[P.group_start()[s] + k]) q[k] = -std::numeric_limits<double>::infinity();
      // The reduction and tie rule of AP-PI's improvement, over all of the state's rows.
      const AllRows rows{static_cast<std::uint32_t>(P.group_size(s))};
      const double best = best_value(q.data(), rows);
      const std::uint32_t chosen = choose(q.data(), rows, best, res.choice[s], tie);
      residual.add(best - V[s]);
      if (chosen != res.choice[s]) res.choice[s] = chosen, ++changed;
    }
    const CycleBound b = certified_bound(g, residual, 0.0);
    const double bound = changed == 0 ? b.table_bound : INFINITY;
    if (limits.progress)
      limits.progress({"standard-pi", out.iterations, out.sweeps, residual.residual(), bound,
                       std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), changed});
    if (changed == 0) {
      out.error_bound = bound;
      for (double& v : V) v += b.centre;  // the middle of V*'s certified range
      if (out.error_bound <= limits.tolerance) { out.status = Status::converged; break; }
      if (eval_change <= floor_change * scale) { out.status = Status::precision_limit; break; }
      eval_change = std::max(eval_change / 16, floor_change * scale);
    }
  }
  if (!out.converged() && out.error_bound == 0.0) out.error_bound = std::numeric_limits<double>::infinity();
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return res;
}

}  // namespace apsolve

// Independent reference computations for the tests: dense, brute force, written without the
// library's schedule or kernel so that agreement means something.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "apsolve/model.hpp"

namespace ref {

// A small random FA-MDP built directly (not through apgen), rows stochastic.
inline apsolve::Model random_model(std::uint32_t S, std::vector<std::uint32_t> sizes,
                                   std::vector<std::uint32_t> persistence, std::uint32_t succ,
                                   double gamma, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  auto u01 = [&] { return double(rng() >> 11) * 0x1.0p-53; };
  apsolve::Model m;
  m.name = "ref-random";
  m.discount = gamma;
  m.states = apsolve::index_names(S);
  for (std::size_t k = 0; k < sizes.size(); ++k)
    m.factors.push_back({"f" + std::to_string(k), apsolve::index_names(sizes[k]), persistence[k]});
  m.rebuild_schedule();
  const std::uint32_t A = m.num_actions();
  apsolve::TransitionBuilder b;
  for (std::uint32_t s = 0; s < S; ++s) {
    for (std::uint32_t a = 0; a < A; ++a) {
      std::vector<std::uint32_t> cols;
      while (cols.size() < std::min(succ, S)) {
        const auto c = static_cast<std::uint32_t>(rng() % S);
        if (std::find(cols.begin(), cols.end(), c) == cols.end()) cols.push_back(c);
      }
      std::sort(cols.begin(), cols.end());
      std::vector<double> w(cols.size());
      double tot = 0;
      for (double& x : w) tot += (x = 0.05 + u01());
      for (std::size_t j = 0; j < cols.size(); ++j) b.add_entry(cols[j], w[j] / tot);
      b.end_row();
      m.reward.push_back(2.0 * u01() - 0.5);
    }
    b.end_state();
  }
  m.transitions = b.finish();
  m.initial.assign(S, 0.0);
  m.initial[0] = 0.5;
  m.initial[S - 1] += 0.5;
  return m;
}

// Digits of a joint action, first factor most significant.
inline std::vector<std::uint32_t> digits(std::uint32_t a, const std::vector<std::uint32_t>& n) {
  std::vector<std::uint32_t> d(n.size());
  for (std::size_t k = n.size(); k-- > 0;) d[k] = a % n[k], a /= n[k];
  return d;
}
inline std::uint32_t number(const std::vector<std::uint32_t>& d, const std::vector<std::uint32_t>& n) {
  std::uint32_t a = 0;
  for (std::size_t k = 0; k < n.size(); ++k) a = a * n[k] + d[k];
  return a;
}
// Gamma_{t,prev}(proposed), Eq. 4, digit by digit.
inline std::uint32_t gamma_proj(std::uint32_t t, std::uint32_t prev, std::uint32_t proposed,
                                const std::vector<std::uint32_t>& n,
                                const std::vector<std::uint32_t>& c) {
  auto dp = digits(prev, n), dq = digits(proposed, n);
  for (std::size_t k = 0; k < n.size(); ++k)
    if (t % c[k] != 0) dq[k] = dp[k];
  return number(dq, n);
}

inline std::uint64_t lcm_of(const std::vector<std::uint32_t>& c) {
  std::uint64_t L = 1;
  for (auto x : c) L = L / std::gcd(L, std::uint64_t{x}) * x;
  return L;
}

inline double row_dot(const apsolve::Model& m, std::uint64_t r, const std::vector<double>& v,
                      std::size_t stride = 1, std::size_t offset = 0) {
  double acc = 0;
  const auto& P = m.transitions;
  for (std::uint64_t j = P.row_start[r]; j < P.row_start[r + 1]; ++j)
    acc += P.value[j] * v[P.column[j] * stride + offset];
  return acc;
}

// V*(s) at phase 0 by value iteration on the compact augmented MDP (t, s, previous action),
// iterated until gamma^n is below 1e-14 of the reward scale.
inline std::vector<double> augmented_optimum(const apsolve::Model& m) {
  std::vector<std::uint32_t> n, c;
  for (const auto& f : m.factors) n.push_back(f.values.size()), c.push_back(f.persistence);
  const std::uint32_t L = static_cast<std::uint32_t>(lcm_of(c));
  const std::uint32_t S = m.num_states(), A = m.num_actions();
  // V[t][s * A + prev] = best value at phase t in s when the previous action was prev.
  std::vector<std::vector<double>> V(L, std::vector<double>(std::size_t{S} * A, 0.0));
  std::vector<std::vector<std::uint32_t>> proj(L, std::vector<std::uint32_t>(std::size_t{A} * A));
  for (std::uint32_t t = 0; t < L; ++t)
    for (std::uint32_t p = 0; p < A; ++p)
      for (std::uint32_t q = 0; q < A; ++q) proj[t][p * A + q] = gamma_proj(t, p, q, n, c);
  const double g = m.discount;
  const int iters = g == 0 ? 2 : int(std::ceil(std::log(1e-15) / std::log(g))) + 2;
  std::vector<double> Q(std::size_t{S} * A);
  for (int it = 0; it < iters; ++it) {
    for (std::uint32_t t = L; t-- > 0;) {
      const auto& Vn = V[(t + 1) % L];
      // Q_t(s, a) = R + gamma sum P(s'|s,a) Vn(s', prev = a)
      for (std::uint32_t s = 0; s < S; ++s)
        for (std::uint32_t a = 0; a < A; ++a)
          Q[s * A + a] = m.reward[m.row(s, a)] + g * row_dot(m, m.row(s, a), Vn, A, a);
      for (std::uint32_t s = 0; s < S; ++s)
        for (std::uint32_t p = 0; p < A; ++p) {
          double best = -INFINITY;
          for (std::uint32_t q = 0; q < A; ++q) best = std::max(best, Q[s * A + proj[t][p * A + q]]);
          V[t][s * A + p] = best;
        }
    }
  }
  std::vector<double> out(S);
  for (std::uint32_t s = 0; s < S; ++s) out[s] = V[0][s * A];
  return out;
}

inline double dot_initial(const apsolve::Model& m, const std::vector<double>& v) {
  double j = 0;
  for (std::size_t s = 0; s < v.size(); ++s) j += m.initial[s] * v[s];
  return j;
}

}  // namespace ref

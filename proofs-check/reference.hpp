// Brute-force references for proofs-check, written without apsolve's Schedule, kernel or
// solvers (only the Model's arrays are read), so that agreement with the library means
// something: Eq. 4 by digit arithmetic, exact values on the augmented chain
// (phase, state, previous action) by a dense LU solve, the optimum by value iteration on the
// same augmented MDP, and Lemma 1's expectation by enumerating successor sequences.
#pragma once
#include <cstdint>
#include <functional>
#include <optional>
#include <random>
#include <utility>
#include <vector>

#include "apsolve/model.hpp"
#include "apsolve/policy.hpp"

namespace proofs::ref {

// Definition 1 and Eq. 4 on mixed-radix joint actions, first factor most significant.
struct Digits {
  std::vector<std::uint32_t> n, c;  // values and persistence per factor, from Model::factors
  std::uint32_t A = 1, L = 1;
  explicit Digits(const apsolve::Model& m);

  bool is_free(std::size_t k, std::uint32_t t) const { return t % c[k] == 0; }
  std::vector<std::uint32_t> split(std::uint32_t a) const;
  std::uint32_t join(const std::vector<std::uint32_t>& digits) const;
  // Gamma_{t,prev}(proposed): free factors from `proposed`, the others from `prev`.
  std::uint32_t project(std::uint32_t t, std::uint32_t prev, std::uint32_t proposed) const;
  std::uint32_t fixed_count(std::uint32_t t) const;  // prod of n_k over factors not free at t
  std::uint32_t free_count(std::uint32_t t) const;
  std::uint32_t fixed_index(std::uint32_t t, std::uint32_t a) const;  // mixed radix of fixed digits
  std::uint32_t compose(std::uint32_t t, std::uint32_t x, std::uint32_t f) const;
};

// A deterministic L-periodic policy in the library's layout (actions[t][s * X_t + x]) with a
// uniformly random free part per entry, built by digits.
apsolve::PeriodicPolicy random_policy(const apsolve::Model& m, const Digits& d,
                                      std::mt19937_64& rng);
// The proposal pi_t(prev, s) of a library policy, looked up by digits.
std::uint32_t proposal(const apsolve::PeriodicPolicy& pi, const Digits& d, std::uint32_t t,
                       std::uint32_t s, std::uint32_t prev);

// A finite-memory stochastic policy with memory period M (a multiple of L): the executed
// actions and their probabilities at time t mod M in state s after action prev.
using Executed = std::vector<std::pair<std::uint32_t, double>>;
using Rule = std::function<void(std::uint32_t t, std::uint32_t s, std::uint32_t prev, Executed&)>;
Rule deterministic_rule(const apsolve::PeriodicPolicy& pi, const Digits& d);

// V(t, s, prev): expected discounted return from time t (mod M) in s with previous action
// prev, solved densely by reduction to phase 0 (one |S||A| LU) and one refinement step.
// `error` bounds max |v - exact| a posteriori: ||b - A v||_inf / (1 - gamma), the residual
// summed in long double (A = I - gamma P_chain has ||A^-1||_inf <= 1/(1-gamma)).
struct ChainValues {
  std::uint32_t period = 1, S = 0, A = 0;
  std::vector<double> v;
  double error = 0.0;
  double at(std::uint32_t t, std::uint32_t s, std::uint32_t prev) const {
    return v[(std::uint64_t{t % period} * S + s) * A + prev];
  }
};
// nullopt when the chain has more than max_unknowns states or |S||A| > 600 (dense blocks).
std::optional<ChainValues> chain_values(const apsolve::Model& m, const Digits& d,
                                        std::uint32_t period, const Rule& rule,
                                        std::uint64_t max_unknowns = 20000);

// V*_t(s, prev) by value iteration on the compact augmented MDP; `bound` holds for every
// phase, `bound0` for phase 0 (gamma^L delta / (1 - gamma^L) plus a rounding allowance).
struct Optimum {
  std::uint32_t S = 0, A = 0;
  std::vector<std::vector<double>> V;  // V[t][s * A + prev]
  double bound = 0.0, bound0 = 0.0;
  std::uint64_t cycles = 0;
  double at(std::uint32_t t, std::uint32_t s, std::uint32_t prev) const {
    return V[t % V.size()][std::uint64_t{s} * A + prev];
  }
};
Optimum augmented_optimum(const apsolve::Model& m, const Digits& d);

// Lemma 1's right-hand side: the expectation over all successor sequences of
// sum_{tau<k} gamma^tau R(s_tau, a_tau) + gamma^k Q(s_k, a_k), starting at time t in s with
// action a, a_{tau+1} = Gamma(pi_{tau+1}(a_tau, s_{tau+1})). Q is indexed [s * |A| + a].
double trajectory_expectation(const apsolve::Model& m, const Digits& d,
                              const apsolve::PeriodicPolicy& pi, std::uint32_t t, std::uint32_t s,
                              std::uint32_t a, std::uint32_t k, const std::vector<double>& Q);

}  // namespace proofs::ref

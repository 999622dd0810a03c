// apsolve_reference: the brute-force references that the doctest suites (tests/) and
// proofs-check both use, written without apsolve's Schedule, kernel, evaluation or solvers
// (only the Model's arrays are read), so that agreement with the library means something:
// Eq. 4 by digit arithmetic, exact values on the augmented chain (phase, state, previous
// action) by a dense LU solve, the optimum by value iteration on the same augmented MDP, and
// Lemma 1's expectation by enumerating successor sequences.
#pragma once
#include <algorithm>  // the suites that include this rely on it and <cmath>
#include <cmath>
#include <cstdint>
#include <functional>
#include <optional>
#include <random>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "apsolve/model.hpp"
#include "apsolve/policy.hpp"

namespace ref {

// The fields in which two models differ, comma-separated ("" when they are the same model):
// name, description, discount (and has_discount), labels, states, factors, the CSR arrays, rewards, initial distribution
// (every double bit for bit), schedule and period. For round trips: CHECK(model_differences(a, b) == "").
std::string model_differences(const apsolve::Model& a, const apsolve::Model& b);

// Digits of a joint action, first factor most significant, and back.
std::vector<std::uint32_t> digits(std::uint32_t a, const std::vector<std::uint32_t>& n);
std::uint32_t number(const std::vector<std::uint32_t>& d, const std::vector<std::uint32_t>& n);
// Gamma_{t,prev}(proposed), Eq. 4, digit by digit: factor k is free at t iff t mod c_k = 0.
std::uint32_t gamma_proj(std::uint32_t t, std::uint32_t prev, std::uint32_t proposed,
                         const std::vector<std::uint32_t>& n, const std::vector<std::uint32_t>& c);
std::uint64_t lcm_of(const std::vector<std::uint32_t>& c);

// sum_j P(row, j) v[column_j * stride + offset].
double row_dot(const apsolve::Model& m, std::uint64_t row, std::span<const double> v,
               std::size_t stride = 1, std::size_t offset = 0);
double dot_initial(const apsolve::Model& m, const std::vector<double>& v);

// A small random FA-MDP built directly (not through apgen), rows stochastic: succ distinct
// successors per row, rewards in [-0.5, 1.5], initial mass on the first and last state.
apsolve::Model random_model(std::uint32_t S, std::vector<std::uint32_t> sizes,
                            std::vector<std::uint32_t> persistence, std::uint32_t succ,
                            double gamma, std::uint64_t seed);

// The same model with each pair unavailable with probability `fraction` (its row emptied,
// reward 0), every state keeping at least one available pair: state-dependent choices. With
// `prefix`, each state keeps its first actions only (as PRISM's and Storm's choices are).
apsolve::Model with_random_mask(apsolve::Model m, double fraction, std::uint64_t seed, bool prefix = false);

// The shape of a masked random model (the tests of state-dependent choices): S states, factor
// sizes n with persistences c, succ successors per row, discount g, the unavailable fraction.
struct MaskedShape {
  std::uint32_t S;
  std::vector<std::uint32_t> n, c;
  std::uint32_t succ;
  double g, fraction;
};
// with_random_mask(random_model(shape, seed), fraction, seed + 1), checked for consistency.
apsolve::Model masked_random_model(const MaskedShape& shape, std::uint64_t seed);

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
  std::uint32_t free_index(std::uint32_t t, std::uint32_t a) const;   // mixed radix of free digits
  std::uint32_t compose(std::uint32_t t, std::uint32_t x, std::uint32_t f) const;

  // The contract's rule "next": null, from the model's mask (copied; empty: all available).
  // executed(t, s, prev, q): Gamma_{t,prev}(q) where some proposal keeps prev's fixed digits on
  // an available pair, else q itself (the hold released); keeps(t, s, prev) says which.
  std::vector<bool> available;
  bool is_available(std::uint32_t s, std::uint32_t a) const { return available.empty() || available[std::uint64_t{s} * A + a]; }
  bool keeps(std::uint32_t t, std::uint32_t s, std::uint32_t prev) const;
  std::uint32_t executed(std::uint32_t t, std::uint32_t s, std::uint32_t prev, std::uint32_t q) const {
    return keeps(t, s, prev) ? project(t, prev, q) : q;
  }
};

// Deterministic L-periodic policies in the library's layout (actions[t][s * X_t + x]), built
// by digits: free part 0 everywhere (Algorithm 1's pi^0); the free factors of actions[s] in
// state s (a stationary policy executed under persistence); a uniformly random free part.
apsolve::PeriodicPolicy initial_policy(const apsolve::Model& m, const Digits& d);
apsolve::PeriodicPolicy stationary_policy(const apsolve::Model& m, const Digits& d,
                                          const std::vector<std::uint32_t>& actions);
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

// A deterministic finite-memory policy with memory period M (a multiple of L): the proposal
// at (t mod M, s, prev), executed as Gamma_t(prev, proposal) (Eq. 4, by digits).
struct FiniteMemoryPolicy {
  std::uint32_t period = 1, S = 0, A = 0;
  std::vector<std::uint32_t> proposal;  // [(t * S + s) * A + prev]
  std::uint32_t& at(std::uint32_t t, std::uint32_t s, std::uint32_t prev) {
    return proposal[(std::uint64_t{t % period} * S + s) * A + prev];
  }
  std::uint32_t at(std::uint32_t t, std::uint32_t s, std::uint32_t prev) const {
    return proposal[(std::uint64_t{t % period} * S + s) * A + prev];
  }
};
// An L-periodic library policy seen as a finite-memory policy with memory period M.
FiniteMemoryPolicy embed(const apsolve::PeriodicPolicy& pi, const Digits& d, std::uint32_t S,
                         std::uint32_t period);
Rule finite_memory_rule(const FiniteMemoryPolicy& p, const Digits& d);  // p must outlive it

// Policy iteration over deterministic policies with memory period M (the augmented MDP on
// (t mod M, s, prev)), from `start`: evaluate on the chain, switch every node whose best
// proposal gains more than twice the chain's error bound, until none does or the cap.
// By Lemma 3 its fixed point is Q*, whatever M. nullopt when the chain is too large.
struct FiniteMemoryIteration {
  FiniteMemoryPolicy policy;
  ChainValues values;  // of `policy`
  std::uint32_t iterations = 0;
  bool stable = false;  // the last improvement changed nothing
};
std::optional<FiniteMemoryIteration> finite_memory_iteration(const apsolve::Model& m, const Digits& d,
                                                             FiniteMemoryPolicy start,
                                                             std::uint32_t max_iterations = 30);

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
// V*(s) at phase 0 (all factors free there, so the previous action does not matter).
std::vector<double> augmented_optimum(const apsolve::Model& m);

// The open-loop baseline of Section 3, by brute force: every c-persistent action sequence
// over one period (a_t = Gamma_t(a_{t-1}, q_t), enumerated by digits, each once) is a
// macro-action whose L-step reward and distribution come from dense forward propagation
// through P; the macro MDP (discount gamma^L) is solved by policy iteration with a dense
// |S| x |S| solve per policy. `bound` is a posteriori: the Bellman residual of the macro MDP
// / (1 - gamma^L), plus rounding. nullopt beyond max_macros macro-actions.
struct OpenLoop {
  std::vector<double> values;  // V(s) at phase 0
  double objective = 0.0, bound = 0.0;
  std::uint64_t macro_actions = 0;
  std::uint32_t iterations = 0;
};
std::optional<OpenLoop> open_loop_optimum(const apsolve::Model& m, const Digits& d,
                                          std::uint64_t max_macros = 5000);

// Lemma 1's right-hand side: the expectation over all successor sequences of
// sum_{tau<k} gamma^tau R(s_tau, a_tau) + gamma^k Q(s_k, a_k), starting at time t in s with
// action a, a_{tau+1} = Gamma(pi_{tau+1}(a_tau, s_{tau+1})). Q is indexed [s * |A| + a].
double trajectory_expectation(const apsolve::Model& m, const Digits& d,
                              const apsolve::PeriodicPolicy& pi, std::uint32_t t, std::uint32_t s,
                              std::uint32_t a, std::uint32_t k, const std::vector<double>& Q);

}  // namespace ref

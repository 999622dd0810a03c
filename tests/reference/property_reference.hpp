// The properties' reference (tests/test_properties.cpp, proofs-check): written without
// apsolve's schedule, product, graph algorithms or iteration. It works on the full augmented MDP
// over (phase t, state s, previous joint action prev) with Eq. 4 by digits (ref::Digits), finds
// its probability-0/1 sets by its own graph fixed points (no threshold on any number) and
// solves the rest by policy iteration with exact evaluation by subtraction-free state
// elimination (Grassmann-Taksar-Heyman): the values it returns are the linear systems'
// solutions to a few ulps relative, also where probabilities are as small as 1e-12.
// Rows are read normalised: a node's outflow is the sum of its other entries, so its
// self-loop is 1 minus that (not the stored value). Where a row sums to 1 only up to
// rounding (1e-16) and its exit is 1e-12, the stored chain itself differs by about 1e-4
// relative; no solver can be closer to "the" value than that.
#pragma once
#include <cstdint>
#include <vector>

#include "apsolve/model.hpp"
#include "reference.hpp"

namespace ref {

struct PropertyValues {
  std::vector<double> values;  // per state at phase 0 (+infinity where infinite)
  std::uint32_t iterations = 0;
};

// max/min probability of (hold U goal); hold, goal: one byte per state.
PropertyValues reach_probability(const apsolve::Model& m, const std::vector<char>& hold,
                                 const std::vector<char>& goal, bool maximise);
// The largest over all nodes (t, s, prev) of the maximal expected number of steps until goal,
// a node outside hold or one where Pmin(hold U goal) = 0 (0 where every node is such a node).
// Pmin = 0 is a node's own: at phase t > 0 with a held action it can be positive where the
// state's phase-0 value is 0, and the other way round.
double pmin_steps(const apsolve::Model& m, const std::vector<char>& hold, const std::vector<char>& goal);
// The largest over all nodes (t, s, prev) of the library policy's expected number of steps until
// goal, a node outside hold, or one where Pmax(hold U goal) is 0 or 1 (the nodes policy iteration
// for Pmax leaves; 0 where every node is such a node); +infinity where its chain can stay for
// ever among the others.
double policy_steps(const apsolve::Model& m, const apsolve::PeriodicPolicy& policy, const std::vector<char>& hold,
                    const std::vector<char>& goal);
// The same for Rmin [F goal]: until goal or a node whose Rmin is infinite (the nodes of value 0
// that apsolve fixes on the graph count too: at least its certificate's steps).
double policy_reward_steps(const apsolve::Model& m, const apsolve::PeriodicPolicy& policy,
                           const std::vector<char>& goal);
// max/min expected reward until goal (the PRISM/Storm infinity conventions); rewards >= 0.
PropertyValues reach_reward(const apsolve::Model& m, const std::vector<char>& goal, bool maximise);
// Step-bounded: (hold U<=k goal) probability, or (reward) the expected reward of steps 0..k-1.
PropertyValues bounded(const apsolve::Model& m, const std::vector<char>& hold,
                       const std::vector<char>& goal, std::uint32_t k, bool reward, bool maximise);

// max/min long-run average reward per step (multichain included), per state at phase 0: multichain
// policy iteration (gain, then bias among the gain-optimal actions) on the augmented MDP's
// nodes reached from phase 0, each policy's gain and bias by one dense LU; small models only
// (at most 600 such nodes, else std::runtime_error).
PropertyValues long_run_average(const apsolve::Model& m, bool maximise);

// The probability of (hold U goal) under a library policy (executed by Eq. 4 with digits), per
// state at phase 0: the exact value of the chain it induces on the augmented MDP.
std::vector<double> policy_reach_probability(const apsolve::Model& m, const apsolve::PeriodicPolicy& policy,
                                             const std::vector<char>& hold, const std::vector<char>& goal);

}  // namespace ref

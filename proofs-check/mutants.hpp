// Known faults, each a solver assembled through the same interface the real one uses: a
// PhaseOperators subclass that overrides one extension point (schedule view, improvement or
// contraction modulus). proofs-check --mutant NAME runs every property against it; each mutant
// must be caught by at least one property, which shows that the properties can fail.
#pragma once
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "apsolve/model.hpp"
#include "apsolve/operators.hpp"

namespace proofs {

using OperatorFactory = std::function<std::unique_ptr<apsolve::PhaseOperators>(const apsolve::Model&)>;

struct Mutant {
  std::string name;
  std::string fault;  // one line: what is wrong
  OperatorFactory make;
};

// The real operators (single-threaded: the models are small).
OperatorFactory real_operators();
const std::vector<Mutant>& mutants();
const Mutant* find_mutant(const std::string& name);

}  // namespace proofs

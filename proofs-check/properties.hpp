// proofs-check: every claim of the paper as a property that is checked on many models and
// can fail. A property records each check in a Tally with a margin (measured / allowed, see
// README.md); the driver (main.cpp) runs it on the model family (models.hpp), shrinks the
// first failing model and writes it out (report.hpp).
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <random>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "apsolve/generators.hpp"
#include "apsolve/model.hpp"
#include "mutants.hpp"
#include "reference.hpp"

namespace proofs {

// What the checks of one property found on one or more models.
struct Tally {
  std::uint64_t checks = 0, violations = 0;
  double worst_margin = -INFINITY;            // the largest margin of any check
  std::string first;                          // the first violation, described
  std::string worst;                          // the check with the largest margin, described
  std::map<std::string, double> counts;       // what was skipped or enumerated (summed)
  std::map<std::string, double> maxima;       // best values found (maximum over models)

  // One check. `describe` runs only for the first violation and for a new worst margin.
  template <class Describe>
  void check(bool ok, double margin, Describe&& describe) {
    ++checks;
    if (std::isnan(margin)) margin = INFINITY, ok = false;  // a NaN is never a pass
    if (margin > worst_margin) {  // records are rare, so describing each one is cheap
      worst_margin = margin;
      worst = describe();
    }
    if (!ok && violations++ == 0) first = describe();
  }
  void count(const std::string& key, double amount = 1.0) { counts[key] += amount; }
  void record_max(const std::string& key, double value);
  void merge(const Tally& other);
};

struct Context {
  std::uint64_t seed = 1;
  bool inject_fault = false;             // --inject-fault: Theorem 1 claims half its modulus
  std::optional<apsolve::Model> figure1; // models/figure1.json as loaded, when found
  // The operators under test, handed to every solver call the properties make: apsolve's own
  // or a mutant's (--mutant). References (tests/reference) never use them.
  OperatorFactory operators = real_operators();
};

// The random family plus shipped models; Figure 1 only; or the large models (nnz >= 2^15)
// on which the operators' sweeps run in parallel.
enum class Scope { family, figure1, parallel };

struct Property {
  std::string name;       // the paper's numbering, e.g. "Theorem 1"
  std::string statement;  // one line: what is checked
  Scope scope = Scope::family;
  std::function<void(const apsolve::Model&, std::mt19937_64&, const Context&, Tally&)> check;
  // The model the checks read when the property draws more of it (labels, rewards), from the
  // same draws as `check`: what a counterexample file holds, so that apsolve replays it too.
  std::function<apsolve::Model(const apsolve::Model&, std::mt19937_64&)> as_checked = {};
};

std::vector<Property> operator_properties();    // operator_properties.cpp: Thm 1, Cor 1, Lem 1, Thm 2, Lem 2, Remark
std::vector<Property> optimality_properties();  // optimality_properties.cpp: Thm 3/Cor 2, Lem 3, Fig. 1, bounds
std::vector<Property> solver_properties();      // solver_properties.cpp: returned policies, direct/Krylov solves
std::vector<Property> temporal_properties();    // temporal_properties.cpp: PRISM/Storm properties under persistence

// Definition 1 by digits: the operators' layout (X_t), successor phase and modulus are the
// schedule's; a check (a violation when not). The other checks index tables by the
// reference's layout, so they stop when this fails.
bool follows_schedule(const apsolve::PhaseOperators& ops, const ref::Digits& d, Tally& tally);

// Shared numeric helpers.
double max_abs(std::span<const double> v);
double uniform(std::mt19937_64& rng, double lo, double hi);
// The slack every comparison allows on top of certified bounds: rounding of the
// comparison's own arithmetic, relative to the size of the numbers compared.
inline double slack(double scale) { return 1e-12 * (1.0 + std::abs(scale)); }

}  // namespace proofs

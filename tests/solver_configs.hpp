// Every solver configuration the suites run the same test body over.
#pragma once
#include <string>
#include <vector>

#include "apsolve/solvers.hpp"

namespace ref {

struct SolverConfig {
  std::string name;
  bool value_iteration;
  apsolve::Evaluation evaluation;
};

inline const std::vector<SolverConfig>& all_configs() {
  static const std::vector<SolverConfig> configs{
      {"ap-pi/sweeps", false, apsolve::Evaluation::sweeps},
      {"ap-pi/direct", false, apsolve::Evaluation::direct},
      {"ap-pi/krylov", false, apsolve::Evaluation::krylov},
      {"ap-vi", true, apsolve::Evaluation::automatic}};  // AP-VI takes no evaluation
  return configs;
}

inline apsolve::SolveResult run(const SolverConfig& c, const apsolve::Model& m, double tol = 1e-9) {
  apsolve::SolveOptions o;
  o.limits.tolerance = tol;
  o.evaluation = c.evaluation;
  o.limits.max_iterations = 100000;
  return c.value_iteration ? apsolve::solve_ap_vi(m, o) : apsolve::solve_ap_pi(m, o);
}

}  // namespace ref

// Evaluation::automatic (docs/algorithms.md, "Choosing the evaluation"): Krylov where a sweep
// contracts too little, sweeps elsewhere or when the linear system would not fit; the solve
// it runs gives the same answer as the method asked for by name.
#include <doctest/doctest.h>

#include <cmath>

#include "apsolve/generators.hpp"
#include "apsolve/solvers.hpp"
#include "reference.hpp"

using namespace apsolve;

TEST_CASE("evaluation choice: sweeps where gamma^L contracts fast or rows are short") {
  const Model fig = make_figure1();  // gamma^6 = 0.735, deterministic rows
  CHECK(choose_evaluation(fig).method == Evaluation::sweeps);
  Model zero = ref::random_model(20, {2}, {1}, 3, 0.0, 1);
  CHECK(choose_evaluation(zero).method == Evaluation::sweeps);
  // L = 6 at gamma = 0.95: about 22 cycles per three digits, cheaper than a Krylov solve.
  CHECK(choose_evaluation(ref::random_model(50, {2, 2}, {2, 3}, 5, 0.95, 2)).method == Evaluation::sweeps);
}

TEST_CASE("evaluation choice: Krylov where gamma^L is near 1, unless its system does not fit") {
  const Model m = ref::random_model(200, {8}, {1}, 5, 0.95, 3);
  const EvaluationChoice c = choose_evaluation(m);
  CHECK(c.method == Evaluation::krylov);
  CHECK(c.reason.find("0.95") != std::string::npos);
  const std::uint64_t tight = m.bytes() + value_table_bytes(m) + 1024;
  const EvaluationChoice small = choose_evaluation(m, tight);
  CHECK(small.method == Evaluation::sweeps);
  CHECK(small.reason.find("would need") != std::string::npos);
}

TEST_CASE("evaluation choice: Krylov's cost grows with L and with a system out of cache") {
  // L = 2, gamma = 0.95 (67 cycles per 3 digits), rows of 4: Krylov for a small system, sweeps
  // once the system (16 bytes per nonzero) is many times the working-set scale.
  CHECK(choose_evaluation(0.95, 2, 4.0, 2000).method == Evaluation::krylov);
  CHECK(choose_evaluation(0.95, 2, 4.0, 256000).method == Evaluation::sweeps);
  // The same contraction per cycle (gamma^L = 0.95^2) reached with L = 1 needs no L factor.
  CHECK(choose_evaluation(0.9025, 1, 4.0, 16000).method == Evaluation::krylov);
  CHECK(choose_evaluation(0.95, 2, 4.0, 16000).method == Evaluation::sweeps);
  // Short rows: the vector work per unknown dominates a Krylov iteration.
  CHECK(choose_evaluation(0.95, 2, 1.0, 8000).method == Evaluation::sweeps);
  // The 10^7-entry random model of issue 15 (10^5 states, rows of 20, L = 1): Krylov.
  CHECK(choose_evaluation(0.95, 1, 20.0, 1e5).method == Evaluation::krylov);
  // From the model: the unknowns are sum_t |S| X_t (here 60 (1 + 3) for c = (1, 2) on 2 x 3).
  const Model m = ref::random_model(60, {2, 3}, {1, 2}, 4, 0.95, 5);
  CHECK(choose_evaluation(m).reason == choose_evaluation(0.95, 2, 4.0, 240).reason);
}

TEST_CASE("evaluation choice: the automatic solve reports what it ran and agrees with it") {
  for (double gamma : {0.5, 0.95, 0.99}) {
    CAPTURE(gamma);
    const Model m = ref::random_model(60, {2, 3}, {1, 1}, 4, gamma, 4);
    SolveOptions o;
    const SolveResult a = solve_ap_pi(m, o);
    CHECK(a.outcome.converged());
    CHECK(a.evaluation.method == choose_evaluation(m).method);
    o.evaluation = a.evaluation.method == Evaluation::sweeps ? Evaluation::krylov : Evaluation::sweeps;
    const SolveResult b = solve_ap_pi(m, o);
    CHECK(b.evaluation.method == o.evaluation);
    CHECK(b.evaluation.reason == "requested");
    const std::vector<double> expect = ref::augmented_optimum(m);
    for (std::uint32_t s = 0; s < m.num_states(); ++s) {
      CHECK(std::abs(a.values[s] - expect[s]) <= a.outcome.error_bound + 1e-11);
      CHECK(std::abs(b.values[s] - expect[s]) <= b.outcome.error_bound + 1e-11);
    }
  }
}

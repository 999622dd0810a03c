// One Limits inside every options struct, one Outcome inside every result (issue 14, item 3):
// AP-VI refuses the options it has no use for, every solver reports an interruption in its
// own result, and evaluate_policy calls the progress callback.
#include <doctest/doctest.h>

#include <atomic>
#include <stdexcept>
#include <string>
#include <vector>

#include "apsolve/baselines.hpp"
#include "apsolve/generators.hpp"
#include "apsolve/solvers.hpp"
#include "apsolve/table_layout.hpp"
#include "reference.hpp"

using namespace apsolve;

TEST_CASE("AP-VI rejects each option it does not use, by name") {
  const Model m = make_figure1();
  const PhaseOperators ops(m, 1);
  auto rejects = [&](const SolveOptions& o, const std::string& names) {
    CHECK_THROWS_WITH_AS(solve_ap_vi(m, o), doctest::Contains(names.c_str()), std::invalid_argument);
    CHECK_THROWS_AS(solve_ap_vi(ops, o), std::invalid_argument);
  };
  for (Evaluation e : {Evaluation::sweeps, Evaluation::direct, Evaluation::krylov}) {
    SolveOptions o;
    o.evaluation = e;
    rejects(o, std::string("an evaluation method (") + to_string(e) + ")");
  }
  SolveOptions tie;
  tie.tie_tolerance = 1e-6;
  rejects(tie, "a tie tolerance (1e-06)");
  SolveOptions seed;
  seed.initial_policy_seed = 7;
  rejects(seed, "an initial-policy seed (7)");
  SolveOptions all = tie;
  all.evaluation = Evaluation::direct;
  all.initial_policy_seed = 7;
  rejects(all, "an evaluation method (direct), a tie tolerance (1e-06), an initial-policy seed (7)");
  // The defaults are accepted, and AP-PI still takes all three.
  CHECK(solve_ap_vi(m).outcome.converged());
  CHECK(solve_ap_pi(m, all).outcome.converged());
}

TEST_CASE("every solver reports `interrupted` in its result when stop is set before the solve") {
  const Model m = make_figure1();
  const std::atomic<bool> stop{true};
  Limits limits;
  limits.stop = &stop;
  SolveOptions so;
  so.limits = limits;
  const SolveResult pi = solve_ap_pi(m, so), vi = solve_ap_vi(m, so);
  CHECK(pi.outcome.status == Status::interrupted);
  CHECK(vi.outcome.status == Status::interrupted);
  CHECK(pi.outcome.iterations == 0);
  CHECK(vi.outcome.iterations == 0);
  CHECK_FALSE(pi.outcome.converged());
  const EvaluationResult ev = evaluate_policy(m, TableLayout(m.schedule, m.num_states()).initial_policy(), {limits});
  CHECK(ev.outcome.status == Status::interrupted);
  CHECK(ev.outcome.sweeps == 0);
  StandardPiOptions po;
  po.limits.stop = &stop;
  const StandardPiResult spi = solve_standard_pi(m.transitions, m.reward, m.discount, po);
  CHECK(spi.outcome.status == Status::interrupted);
  CHECK(spi.outcome.iterations == 0);
  BaselineOptions bo;
  bo.limits.stop = &stop;
  for (const std::string& name : baseline_names()) {
    CAPTURE(name);
    const BaselineResult r = solve_baseline(name, m, bo);
    CHECK(r.outcome.status == Status::interrupted);
    CHECK_FALSE(r.outcome.converged());
  }
}

// Sweeps only (Figure 1), and the automatic choice on a deterministic random chain at
// gamma = 0.99: the rule names Krylov, the probe measures c near gamma and hands over after 3
// cycles, and the certifying sweeps must go on counting from the probe's.
TEST_CASE("evaluate_policy calls progress once per cycle, ending at the reported bound") {
  const Model fig = make_figure1();
  const Model chain = ref::random_model(60, {3}, {1}, 1, 0.99, 3);
  for (const auto& [m, evaluation] : {std::pair{&fig, Evaluation::sweeps}, std::pair{&chain, Evaluation::automatic}}) {
    CAPTURE(to_string(evaluation));
    std::vector<Progress> seen;
    EvaluationOptions o;
    o.evaluation = evaluation;
    o.limits.tolerance = 1e-10;
    o.limits.progress = [&](const Progress& p) { seen.push_back(p); };
    const PeriodicPolicy pi = TableLayout(m->schedule, m->num_states()).initial_policy();
    const EvaluationResult ev = evaluate_policy(*m, pi, o);
    REQUIRE(ev.outcome.converged());
    REQUIRE(seen.size() == ev.outcome.sweeps);
    for (std::size_t k = 0; k < seen.size(); ++k) {
      CHECK(std::string(seen[k].method) == "evaluation");
      CHECK(seen[k].sweeps == k + 1);
    }
    CHECK(seen.back().bound == ev.outcome.error_bound);
    CHECK(seen.back().bound <= 1e-10);
    if (evaluation == Evaluation::automatic) {
      // The hand-over happened: sweeps alone need thousands of cycles here.
      o.evaluation = Evaluation::sweeps;
      o.limits.progress = nullptr;
      const EvaluationResult swept = evaluate_policy(*m, pi, o);
      CHECK(seen.size() > kProbeCycles);
      CHECK(seen.size() * 10 < swept.outcome.sweeps);
    }
  }
}

TEST_CASE("a baseline's limits reach its standard PI whole: progress and the sweep cap") {
  const Model m = make_figure1();
  BaselineOptions o;
  std::uint64_t calls = 0;
  o.limits.progress = [&](const Progress& p) { calls += std::string(p.method) == "standard-pi"; };
  const BaselineResult r = solve_naive(m, o);
  CHECK(r.outcome.converged());
  CHECK(calls == r.outcome.iterations);
  BaselineOptions capped;
  capped.limits.max_sweeps = 1;
  CHECK(solve_standard_pi(m.transitions, m.reward, m.discount, {capped.limits}).outcome.status ==
        Status::sweep_limit);
}

// apsolve-mpi's solvers against the serial ones that `apsolve` runs, on the shipped models and
// generated ones of every family, masked ones among them: objective and values within the sum of both certified
// bounds, and the same policy wherever no action is within a margin of the best one (a tie,
// where either answer is optimal); with the slices from the whole model and, for .fab files,
// read by range. Run under mpirun -n 1, 2 and 3.
#include <doctest/doctest.h>
#include <petscsys.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <string>
#include <utility>

#include "../test_support.hpp"
#include "apsolve/format.hpp"
#include "apsolve/generators.hpp"
#include "apsolve/mpi/distributed.hpp"
#include "apsolve/mpi/partition.hpp"
#include "apsolve/solvers.hpp"
#include "reference.hpp"

using namespace apsolve;

namespace {

struct Case {
  std::string name;
  std::function<Model()> make;
};

std::vector<Case> cases() {
  std::vector<Case> c;
  for (const char* f : {"figure1", "figure1-slippery", "open-loop-trap"})
    c.push_back({f, [f] { return load_model(std::string(APSOLVE_SOURCE_DIR) + "/models/" + f + ".json"); }});
  c.push_back({"apgen figure1", [] { return make_figure1(); }});
  auto random = [](std::uint32_t states, std::vector<std::uint32_t> sizes, std::vector<std::uint32_t> c,
                   std::uint32_t successors, std::uint64_t seed) {
    RandomOptions o;
    o.states = states, o.sizes = std::move(sizes), o.persistence = std::move(c);
    o.successors = successors, o.seed = seed, o.uniform_initial = true;
    return make_random(o);
  };
  c.push_back({"random 60 L=2", [=] { return random(60, {2, 3}, {1, 2}, 3, 5); }});
  c.push_back({"random 45 L=6 deterministic", [=] { return random(45, {2, 2, 2}, {1, 2, 3}, 1, 8); }});
  c.push_back({"random 30 L=1", [=] { return random(30, {3, 2}, {1, 1}, 4, 2); }});
  c.push_back({"random 2 states", [=] { return random(2, {2, 2}, {2, 3}, 2, 1); }});
  c.push_back({"random 1 state", [=] { return random(1, {2}, {2}, 1, 1); }});
  // State-dependent choices: the slices carry the mask, and released holds are exercised.
  c.push_back({"random 60 L=2 masked", [=] { return ref::with_random_mask(random(60, {2, 3}, {1, 2}, 3, 5), 0.4, 11); }});
  c.push_back({"random 45 L=6 masked", [=] { return ref::with_random_mask(random(45, {2, 2, 2}, {1, 2, 3}, 2, 8), 0.4, 12); }});
  c.push_back({"portfolio", [] { return make_portfolio({}); }});
  c.push_back({"traffic 1x2", [] {
                 TrafficOptions o;
                 o.rows = 1, o.cols = 2, o.persistence = {2, 3};
                 return make_traffic(o);
               }});
  return c;
}

// Whether some (phase, state, fixed part) of the policy's Q has a second free choice within
// `margin` of the best: there the serial and distributed policies may both be optimal.
bool has_ties(const Model& m, const PeriodicPolicy& pi, double margin) {
  const PhaseOperators ops(m, 1);
  SolveOptions o;
  o.limits.tolerance = 1e-12;
  const EvaluationResult ev = evaluate_policy(ops, pi, evaluation_options(o));
  std::vector<double> Q, q;
  for (std::uint32_t t = 0; t < m.period(); ++t) {
    ops.q_table(t, ev.tables, Q);
    const PhaseTables& cur = ops.phase_tables(t);
    for (std::uint32_t s = 0; s < m.num_states(); ++s)
      for (std::uint32_t x = 0; x < cur.fixed_count; ++x) {
        q.clear();
        for (std::uint32_t f = 0; f < cur.free_count; ++f)
          q.push_back(Q[std::uint64_t{s} * m.num_actions() + cur.fixed_base[x] + cur.free_offset[f]]);
        std::sort(q.rbegin(), q.rend());
        if (q.size() > 1 && q[0] - q[1] <= margin) return true;
      }
  }
  return false;
}

struct Config {
  const char* method;
  Evaluation evaluation;
  bool rcm;
  bool fab = false;  // each rank reads its rows from a .fab (read_slice), not from the model
};

}  // namespace

TEST_CASE("distributed AP-PI and AP-VI agree with the serial solvers") {
  int rank = 0, size = 1;
  MPI_Comm_rank(PETSC_COMM_WORLD, &rank);
  MPI_Comm_size(PETSC_COMM_WORLD, &size);
  const Config configs[] = {{"ap-pi", Evaluation::sweeps, false}, {"ap-pi", Evaluation::krylov, false},
                            {"ap-vi", Evaluation::automatic, false}, {"ap-pi", Evaluation::sweeps, true},
                            {"ap-pi", Evaluation::sweeps, false, true}, {"ap-vi", Evaluation::automatic, false, true},
                            {"ap-pi", Evaluation::sweeps, true, true}};
  support::TempDir dir("agreement");  // one per rank: each writes the same bytes and reads its rows
  int compared = 0, policies = 0;
  for (const Case& c : cases()) {
    const Model model = c.make();
    SolveOptions o;
    o.limits.threads = 1;
    const SolveResult serial = solve_ap_pi(model, o);
    const bool ties = has_ties(model, serial.policy, 1e-6);
    for (const Config& cfg : configs) {
      CAPTURE(c.name);
      CAPTURE(cfg.method);
      CAPTURE(to_string(cfg.evaluation));
      CAPTURE(cfg.rcm);
      CAPTURE(cfg.fab);
      std::vector<std::uint32_t> order;
      const Model* m = &model;
      Model renumbered;
      if (cfg.rcm) {
        order = mpi::cuthill_mckee_order(model);
        renumbered = mpi::renumber_states(model, order);
        m = &renumbered;
      }
      const mpi::RowRange g = mpi::row_range(PETSC_COMM_WORLD, m->num_states());
      CHECK(g.first == mpi::block_range(m->num_states(), size, rank).first);
      CHECK(g.count == mpi::block_range(m->num_states(), size, rank).count);
      mpi::RowSlice slice;
      if (cfg.fab) {
        const std::string path = (dir.path / "model.fab").string();
        write_model(model, path);
        BinaryModelFile file(path);
        slice = cfg.rcm ? mpi::read_slice(file, order, g.first, g.count) : mpi::read_slice(file, g.first, g.count);
      } else {
        slice = mpi::slice_rows(*m, g.first, g.count);
      }
      const mpi::DistributedOperators ops(PETSC_COMM_WORLD, std::move(slice), m->num_states(), 1);
      CHECK(ops.exchange_stats().ghost_fraction == doctest::Approx(mpi::ghost_fraction(*m, size)));
      SolveOptions d = o;
      d.evaluation = cfg.evaluation;
      const SolveResult dist = std::string(cfg.method) == "ap-pi" ? mpi::solve_ap_pi(ops, d) : mpi::solve_ap_vi(ops, d);
      CHECK(dist.outcome.converged());
      if (rank != 0) continue;
      const double margin = serial.outcome.error_bound + dist.outcome.error_bound;
      CHECK(std::abs(dist.objective - serial.objective) <= margin + 1e-12 * std::abs(serial.objective));
      REQUIRE(dist.values.size() == model.num_states());
      for (std::uint32_t i = 0; i < m->num_states(); ++i) {
        const std::uint32_t s = cfg.rcm ? order[i] : i;
        CHECK(std::abs(dist.values[i] - serial.values[s]) <= margin);
      }
      ++compared;
      if (ties) continue;
      ++policies;
      for (std::uint32_t t = 0; t < model.period(); ++t) {
        const std::uint64_t X = model.schedule.fixed_count(t);
        for (std::uint32_t i = 0; i < m->num_states(); ++i) {
          const std::uint32_t s = cfg.rcm ? order[i] : i;
          for (std::uint64_t x = 0; x < X; ++x)
            CHECK(dist.policy.actions[t][i * X + x] == serial.policy.actions[t][s * X + x]);
        }
      }
    }
  }
  if (rank == 0) {
    MESSAGE(compared << " distributed solves compared, " << policies << " policies compared on " << size << " rank(s)");
    CHECK(policies >= compared / 2);  // most of these models have a unique optimal policy
  }
}

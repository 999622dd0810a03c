// Row slices, the local column numbering, ghost fractions and the Cuthill-McKee renumbering,
// checked against the whole model (no communication).
#include <doctest/doctest.h>

#include <algorithm>
#include <numeric>
#include <random>

#include "apsolve/generators.hpp"
#include "apsolve/mpi/partition.hpp"
#include "apsolve/solvers.hpp"

using namespace apsolve;
using namespace apsolve::mpi;

namespace {
Model small_random(std::uint32_t states, std::uint64_t seed) {
  RandomOptions o;
  o.states = states, o.sizes = {2, 3}, o.persistence = {1, 2}, o.successors = 4, o.seed = seed;
  return make_random(o);
}

// max |s - s'| over all transitions: the bandwidth that Cuthill-McKee reduces.
std::uint32_t bandwidth(const Model& m) {
  std::uint32_t b = 0;
  for (std::uint32_t s = 0; s < m.num_states(); ++s)
    for (std::uint64_t j = m.transitions.row_start()[m.transitions.group_start()[s]];
         j < m.transitions.row_start()[m.transitions.group_start()[s + 1]]; ++j)
      b = std::max(b, s > m.transitions.column()[j] ? s - m.transitions.column()[j] : m.transitions.column()[j] - s);
  return b;
}
}  // namespace

TEST_CASE("a slice's local columns name the model's successors") {
  const Model m = small_random(50, 3);
  for (std::uint32_t ranks : {1u, 2u, 3u, 7u}) {
    std::uint32_t covered = 0;
    std::uint64_t ghost_entries = 0;
    for (std::uint32_t k = 0; k < ranks; ++k) {
      const RowRange g = block_range(m.num_states(), ranks, k);
      CHECK(g.first == covered);
      covered += g.count;
      const RowSlice sl = slice_rows(m, g.first, g.count);
      CHECK(std::is_sorted(sl.ghosts.begin(), sl.ghosts.end()));
      CHECK(std::adjacent_find(sl.ghosts.begin(), sl.ghosts.end()) == sl.ghosts.end());
      for (std::uint32_t gh : sl.ghosts) CHECK((gh < g.first || gh >= g.first + g.count));
      const TransitionMatrix& P = m.transitions;
      const TransitionMatrix& Q = sl.local.transitions;
      REQUIRE(Q.num_states() == g.count);
      const std::uint64_t j0 = P.row_start()[P.group_start()[g.first]];
      REQUIRE(Q.nnz() == P.row_start()[P.group_start()[g.first + g.count]] - j0);
      for (std::uint64_t j = 0; j < Q.nnz(); ++j) {
        const std::uint32_t c = Q.column()[j];
        const std::uint32_t global = c < g.count ? g.first + c : sl.ghosts.at(c - g.count);
        CHECK(global == P.column()[j0 + j]);
        CHECK(Q.value()[j] == P.value()[j0 + j]);
        ghost_entries += c >= g.count;
      }
      CHECK(sl.ghost_entries == std::uint64_t(std::count_if(Q.column().begin(), Q.column().end(),
                                                             [&](std::uint32_t c) { return c >= g.count; })));
    }
    CHECK(covered == m.num_states());
    CHECK(ghost_fraction(m, ranks) == doctest::Approx(double(ghost_entries) / double(m.transitions.nnz())));
  }
  CHECK(ghost_fraction(m, 1) == 0.0);
}

TEST_CASE("renumbered states keep the model: same values, permuted") {
  const Model m = small_random(40, 9);
  const std::vector<std::uint32_t> order = cuthill_mckee_order(m);
  std::vector<std::uint32_t> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  std::vector<std::uint32_t> identity(m.num_states());
  std::iota(identity.begin(), identity.end(), 0u);
  CHECK(sorted == identity);
  const Model r = renumber_states(m, order);
  CHECK_NOTHROW(r.check_consistency());
  SolveOptions o;
  o.limits.threads = 1;
  const SolveResult a = solve_ap_pi(m, o), b = solve_ap_pi(r, o);
  CHECK(std::abs(a.objective - b.objective) <= a.outcome.error_bound + b.outcome.error_bound);
  for (std::uint32_t i = 0; i < m.num_states(); ++i)
    CHECK(std::abs(b.values[i] - a.values[order[i]]) <= a.outcome.error_bound + b.outcome.error_bound);
}

TEST_CASE("Cuthill-McKee undoes a random shuffle of the traffic grid") {
  TrafficOptions o;
  o.rows = 1, o.cols = 2, o.persistence = {2, 3}, o.capacity = 2;
  const Model m = make_traffic(o);
  std::vector<std::uint32_t> shuffle(m.num_states());
  std::iota(shuffle.begin(), shuffle.end(), 0u);
  std::shuffle(shuffle.begin(), shuffle.end(), std::mt19937_64(4));
  const Model shuffled = renumber_states(m, shuffle);
  const Model ordered = renumber_states(shuffled, cuthill_mckee_order(shuffled));
  // 81 states whose successors differ in one queue by one car: the band is narrow once ordered.
  CHECK(bandwidth(ordered) * 2 < bandwidth(shuffled));
  CHECK(ghost_fraction(ordered, 4) < ghost_fraction(shuffled, 4));
}

// A failure on some ranks before the collective solve stops every rank with the status of the
// lowest failing one (apsolve-mpi's bad input and per-rank memory limits go through this).
#include <doctest/doctest.h>
#include <petscsys.h>

#include "apsolve/errors.hpp"
#include "apsolve/generators.hpp"
#include "apsolve/limits.hpp"
#include "apsolve/mpi/distributed.hpp"

using namespace apsolve;

TEST_CASE("every rank learns of one rank's failure") {
  int rank = 0, size = 1;
  MPI_Comm_rank(PETSC_COMM_WORLD, &rank);
  MPI_Comm_size(PETSC_COMM_WORLD, &size);
  CHECK_FALSE(mpi::agree_on_failure(PETSC_COMM_WORLD, std::nullopt).has_value());

  // Only the last rank fails.
  std::optional<mpi::Failure> mine;
  if (rank == size - 1) mine = mpi::Failure{2, "test: the last rank's slice is bad"};
  const std::optional<int> status = mpi::agree_on_failure(PETSC_COMM_WORLD, mine);
  REQUIRE(status.has_value());
  CHECK(*status == 2);

  // Several fail with different statuses: the lowest failing rank's wins everywhere.
  mine.reset();
  if (rank >= size / 2) mine = mpi::Failure{rank == size / 2 ? 3 : 2, "test: several ranks fail"};
  CHECK(mpi::agree_on_failure(PETSC_COMM_WORLD, mine).value_or(-1) == 3);
}

TEST_CASE("a memory limit that only some ranks' slices exceed stops all of them") {
  int rank = 0, size = 1;
  MPI_Comm_rank(PETSC_COMM_WORLD, &rank);
  MPI_Comm_size(PETSC_COMM_WORLD, &size);
  RandomOptions o;
  o.states = 3 * std::uint32_t(size) + 1;  // rank 0 gets one state more than the others
  const Model m = make_random(o);
  const mpi::RowRange g = mpi::row_range(PETSC_COMM_WORLD, m.num_states());
  const std::uint64_t need = std::uint64_t{g.count} * 1000, limit = 3000;
  std::optional<mpi::Failure> mine;
  try {
    check_memory("this rank's slice", need, limit);
  } catch (const ResourceError& e) {
    mine = mpi::Failure{2, e.what()};
  }
  CHECK(g.count == (rank == 0 ? 4u : 3u));
  CHECK(mine.has_value() == (rank == 0));
  CHECK(mpi::agree_on_failure(PETSC_COMM_WORLD, mine).value_or(-1) == 2);
}

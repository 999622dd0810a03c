// A failure on some ranks before the collective solve stops every rank with the status of the
// lowest failing one (apsolve-mpi's bad input and per-rank memory limits go through this),
// among them a bad row in one rank's range of a .fab.
#include <doctest/doctest.h>
#include <fmt/format.h>
#include <petscsys.h>

#include <string>

#include "../binary_corruptions.hpp"
#include "../test_support.hpp"
#include "apsolve/errors.hpp"
#include "apsolve/format.hpp"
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

TEST_CASE("a bad probability in rank 1's rows of a .fab stops every rank") {
  int rank = 0, size = 1;
  MPI_Comm_rank(PETSC_COMM_WORLD, &rank);
  MPI_Comm_size(PETSC_COMM_WORLD, &size);
  const Model m = corrupt::base_model();  // 5 states x 4 joint actions
  const int bad_rank = size > 1 ? 1 : 0;
  const mpi::RowRange owned = mpi::block_range(m.num_states(), std::uint32_t(size), std::uint32_t(bad_rank));
  const std::uint64_t row = m.row(owned.first, 1);
  std::string bytes = binary_model_bytes(m);
  corrupt::set_value(bytes, row, 0, 0.5 * corrupt::get<double>(bytes, corrupt::at(bytes, 4, corrupt::entry_index(bytes, row, 0))));  // checksums resealed: only this row can tell
  support::TempDir dir("failure");  // one per rank, same bytes
  const std::string path = (dir.path / "bad.fab").string();
  write_file_atomic(path, bytes);
  const std::string whole = corrupt::load_error(path);
  CHECK(whole.find(fmt::format("at /rows/{}: the probabilities sum to", row)) != std::string::npos);

  std::optional<mpi::Failure> mine;
  try {
    BinaryModelFile file(path);
    const mpi::RowRange g = mpi::row_range(PETSC_COMM_WORLD, file.header().num_states());
    if (rank == 0) file.check_whole_arrays();
    mpi::read_slice(file, g.first, g.count);
  } catch (const InputError& e) {
    mine = mpi::Failure{2, e.what()};
    CHECK(std::string(e.what()) == whole);
  }
  CHECK(mine.has_value() == (rank == bad_rank));
  CHECK(mpi::agree_on_failure(PETSC_COMM_WORLD, mine).value_or(-1) == 2);
}

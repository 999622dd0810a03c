// One rank's share of an FA-MDP: the rows of a contiguous range of states, with the successor
// columns renumbered locally (owned states first, then the ghosts: other ranks' states that
// these rows reach, in ascending global order). The value tables of a rank hold exactly those
// columns, so the library's PhaseOperators run on the slice unchanged (docs/mpi.md).
//
// slice_rows() builds the slice from a whole model in memory; read_slice() builds the same
// RowSlice from a binary container, reading only the rows first..first+count-1.
#pragma once
#include <cstdint>
#include <vector>

#include "apsolve/format.hpp"
#include "apsolve/model.hpp"

namespace apsolve::mpi {

struct RowSlice {
  std::uint32_t first = 0, count = 0;  // global states first .. first+count-1
  std::vector<std::uint32_t> ghosts;   // global ids of local columns count, count+1, ...
  Model local;                         // the rows of the owned states, local column numbering
  std::uint32_t columns() const { return count + static_cast<std::uint32_t>(ghosts.size()); }
  std::uint64_t ghost_entries = 0;     // transition entries whose successor is a ghost
};

RowSlice slice_rows(const Model& model, std::uint32_t first, std::uint32_t count);
// Equals slice_rows(load_model(path), first, count) for a valid file; a bad row in the range
// throws InputError with load_model's pointer (whole-array checks: check_whole_arrays()).
RowSlice read_slice(BinaryModelFile& file, std::uint32_t first, std::uint32_t count);
// The slice of renumber_states(load_model(path), order): new states first..first+count-1 are
// the old states order[first..], each read as a range of one state (--order rcm).
RowSlice read_slice(BinaryModelFile& file, const std::vector<std::uint32_t>& order, std::uint32_t first,
                    std::uint32_t count);

// The contiguous split PetscLayout makes with PETSC_DECIDE: the first states % ranks ranks get
// one state more. For planning and reports without a communicator.
struct RowRange {
  std::uint32_t first = 0, count = 0;
};
RowRange block_range(std::uint32_t states, std::uint32_t ranks, std::uint32_t rank);

// Fraction of all transition entries whose successor lives on another rank under block_range.
double ghost_fraction(const Model& model, std::uint32_t ranks);

// Reverse Cuthill-McKee ordering (Boost.Graph) of the graph that links s and s' when some
// action moves s to s': order[new] = old. Successors then lie near their state in index order,
// so fewer of them are on other ranks.
std::vector<std::uint32_t> cuthill_mckee_order(const Model& model);
// The same model with state order[i] renamed i (rows, rewards, initial distribution, names).
Model renumber_states(const Model& model, const std::vector<std::uint32_t>& order);

}  // namespace apsolve::mpi

// The binary container read by range (BinaryModelFile, read_slice) against the whole-model
// path: the same RowSlice as slice_rows(load_model(file)) (and, renumbered, as slice_rows of
// renumber_states), and on a damaged file the same first
// error as load_model, taken in apsolve-mpi's order (rank 0's whole-array checks, then the
// ranges by rank). No communication: every rank runs these on its own files.
#include <doctest/doctest.h>

#include <string>
#include <utility>
#include <vector>

#include "../binary_corruptions.hpp"
#include "../test_support.hpp"
#include "apsolve/errors.hpp"
#include "apsolve/format.hpp"
#include "apsolve/generators.hpp"
#include "apsolve/mpi/partition.hpp"
#include "reference.hpp"

using namespace apsolve;
using namespace apsolve::mpi;

namespace {

void check_same(const RowSlice& a, const RowSlice& b) {
  CHECK(a.first == b.first);
  CHECK(a.count == b.count);
  CHECK(a.ghosts == b.ghosts);
  CHECK(a.ghost_entries == b.ghost_entries);
  const Model &x = a.local, &y = b.local;
  CHECK(x.name == y.name);
  CHECK(x.description == y.description);
  CHECK(x.discount == y.discount);
  CHECK(x.states == y.states);
  CHECK(x.schedule.persistence() == y.schedule.persistence());
  REQUIRE(x.factors.size() == y.factors.size());
  for (std::size_t k = 0; k < x.factors.size(); ++k) CHECK(x.factors[k].values == y.factors[k].values);
  CHECK(x.transitions.group_start() == y.transitions.group_start());
  CHECK(x.transitions.row_start() == y.transitions.row_start());
  CHECK(x.transitions.column() == y.transitions.column());
  CHECK(x.transitions.value() == y.transitions.value());
  CHECK(x.reward == y.reward);
  CHECK(x.initial == y.initial);
  CHECK(x.available == y.available);
}

// Empty ranges (first, middle, end), single states, the whole model, and every rank's range
// for 2, 3 and 7 ranks (more ranks than states for the small models).
std::vector<std::pair<std::uint32_t, std::uint32_t>> ranges(std::uint32_t S) {
  std::vector<std::pair<std::uint32_t, std::uint32_t>> out{{0, 0}, {S / 2, 0}, {S, 0}, {0, 1}, {S - 1, 1}, {0, S}};
  for (std::uint32_t k : {2u, 3u, 7u})
    for (std::uint32_t r = 0; r < k; ++r) out.emplace_back(block_range(S, k, r).first, block_range(S, k, r).count);
  return out;
}

std::vector<std::pair<std::string, Model>> models() {
  std::vector<std::pair<std::string, Model>> out;
  for (const char* f : {"figure1", "figure1-slippery", "open-loop-trap"})
    out.emplace_back(f, load_model(std::string(APSOLVE_SOURCE_DIR) + "/models/" + f + ".json"));
  out.emplace_back("apgen-figure1", make_figure1());
  RandomOptions r;
  r.states = 97, r.sizes = {2, 3}, r.persistence = {1, 2}, r.successors = 5, r.seed = 4;
  out.emplace_back("random-97", make_random(r));
  out.emplace_back("random-97-masked", ref::with_random_mask(make_random(r), 0.4, 5));  // the available section
  r.states = 40, r.sizes = {2, 2, 2}, r.persistence = {1, 2, 3}, r.successors = 1, r.seed = 8;
  out.emplace_back("random-40-deterministic", make_random(r));
  out.emplace_back("portfolio", make_portfolio({}));
  TrafficOptions t;
  t.rows = 1, t.cols = 2, t.persistence = {2, 3};
  out.emplace_back("traffic", make_traffic(t));
  return out;
}

// The first error apsolve-mpi would report with `ranks` ranks on the container open() returns;
// empty when none.
template <class Open>
std::string first_error(Open&& open, std::uint32_t ranks) {
  try {
    BinaryModelFile file = open();
    file.check_whole_arrays();
    for (std::uint32_t k = 0; k < ranks; ++k) {
      const RowRange g = block_range(file.header().num_states(), ranks, k);
      read_slice(file, g.first, g.count);
    }
  } catch (const InputError& e) {
    return e.what();
  }
  return {};
}

}  // namespace

TEST_CASE("a range read from a .fab is the slice of the whole model") {
  support::TempDir dir("slice");
  int compared = 0;
  for (const auto& [name, m] : models()) {
    CAPTURE(name);
    const std::string path = (dir.path / (name + ".fab")).string();
    write_model(m, path);
    const Model whole = load_model(path);
    for (bool map : {true, false}) {
      LoadOptions o;
      o.map_file = map;
      BinaryModelFile file(path, o);
      CHECK(file.entries() == whole.transitions.nnz());
      CHECK(file.header().states == whole.states);
      CHECK(file.header().transitions.nnz() == 0);  // the header holds no arrays
      CHECK_NOTHROW(file.check_whole_arrays());
      for (const auto& [first, count] : ranges(whole.num_states())) {
        CAPTURE(first);
        CAPTURE(count);
        check_same(read_slice(file, first, count), slice_rows(whole, first, count));
        ++compared;
      }
      CHECK_THROWS_AS(file.read_rows(whole.num_states(), 1), std::invalid_argument);
      // --order rcm: the renumbered model's slices, each new state read as a range of one.
      const std::vector<std::uint32_t> order = cuthill_mckee_order(whole);
      const Model renumbered = renumber_states(whole, order);
      for (const auto& [first, count] : ranges(whole.num_states())) {
        CAPTURE(first);
        CAPTURE(count);
        check_same(read_slice(file, order, first, count), slice_rows(renumbered, first, count));
      }
    }
  }
  CHECK(compared > 200);
}

TEST_CASE("a damaged .fab read by ranges reports load_model's error") {
  support::TempDir dir("slice-bad");
  int cases = 0;
  for (const corrupt::Corruption& c : corrupt::all()) {
    CAPTURE(c.file);
    std::string bytes = binary_model_bytes(corrupt::base_model());
    c.apply(bytes);
    const std::string path = (dir.path / c.file).string();
    write_file_atomic(path, bytes);
    const std::string whole = corrupt::load_error(path);
    REQUIRE(whole.find(c.pointer) != std::string::npos);
    for (std::uint32_t ranks : {1u, 2u, 3u, 5u}) {
      CAPTURE(ranks);
      const std::string got = first_error([&] { return BinaryModelFile(path); }, ranks);
      CHECK(got == whole);
    }
    ++cases;
  }
  CHECK(cases >= 27);
}

TEST_CASE("a bad probability in one range fails that range alone") {
  support::TempDir dir("slice-row");
  const Model m = corrupt::base_model();  // 5 states x 4 actions; 3 ranks own rows 0-7, 8-15, 16-19
  std::string bytes = binary_model_bytes(m);
  const double p = corrupt::get<double>(bytes, corrupt::at(bytes, 4, corrupt::entry_index(bytes, 9, 1)));
  corrupt::set_value(bytes, 9, 1, 0.5 * p);
  const std::string path = (dir.path / "bad.fab").string();
  write_file_atomic(path, bytes);
  const std::string whole = corrupt::load_error(path);
  CHECK(whole.find("at /rows/9: the probabilities sum to") != std::string::npos);
  BinaryModelFile file(path);
  CHECK_NOTHROW(file.check_whole_arrays());  // the checksums were resealed: only row 9 is wrong
  CHECK_NOTHROW(read_slice(file, 0, 2));
  CHECK_NOTHROW(read_slice(file, 4, 1));
  std::string got;
  try {
    read_slice(file, 2, 2);
  } catch (const InputError& e) {
    got = e.what();
  }
  CHECK(got == whole);
  // The same bytes with the value array's checksum left stale: rank 0's pass names the damage.
  std::string damaged = binary_model_bytes(m);
  corrupt::set<double>(damaged, corrupt::at(damaged, 4, corrupt::entry_index(damaged, 9, 1)), 0.5 * p);
  write_file_atomic(path, damaged);
  BinaryModelFile stale(path);
  CHECK_THROWS_WITH_AS(stale.check_whole_arrays(), doctest::Contains("at /sections/value/checksum: checksum mismatch"), InputError);
}

TEST_CASE("a flipped byte: ranges without the whole-array pass never crash, and the pass names it") {
  // Ranks other than 0 read their rows before rank 0 has verified the checksums: unverified
  // bytes must give a slice or InputError, never a crash or a huge allocation.
  const std::string good = binary_model_bytes(corrupt::base_model());
  int refused = 0, unverified_refused = 0;
  for (std::size_t i = 0; i < good.size(); ++i)
    for (const char bit : {'\x01', '\x80'}) {
      CAPTURE(i);
      std::string bad = good;
      bad[i] = static_cast<char>(bad[i] ^ bit);
      std::string whole;
      try {
        binary_model_from_bytes(bad, "f.fab");
      } catch (const InputError& e) {
        whole = e.what();
      }
      CHECK(first_error([&] { return BinaryModelFile(std::string_view(bad), "f.fab"); }, 3) == whole);
      refused += !whole.empty();
      try {
        BinaryModelFile file(std::string_view(bad), "f.fab");
        for (std::uint32_t k = 0; k < 3; ++k) {
          const RowRange g = block_range(file.header().num_states(), 3, k);
          try {
            read_slice(file, g.first, g.count);
          } catch (const InputError&) {
            ++unverified_refused;
          }
        }
      } catch (const InputError&) {
      }
    }
  CHECK(refused > 1000);
  CHECK(unverified_refused > 0);
}

// Damaged binary containers, one per failure class, made from a valid one by editing bytes at
// the offsets docs/formats.md ("Binary container") documents — the layout is read here from
// that description, not from the library. Each names the pointer and message the reader must
// give. Used by test_format_binary.cpp and by make_bad_binaries (tests/bad-models/*.fab).
#pragma once
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "apsolve/errors.hpp"
#include "apsolve/format.hpp"
#include "apsolve/generators.hpp"

namespace corrupt {

// The whole reader's message for the file at `path` (empty when it loads).
inline std::string load_error(const std::string& path) {
  try {
    apsolve::load_model(path);
  } catch (const apsolve::InputError& e) {
    return e.what();
  }
  return {};
}

// The base: 5 states, 4 joint actions, 3 successors a pair, uniform initial distribution.
inline apsolve::Model base_model() {
  apsolve::RandomOptions o;
  o.states = 5;
  o.sizes = {2, 2};
  o.persistence = {1, 2};
  o.successors = 3;
  o.seed = 11;
  o.uniform_initial = true;
  return apsolve::make_random(o);
}

template <class T>
T get(const std::string& b, std::uint64_t at) {
  T v;
  std::memcpy(&v, b.data() + at, sizeof v);
  return v;
}
template <class T>
void set(std::string& b, std::uint64_t at, T v) {
  std::memcpy(b.data() + at, &v, sizeof v);
}

// Sections: 0 meta, 1 group_start, 2 row_start, 3 column, 4 value, 5 reward, 6 initial.
inline std::uint64_t entry(int i) { return 32 + 32 * static_cast<std::uint64_t>(i); }
inline std::uint64_t offset(const std::string& b, int i) { return get<std::uint64_t>(b, entry(i) + 8); }
inline std::uint64_t count(const std::string& b, int i) { return get<std::uint64_t>(b, entry(i) + 16); }
inline std::uint64_t element(const std::string& b, int i) { return get<std::uint32_t>(b, entry(i) + 4); }

inline void reseal_header(std::string& b) { set(b, 256, apsolve::xxh64(b.data(), 256)); }
inline void reseal(std::string& b, int i) {
  set(b, entry(i) + 24, apsolve::xxh64(b.data() + offset(b, i), count(b, i) * element(b, i)));
  reseal_header(b);
}
// Address of array element k of section i, and of entry k of row r (from the file's row_start).
inline std::uint64_t at(const std::string& b, int i, std::uint64_t k) {
  return offset(b, i) + k * element(b, i);
}
inline std::uint64_t entry_index(const std::string& b, std::uint64_t r, std::uint64_t k) {
  return get<std::uint64_t>(b, at(b, 2, r)) + k;
}
inline void set_value(std::string& b, std::uint64_t r, std::uint64_t k, double p) {
  set(b, at(b, 4, entry_index(b, r, k)), p);
  reseal(b, 4);
}
inline void set_column(std::string& b, std::uint64_t r, std::uint64_t k, std::uint32_t c) {
  set(b, at(b, 3, entry_index(b, r, k)), c);
  reseal(b, 3);
}
inline void set_row_start(std::string& b, std::uint64_t r, std::uint64_t v) {
  set(b, at(b, 2, r), v);
  reseal(b, 2);
}

// Version 2 (state-dependent choices): the base with row 1 (state 0, action 1) unavailable,
// written as the container of a masked model; its header checksum covers bytes 0-287, and the
// `available` section is section 7.
inline std::string masked_base_bytes() {
  apsolve::Model m = base_model();
  m.available.assign(m.transitions.num_rows(), true);
  m.available[1] = false;
  m.reward[1] = 0.0;
  apsolve::TransitionMatrix::Arrays P = std::move(m.transitions).release();
  const std::uint64_t n = P.row_start[2] - P.row_start[1];
  P.column.erase(P.column.begin() + static_cast<std::ptrdiff_t>(P.row_start[1]), P.column.begin() + static_cast<std::ptrdiff_t>(P.row_start[2]));
  P.value.erase(P.value.begin() + static_cast<std::ptrdiff_t>(P.row_start[1]), P.value.begin() + static_cast<std::ptrdiff_t>(P.row_start[2]));
  for (std::size_t r = 2; r < P.row_start.size(); ++r) P.row_start[r] -= n;
  m.transitions = apsolve::TransitionMatrix::from_arrays(std::move(P), m.available);
  return apsolve::binary_model_bytes(m);
}
inline void set_mask_word(std::string& b, std::uint64_t word) {
  set(b, offset(b, 7), word);
  set(b, entry(7) + 24, apsolve::xxh64(b.data() + offset(b, 7), count(b, 7) * element(b, 7)));
  set(b, 288, apsolve::xxh64(b.data(), 288));
}

struct Corruption {
  std::string file, pointer, message;
  std::function<void(std::string&)> apply;
};

inline std::vector<Corruption> all() {
  using B = std::string&;
  return {
      {"binary-no-available-action.fab", "/available/1", "state 1 has no available joint action",
       [](B b) { b = masked_base_bytes(); set_mask_word(b, ((std::uint64_t{1} << 20) - 1) & ~std::uint64_t{0xF2}); }},  // rows 1, 4-7 off
      {"binary-unavailable-row-listed.fab", "/rows/2", "an unavailable pair's row must list no successor",
       [](B b) { b = masked_base_bytes(); set_mask_word(b, (std::uint64_t{1} << 20) - 1 - 0b110); }},
      {"binary-truncated-header.fab", "/header",
       "the file is truncated: 100 bytes, shorter than the 264-byte header", [](B b) { b.resize(100); }},
      {"binary-truncated.fab", "/header/file_size", "the file is truncated: the header declares",
       [](B b) { b.resize(b.size() - 8); }},
      {"binary-wrong-magic.fab", "/header/magic", "not an fa-mdp binary container (wrong magic number",
       [](B b) { b[1] = 'G'; }},
      {"binary-big-endian.fab", "/header/byte_order", "the file is big-endian",
       [](B b) { set<std::uint32_t>(b, 8, 0x04030201); reseal_header(b); }},
      {"binary-version-3.fab", "/header/version", "version 3 is not supported (this apsolve reads versions 1 and 2)",
       [](B b) { set<std::uint32_t>(b, 12, 3); reseal_header(b); }},
      {"binary-header-checksum.fab", "/header/checksum", "the header is damaged",
       [](B b) { set<std::uint64_t>(b, entry(3) + 16, count(b, 3) - 1); }},
      {"binary-trailing-bytes.fab", "/header/file_size", "64 more than the header declares",
       [](B b) { b.append(64, '\0'); }},
      {"binary-section-id.fab", "/sections/3/id", "section 3 must be column (id 4), got id 9",
       [](B b) { set<std::uint32_t>(b, entry(3), 9); reseal_header(b); }},
      {"binary-element-size.fab", "/sections/column/element_bytes", "column elements have 4 bytes, not 8",
       [](B b) { set<std::uint32_t>(b, entry(3) + 4, 8); reseal_header(b); }},
      {"binary-lying-length.fab", "/sections/column/count", "run past the end of the file",
       [](B b) { set<std::uint64_t>(b, entry(3) + 16, 1ull << 40); reseal_header(b); }},
      {"binary-overlapping-arrays.fab", "/sections/value/offset", "overlaps column, which ends at byte",
       [](B b) { set<std::uint64_t>(b, entry(4) + 8, offset(b, 3)); reseal_header(b); }},
      {"binary-misaligned-array.fab", "/sections/reward/offset", "is not a multiple of 64",
       [](B b) { set<std::uint64_t>(b, entry(5) + 8, offset(b, 5) + 8); reseal_header(b); }},
      {"binary-count-mismatch.fab", "/sections/reward/count",
       "19 entries, but its 20 (state, action) pairs need 20",
       [](B b) { set<std::uint64_t>(b, entry(5) + 16, count(b, 5) - 1); reseal_header(b); }},
      {"binary-array-checksum.fab", "/sections/value/checksum", "the array is damaged",
       [](B b) { b[at(b, 4, 7) + 3] ^= 0x10; }},
      {"binary-group-offsets.fab", "/group_start/1", "offset 3, expected 1 x 4 = 4",
       [](B b) { set<std::uint64_t>(b, at(b, 1, 1), 3); reseal(b, 1); }},
      {"binary-offsets-decreasing.fab", "/row_start/3", "offsets must not decrease",
       [](B b) { set_row_start(b, 3, get<std::uint64_t>(b, at(b, 2, 2)) - 1); }},
      {"binary-empty-row.fab", "/rows/2", "the row lists no successor state",
       [](B b) { set_row_start(b, 3, get<std::uint64_t>(b, at(b, 2, 2))); }},
      {"binary-last-offset.fab", "/row_start/20", "the last offset 59 must equal the number of entries (60)",
       [](B b) { set_row_start(b, 20, 59); }},
      {"binary-column-out-of-range.fab", "/rows/4/entries/2",
       "column 5 is out of range: the model has 5 states", [](B b) { set_column(b, 4, 2, 5); }},
      {"binary-duplicate-successor.fab", "/rows/6/entries/1", "appears twice in this row (also entry 0)",
       [](B b) { set_column(b, 6, 1, get<std::uint32_t>(b, at(b, 3, entry_index(b, 6, 0)))); }},
      {"binary-unsorted-successors.fab", "/rows/1/entries/1", "successors must be in increasing state order",
       [](B b) {
         const std::uint32_t c0 = get<std::uint32_t>(b, at(b, 3, entry_index(b, 1, 0)));
         const std::uint32_t c1 = get<std::uint32_t>(b, at(b, 3, entry_index(b, 1, 1)));
         set(b, at(b, 3, entry_index(b, 1, 0)), c1);
         set_column(b, 1, 1, c0);
       }},
      {"binary-negative-probability.fab", "/rows/2/entries/1", "a probability must not be negative",
       [](B b) { set_value(b, 2, 1, -get<double>(b, at(b, 4, entry_index(b, 2, 1)))); }},
      {"binary-probability-nan.fab", "/rows/1/entries/0", "a probability must be a finite number, got the number NaN",
       [](B b) { set_value(b, 1, 0, std::numeric_limits<double>::quiet_NaN()); }},
      {"binary-probability-sum.fab", "/rows/3", "the probabilities sum to",
       [](B b) { set_value(b, 3, 0, get<double>(b, at(b, 4, entry_index(b, 3, 0))) * 0.5); }},
      {"binary-reward-infinite.fab", "/rows/5/reward", "a reward must be a finite number, got the number infinity",
       [](B b) { set(b, at(b, 5, 5), std::numeric_limits<double>::infinity()); reseal(b, 5); }},
      {"binary-initial-sum.fab", "/initial", "the initial probabilities sum to 1.2999999999999998 instead of 1",
       [](B b) { set(b, at(b, 6, 0), 0.5); reseal(b, 6); }},
      {"binary-meta-discount.fab", "/discount", "discount must satisfy 0 <= discount < 1, got 1.95",
       [](B b) {
         const std::uint64_t m = offset(b, 0);
         const std::size_t k = b.find("\"discount\":0.95", m);
         b[k + 11] = '1';
         reseal(b, 0);
       }},
  };
}

}  // namespace corrupt

// TransitionMatrix guards its invariants: from_arrays and TransitionBuilder::finish reject each
// violation with its location and words, a valid matrix keeps its arrays bit for bit, and
// max_row_length is the longest row (computed once, at construction).
#include <algorithm>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <doctest/doctest.h>

#include "apsolve/errors.hpp"
#include "apsolve/generators.hpp"
#include "apsolve/model.hpp"

namespace {

using apsolve::InputError;
using apsolve::TransitionMatrix;
using Arrays = TransitionMatrix::Arrays;

// Two states, two rows each: state 0 -> {0: .25, 1: .75} | {1: 1}, state 1 -> {0: 1} | {0: .5, 1: .5}.
Arrays valid() {
  Arrays a;
  a.group_start = {0, 2, 4};
  a.row_start = {0, 2, 3, 4, 6};
  a.column = {0, 1, 1, 0, 0, 1};
  a.value = {0.25, 0.75, 1.0, 1.0, 0.5, 0.5};
  return a;
}

// The InputError of from_arrays(a): "transition matrix: at <pointer>: <problem>".
std::string rejection(Arrays a) {
  try {
    (void)TransitionMatrix::from_arrays(std::move(a));
  } catch (const InputError& e) {
    CHECK(e.file() == "transition matrix");
    return e.what();
  }
  return "accepted";
}

std::uint64_t longest_row_by_hand(const TransitionMatrix& P) {
  std::uint64_t n = 0;
  for (std::uint64_t r = 0; r < P.num_rows(); ++r) n = std::max(n, P.row_start()[r + 1] - P.row_start()[r]);
  return n;
}

}  // namespace

TEST_CASE("a valid matrix keeps its arrays and answers its queries") {
  const Arrays a = valid();
  const TransitionMatrix P = TransitionMatrix::from_arrays(a);
  CHECK(P.group_start() == a.group_start);
  CHECK(P.row_start() == a.row_start);
  CHECK(P.column() == a.column);
  CHECK(P.value() == a.value);
  CHECK(P.num_states() == 2);
  CHECK(P.num_rows() == 4);
  CHECK(P.nnz() == 6);
  CHECK(P.group_size(1) == 2);
  CHECK(P.row_length(2) == 1);
  CHECK(P.max_row_length() == 2);

  // release gives the same arrays back; from_checked_arrays takes them without a check.
  TransitionMatrix Q = P;
  const Arrays back = std::move(Q).release();
  CHECK(back.value == a.value);
  CHECK(Q.num_states() == 0);
  CHECK(Q.max_row_length() == 0);
  CHECK(TransitionMatrix::from_checked_arrays(back).max_row_length() == 2);

  const TransitionMatrix empty;
  CHECK(empty.num_states() == 0);
  CHECK(empty.num_rows() == 0);
  CHECK(empty.max_row_length() == 0);
  CHECK(TransitionMatrix::from_arrays(Arrays{}).num_rows() == 0);
}

TEST_CASE("the builder produces the same matrix as from_arrays") {
  apsolve::TransitionBuilder b;
  b.add_entry(0, 0.25), b.add_entry(1, 0.75), b.end_row();
  const std::pair<std::uint32_t, double> one[] = {{1, 1.0}};
  b.add_row(one);
  b.end_state();
  b.add_entry(0, 1.0), b.end_row();
  b.add_entry(0, 0.5), b.add_entry(1, 0.5), b.end_row();
  b.end_state();
  const TransitionMatrix P = b.finish();
  const Arrays a = valid();
  CHECK(P.group_start() == a.group_start);
  CHECK(P.row_start() == a.row_start);
  CHECK(P.column() == a.column);
  CHECK(P.value() == a.value);

  apsolve::TransitionBuilder bad;
  bad.add_entry(0, 0.5), bad.add_entry(0, 0.5), bad.end_row(), bad.end_state();
  CHECK_THROWS_WITH_AS(bad.finish(),
                       "transition matrix: at /rows/0/entries/1: successor 0 appears twice in this row (also entry 0)",
                       InputError);
}

TEST_CASE("each violated invariant is rejected with its location") {
  Arrays a = valid();
  a.column[5] = 0;  // row 3 = {0: .5, 0: .5}
  CHECK(rejection(a) == "transition matrix: at /rows/3/entries/1: successor 0 appears twice in this row (also entry 0)");

  a = valid();  // row 3 = {1, 0, 1, 0}, unsorted: entry 2 is the first repeat, of entry 0
  a.row_start = {0, 2, 3, 4, 8}, a.column = {0, 1, 1, 0, 1, 0, 1, 0}, a.value = {0.25, 0.75, 1, 1, .25, .25, .25, .25};
  CHECK(rejection(a) == "transition matrix: at /rows/3/entries/2: successor 1 appears twice in this row (also entry 0)");

  a = valid();
  a.column[2] = 2;
  CHECK(rejection(a) == "transition matrix: at /rows/1/entries/0: column 2 is out of range: the matrix has 2 states");

  a = valid();
  a.value[0] = -0.25, a.value[1] = 1.25;
  CHECK(rejection(a) == "transition matrix: at /rows/0/entries/0: a probability must not be negative, got -0.25");

  a = valid();
  a.value[4] = std::numeric_limits<double>::quiet_NaN();
  CHECK(rejection(a) == "transition matrix: at /rows/3/entries/0: a probability must be a finite number, got the number NaN");

  a = valid();
  a.value[5] = std::numeric_limits<double>::infinity();
  CHECK(rejection(a) == "transition matrix: at /rows/3/entries/1: a probability must be a finite number, got the number infinity");

  a = valid();
  a.value[0] = 0.25 + 1e-8;
  CHECK(rejection(a) == "transition matrix: at /rows/0: the probabilities sum to 1.00000001 instead of 1 (tolerance 1e-9)");
  a.value[0] = 0.25 + 1e-10;  // within the tolerance
  CHECK(rejection(a) == "accepted");

  a = valid();  // an empty row sums to 0
  a.row_start = {0, 2, 3, 3, 6}, a.column = {0, 1, 1, 0, 0, 1}, a.value = {0.25, 0.75, 1, 0.5, 0.25, 0.25};
  CHECK(rejection(a) == "transition matrix: at /rows/2: the probabilities sum to 0 instead of 1 (tolerance 1e-9)");

  a = valid();
  a.row_start = {0, 2, 1, 4, 6};
  CHECK(rejection(a) == "transition matrix: at /row_start/2: offsets must not decrease: 1 after 2");

  a = valid();
  a.row_start[0] = 1;
  CHECK(rejection(a) == "transition matrix: at /row_start/0: the first offset must be 0, got 1");

  a = valid();
  a.row_start.back() = 5;
  CHECK(rejection(a) == "transition matrix: at /row_start/4: the last offset 5 must equal the number of entries (6)");

  a = valid();
  a.group_start = {0, 3, 2};
  CHECK(rejection(a) == "transition matrix: at /group_start/2: offsets must not decrease: 2 after 3");

  a = valid();  // groups cover 3 of the 4 rows
  a.group_start = {0, 2, 3};
  CHECK(rejection(a) == "transition matrix: at /group_start/2: the last offset 3 must equal the number of rows (4)");

  a = valid();
  a.value.pop_back();
  CHECK(rejection(a) == "transition matrix: at /value: 5 probabilities for 6 columns");

  a = valid();
  a.row_start.clear();
  CHECK(rejection(a) == "transition matrix: at /row_start: the offsets must hold at least the first offset 0");
}

TEST_CASE("max_row_length is the longest row of the generated models") {
  apsolve::RandomOptions ro;
  ro.states = 40, ro.successors = 7, ro.seed = 3;
  const apsolve::Model random = apsolve::make_random(ro);
  CHECK(random.transitions.max_row_length() == 7);
  CHECK(random.transitions.max_row_length() == longest_row_by_hand(random.transitions));

  const apsolve::Model fig = apsolve::make_figure1();
  CHECK(fig.transitions.max_row_length() == 1);  // deterministic

  const apsolve::Model portfolio = apsolve::make_portfolio({});
  const apsolve::Model traffic = apsolve::make_traffic({});
  CHECK(portfolio.transitions.max_row_length() == longest_row_by_hand(portfolio.transitions));
  CHECK(traffic.transitions.max_row_length() == longest_row_by_hand(traffic.transitions));
  CHECK(portfolio.transitions.max_row_length() > 1);
  CHECK(traffic.transitions.max_row_length() > 1);
}

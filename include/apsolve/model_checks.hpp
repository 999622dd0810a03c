// The fa-mdp/1 value rules that do not depend on JSON, shared by the fa-mdp/1 reader and the
// array builders of the Python package (python/src), so both report a bad value in the same
// words. Each returns the problem text, or "" when the value is valid; the caller adds where.
#pragma once
#include <cstdint>
#include <string>
#include <string_view>

namespace apsolve {

// Sum of a probability list: |sum - 1| <= kProbabilitySumTolerance.
inline constexpr double kProbabilitySumTolerance = 1e-9;

// "the number 0.5", "the number NaN", "the number -infinity" (the reader's description of a value).
std::string number_description(double value);
// `what` must be a finite number.
std::string finite_problem(double value, std::string_view what);
std::string discount_problem(double discount);      // finite, 0 <= discount < 1
std::string label_name_problem(std::string_view name);  // [A-Za-z_][A-Za-z0-9_]*
std::string probability_problem(double p);          // finite, not negative
// `what` names the list: "the probabilities", "the initial probabilities".
std::string probability_sum_problem(double sum, std::string_view what);
// An integer in [min, max]; `got` describes the value ("the integer 0").
std::string integer_range_problem(std::string_view what, std::uint64_t min, std::uint64_t max,
                                  std::string_view got);
std::string state_index_problem(std::string_view index, std::uint64_t states);
// `where`: "this rule", "this row"; `earlier`: the entry that already named the successor.
std::string duplicate_successor_problem(std::string_view successor, std::string_view where,
                                        std::uint64_t earlier);

}  // namespace apsolve

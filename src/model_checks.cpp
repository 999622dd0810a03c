#include "apsolve/model_checks.hpp"

#include <cmath>

#include <fmt/format.h>

namespace apsolve {

std::string number_description(double v) {
  if (std::isnan(v)) return "the number NaN";
  if (std::isinf(v)) return v > 0 ? "the number infinity" : "the number -infinity";
  return fmt::format("the number {}", v);
}

std::string finite_problem(double value, std::string_view what) {
  if (std::isfinite(value)) return {};
  return fmt::format("{} must be a finite number, got {}", what, number_description(value));
}

std::string discount_problem(double g) {
  if (auto p = finite_problem(g, "discount"); !p.empty()) return p;
  if (g >= 0.0 && g < 1.0) return {};
  return fmt::format("discount must satisfy 0 <= discount < 1, got {}", g);
}

std::string label_name_problem(std::string_view name) {
  auto letter = [](char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || c == '_'; };
  bool ok = !name.empty() && letter(name[0]);
  for (char c : name) ok = ok && (letter(c) || (c >= '0' && c <= '9'));
  if (ok) return {};
  return fmt::format("a label name must match [A-Za-z_][A-Za-z0-9_]*, got \"{}\"", name);
}

std::string probability_problem(double p) {
  if (auto problem = finite_problem(p, "a probability"); !problem.empty()) return problem;
  if (p < 0.0) return fmt::format("a probability must not be negative, got {}", p);
  return {};
}

std::string probability_sum_problem(double sum, std::string_view what) {
  if (std::abs(sum - 1.0) <= kProbabilitySumTolerance) return {};
  return fmt::format("{} sum to {} instead of 1 (tolerance 1e-9)", what, sum);
}

std::string integer_range_problem(std::string_view what, std::uint64_t min, std::uint64_t max,
                                  std::string_view got) {
  return fmt::format("{} must be an integer from {} to {}, got {}", what, min, max, got);
}

std::string state_index_problem(std::string_view index, std::uint64_t states) {
  return fmt::format("state index {} is out of range: the model has {} states (indices 0 to {})",
                     index, states, states - 1);
}

std::string duplicate_successor_problem(std::string_view successor, std::string_view where,
                                        std::uint64_t earlier) {
  return fmt::format("successor {} appears twice in {} (also entry {})", successor, where, earlier);
}

}  // namespace apsolve

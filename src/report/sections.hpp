// The report's sections, each an HTML fragment (page.cpp puts them together).
#pragma once
#include <string>

#include "apsolve/format.hpp"
#include "apsolve/report.hpp"

namespace apsolve::report_detail {

// The periodic policy: a state x phase table (sampled for large models) and, per phase, the
// distribution of the free factors' choices.
std::string policy_section(const Model& model, const Solution& solution, const ReportOptions& options);
// A step-bounded property's rules (Solution::step_policy, checked against the model when a
// stored solution is read): a state x step table, the first ReportOptions::table_phases steps.
// "" when the solution has none.
std::string step_policy_section(const Model& model, const Solution& solution, const ReportOptions& options);
// The reached (phase, state) chain as an SVG graph, phases as columns; when it is too large,
// only its size.
std::string chain_section(const Model& model, const Solution& solution, const ReportOptions& options);

// "x=1, y=0": the values of the factors in `mask` (bit k: factor k) of a joint action.
std::string factor_values(const Model& model, std::uint32_t action, std::uint64_t mask);

}  // namespace apsolve::report_detail

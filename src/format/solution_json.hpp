// Internal to src/format: the parts of an ap-solution/1 tree, shared by solution_to_json (the
// whole tree) and save_solution (solution_writer.cpp), which streams the per-state members and
// builds only the small parts: the head and any phase or step that is small enough to share a line.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "apsolve/format.hpp"

namespace apsolve::format_detail {

inline constexpr const char* kPolicyLayout = "phase-state-fixed";
inline constexpr const char* kStepLayout = "step-state-fixed";

// Checks the solution against the model (std::invalid_argument) and returns every member but
// the per-state ones, "values", "state_order", "policy" and, where the solution has one,
// "step_policy": those are present and null.
nlohmann::json solution_head(const Solution& solution, const Model& model);
// A value as ap-solution/1 writes it: +infinity (a property's infinite reward) is "inf".
nlohmann::json number_or_inf(double v);
std::vector<std::string> factor_names(const Model& model, std::uint32_t phase, bool free);
// policy.phases[t] and step_policy.steps[i], each with its per-state "actions".
nlohmann::json phase_json(const PeriodicPolicy& policy, const Model& model, std::uint32_t t);
nlohmann::json step_json(const StepPolicy& steps, const Model& model, std::uint32_t i);

}  // namespace apsolve::format_detail

// ap-solution/1's parts as trees (src/format/solution_json.hpp): the head, one phase, one step,
// the step_policy and the whole document (read back by solution_io.cpp).
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "apsolve/errors.hpp"
#include "apsolve/table_layout.hpp"
#include "solution_json.hpp"

namespace apsolve {

using nlohmann::json;

namespace format_detail {

// Property results (docs/formats.md): an infinite value or objective is the string "inf".
json number_or_inf(double v) { return std::isinf(v) && v > 0 ? json("inf") : json(v); }

std::vector<std::string> factor_names(const Model& model, std::uint32_t phase, bool free) {
  std::vector<std::string> names;
  for (std::uint32_t k = 0; k < model.schedule.num_factors(); ++k)
    if (model.schedule.is_free(k, phase) == free) names.push_back(model.factors[k].name);
  return names;
}

namespace {
// Row s of a table with X entries per state, as the list [a_0, ..., a_{X-1}].
json rows_json(const std::vector<std::uint32_t>& table, std::uint32_t states, std::uint32_t X) {
  json actions = json::array();
  actions.get_ref<json::array_t&>().reserve(states);
  for (std::uint64_t s = 0; s < states; ++s) {
    const auto first = table.begin() + static_cast<std::ptrdiff_t>(s * X);
    actions.push_back(std::vector<std::uint32_t>(first, first + X));
  }
  return actions;
}
}  // namespace

json phase_json(const PeriodicPolicy& policy, const Model& model, std::uint32_t t) {
  const std::uint32_t X = model.schedule.fixed_count(t);
  return {{"phase", t},
          {"free_factors", factor_names(model, t, true)},
          {"fixed_factors", factor_names(model, t, false)},
          {"fixed_count", X},
          {"actions", rows_json(policy.actions[t], model.num_states(), X)}};
}

json step_json(const StepPolicy& steps, const Model& model, std::uint32_t i) {
  const std::uint32_t t = i % model.schedule.period(), X = model.schedule.fixed_count(t);
  return {{"step", i}, {"phase", t}, {"fixed_count", X}, {"actions", rows_json(steps.actions[i], model.num_states(), X)}};
}

json solution_head(const Solution& solution, const Model& model) {
  const std::uint32_t S = model.num_states();
  if (solution.values.size() != S)
    throw std::invalid_argument(fmt::format("the solution has {} values, the model {} states",
                                            solution.values.size(), S));
  if (!solution.states.empty() && solution.states != model.states)
    throw std::invalid_argument("the solution's states are not the model's");
  TableLayout(model.schedule, S).check(solution.policy, true, &model);  // under a mask, released holds
  if (solution.step_policy)
    for (std::uint32_t i = 0; i < solution.step_policy->steps(); ++i)
      if (solution.step_policy->actions[i].size() != std::uint64_t{S} * model.schedule.fixed_count(i % model.period()))
        throw std::invalid_argument(fmt::format("step {} of the step policy does not have one rule per (state, fixed part)", i));
  // JSON has no NaN or infinity: NaN would come back as null and fail to load; +infinity (a
  // property's infinite expected reward) is written as the string "inf".
  auto writable = [](double v) { return std::isfinite(v) || (std::isinf(v) && v > 0); };
  for (std::uint32_t s = 0; s < S; ++s)
    if (!writable(solution.values[s]))
      throw std::invalid_argument(fmt::format("the value of state {} is not finite", s));
  if (!writable(solution.objective) || !std::isfinite(solution.seconds))
    throw std::invalid_argument("the objective and the seconds must be finite");

  json doc = json::object();
  doc["format"] = "ap-solution/1";
  doc["model"] = solution.model.empty() ? model.name : solution.model;
  doc["method"] = solution.method;
  // The model is the authority on gamma, c and L; readers check them against it.
  doc["discount"] = model.discount;
  doc["persistence"] = model.schedule.persistence();
  doc["period"] = model.period();
  doc["converged"] = solution.converged;
  doc["objective"] = number_or_inf(solution.objective);
  doc["values"] = nullptr;  // the per-state members: filled in by the caller
  doc["state_order"] = nullptr;
  doc["policy"] = nullptr;
  if (solution.step_policy) doc["step_policy"] = nullptr;
  // A bound that is not finite certifies nothing: written as null, like a missing one.
  if (solution.error_bound && std::isfinite(*solution.error_bound))
    doc["error_bound"] = *solution.error_bound;
  else
    doc["error_bound"] = nullptr;
  doc["seconds"] = solution.seconds;
  doc["iterations"] = solution.iterations;
  if (!solution.extra.is_null()) {
    if (!solution.extra.is_object())
      throw std::invalid_argument("Solution::extra must be a JSON object");
    for (const auto& [key, value] : solution.extra.items()) {
      if (doc.contains(key))
        throw std::invalid_argument("Solution::extra must not redefine the key \"" + key + "\"");
      doc[key] = value;
    }
  }
  return doc;
}

}  // namespace format_detail

json step_policy_json(const Model& model, const StepPolicy& policy) {
  json steps = json::array();
  for (std::uint32_t i = 0; i < policy.steps(); ++i) steps.push_back(format_detail::step_json(policy, model, i));
  return {{"layout", format_detail::kStepLayout}, {"steps", std::move(steps)}};
}

json solution_to_json(const Solution& solution, const Model& model) {
  using namespace format_detail;
  json doc = solution_head(solution, model);
  json values = json::object();
  for (std::uint32_t s = 0; s < model.num_states(); ++s) values[model.states[s]] = number_or_inf(solution.values[s]);
  doc["values"] = std::move(values);
  doc["state_order"] = model.states;
  json phases = json::array();
  for (std::uint32_t t = 0; t < model.period(); ++t) phases.push_back(phase_json(solution.policy, model, t));
  doc["policy"] = {{"layout", kPolicyLayout}, {"phases", std::move(phases)}};
  if (solution.step_policy) doc["step_policy"] = step_policy_json(model, *solution.step_policy);
  return doc;
}

}  // namespace apsolve

// ap-solution/1: writing a solve's result and reading it back against its model.
// Policy layout "phase-state-fixed" (docs/formats.md):
//   policy.phases[t].actions[s][x] = PeriodicPolicy::actions[t][s * X_t + x].
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "apsolve/table_layout.hpp"
#include "apsolve/errors.hpp"
#include "apsolve/format.hpp"
#include "json_check.hpp"
#include "solution_json.hpp"

namespace apsolve {

namespace {

using namespace format_detail;

constexpr double kDiscountTolerance = 1e-12;

class SolutionReader {
public:
  SolutionReader(const json& doc, const std::string& file, const Model& model)
      : doc_(doc), file_(file), check_(file), model_(model) {}
  Solution read();

private:
  void read_values(Solution& out);
  void read_policy(Solution& out);
  void read_phase(std::uint32_t t, const json& phase, const Ptr& at, Solution& out);
  double read_number_or_inf(const json& v, const Ptr& at, std::string_view what) const {
    if (v.is_string() && v.get_ref<const std::string&>() == "inf") return HUGE_VAL;
    return check_.finite(v, at, what);
  }
  void names_match(const json& v, const Ptr& at, const std::vector<std::string>& expected,
                   std::string_view what) const;

  const json& doc_;
  std::string file_;
  Checker check_;
  const Model& model_;
  const Ptr root_;
};

Solution SolutionReader::read() {
  if (!doc_.is_object())
    check_.fail(root_, "a solution must be a JSON object, got " + describe(doc_));
  const Ptr at_format(root_, "format");
  const json& format = check_.need(doc_, "format", root_);
  if (!format.is_string() || format.get_ref<const std::string&>() != "ap-solution/1")
    check_.fail(at_format, "format must be the string \"ap-solution/1\", got " + describe(format));

  Solution out;
  out.model = check_.string(check_.need(doc_, "model", root_), Ptr(root_, "model"), "model");
  out.method = check_.string(check_.need(doc_, "method", root_), Ptr(root_, "method"), "method");

  const Ptr at_discount(root_, "discount");
  out.discount = check_.finite(check_.need(doc_, "discount", root_), at_discount, "discount");
  if (!(std::abs(out.discount - model_.discount) <= kDiscountTolerance))
    check_.fail(at_discount, fmt::format("discount {} differs from the model's {}", out.discount,
                                         model_.discount));

  const Ptr at_c(root_, "persistence");
  const auto& c = check_.list(check_.need(doc_, "persistence", root_), at_c, "persistence");
  const auto& expected_c = model_.schedule.persistence();
  if (c.size() != expected_c.size())
    check_.fail(at_c, fmt::format("persistence has {} entries, the model has {} factors", c.size(),
                                  expected_c.size()));
  for (std::uint32_t k = 0; k < c.size(); ++k) {
    const Ptr ak(at_c, k);
    const auto ck = check_.integer(c[k], ak, "persistence", 1, UINT32_MAX);
    if (ck != expected_c[k])
      check_.fail(ak, fmt::format("persistence {} differs from the model's {} for factor {}", ck,
                                  expected_c[k], quote(model_.factors[k].name)));
    out.persistence.push_back(static_cast<std::uint32_t>(ck));
  }
  const Ptr at_L(root_, "period");
  out.period = static_cast<std::uint32_t>(
      check_.integer(check_.need(doc_, "period", root_), at_L, "period", 1, UINT32_MAX));
  if (out.period != model_.period())
    check_.fail(at_L, fmt::format("period {} differs from the model's period {}", out.period,
                                  model_.period()));

  out.converged =
      check_.boolean(check_.need(doc_, "converged", root_), Ptr(root_, "converged"), "converged");
  out.objective = read_number_or_inf(check_.need(doc_, "objective", root_), Ptr(root_, "objective"), "objective");
  read_values(out);

  const Ptr at_bound(root_, "error_bound");
  const json& bound = check_.need(doc_, "error_bound", root_);
  if (!bound.is_null()) {
    out.error_bound = check_.finite(bound, at_bound, "error_bound");
    if (*out.error_bound < 0.0) check_.fail(at_bound, "error_bound must not be negative");
  }
  read_policy(out);
  if (const json* steps = check_.find(doc_, "step_policy"))
    out.step_policy = step_policy_from_json(*steps, model_, file_);

  const Ptr at_seconds(root_, "seconds");
  out.seconds = check_.finite(check_.need(doc_, "seconds", root_), at_seconds, "seconds");
  if (out.seconds < 0.0) check_.fail(at_seconds, "seconds must not be negative");
  if (const json* it = check_.find(doc_, "iterations"))
    out.iterations = check_.integer(*it, Ptr(root_, "iterations"), "iterations", 0, UINT64_MAX);

  static const char* const known[] = {"format",    "model",      "method",      "discount",
                                      "persistence", "period",   "converged",   "objective",
                                      "values",    "state_order", "error_bound", "policy",
                                      "seconds",   "iterations", "step_policy"};
  for (const auto& [key, value] : doc_.get_ref<const json::object_t&>()) {
    bool is_known = false;
    for (const char* k : known) is_known = is_known || key == k;
    if (!is_known) out.extra[key] = value;
  }
  return out;
}

void SolutionReader::read_values(Solution& out) {
  const std::uint32_t S = model_.num_states();
  NameIndex index;
  index.reserve(S);
  for (std::uint32_t s = 0; s < S; ++s) index.add(model_.states[s], s);

  if (const json* order = check_.find(doc_, "state_order")) {
    const Ptr at(root_, "state_order");
    const auto& list = check_.list(*order, at, "state_order");
    if (list.size() != S)
      check_.fail(at, fmt::format("state_order lists {} states, the model has {}", list.size(), S));
    for (std::uint32_t s = 0; s < S; ++s) {
      const Ptr as(at, s);
      if (check_.string(list[s], as, "a state name") != model_.states[s])
        check_.fail(as, fmt::format("state {} is {} in the model", s, quote(model_.states[s])));
    }
  }

  const Ptr at(root_, "values");
  const json& values = check_.need(doc_, "values", root_);
  check_.object(values, at, "values (an object state -> value)");
  out.values.assign(S, 0.0);
  std::vector<bool> seen(S, false);
  for (const auto& [key, value] : values.get_ref<const json::object_t&>()) {
    const Ptr ak(at, key);
    const auto s = index.find(key);
    if (!s) check_.fail(ak, "unknown state name " + quote(key));
    out.values[*s] = read_number_or_inf(value, ak, "a value");
    seen[*s] = true;
  }
  for (std::uint32_t s = 0; s < S; ++s)
    if (!seen[s]) check_.fail(at, "no value for state " + quote(model_.states[s]));
  out.states = model_.states;
}

void SolutionReader::read_policy(Solution& out) {
  const Ptr at(root_, "policy");
  const json& policy = check_.need(doc_, "policy", root_);
  check_.object(policy, at, "policy");
  const Ptr at_layout(at, "layout");
  const json& layout = check_.need(policy, "layout", at);
  if (!layout.is_string() || layout.get_ref<const std::string&>() != kPolicyLayout)
    check_.fail(at_layout, fmt::format("layout must be the string \"{}\", got {}", kPolicyLayout,
                                       describe(layout)));
  const Ptr at_phases(at, "phases");
  const auto& phases = check_.list(check_.need(policy, "phases", at), at_phases, "phases");
  if (phases.size() != model_.period())
    check_.fail(at_phases, fmt::format("the policy has {} phases, the model's period is {}",
                                       phases.size(), model_.period()));
  out.policy.actions.resize(phases.size());
  for (std::uint32_t t = 0; t < phases.size(); ++t) {
    const Ptr at_t(at_phases, t);
    read_phase(t, phases[t], at_t, out);
  }
  try {
    TableLayout(model_.schedule, model_.num_states()).check(out.policy, true, &model_);  // a released hold's entry too
  } catch (const std::invalid_argument& e) {
    check_.fail(at, e.what());
  }
}

void SolutionReader::read_phase(std::uint32_t t, const json& phase, const Ptr& at, Solution& out) {
  const Schedule& sc = model_.schedule;
  const std::uint32_t S = model_.num_states(), X = sc.fixed_count(t);
  check_.object(phase, at, "a phase");
  // The descriptive members are optional; where present they must describe this model.
  if (const json* v = check_.find(phase, "phase")) {
    const Ptr ap(at, "phase");
    if (check_.integer(*v, ap, "phase", 0, UINT32_MAX) != t)
      check_.fail(ap, fmt::format("phase {} is listed at position {}", v->dump(), t));
  }
  if (const json* v = check_.find(phase, "fixed_count")) {
    const Ptr ax(at, "fixed_count");
    if (check_.integer(*v, ax, "fixed_count", 1, UINT32_MAX) != X)
      check_.fail(ax, fmt::format("fixed_count is {}, the model has {} fixed parts at phase {}",
                                  v->dump(), X, t));
  }
  if (const json* v = check_.find(phase, "free_factors"))
    names_match(*v, Ptr(at, "free_factors"), factor_names(model_, t, true), "free factors");
  if (const json* v = check_.find(phase, "fixed_factors"))
    names_match(*v, Ptr(at, "fixed_factors"), factor_names(model_, t, false), "fixed factors");

  const Ptr at_actions(at, "actions");
  const auto& rows = check_.list(check_.need(phase, "actions", at), at_actions, "actions");
  if (rows.size() != S)
    check_.fail(at_actions, fmt::format("actions has {} entries, one per state ({}) is required",
                                        rows.size(), S));
  auto& table = out.policy.actions[t];
  table.resize(std::uint64_t{S} * X);
  for (std::uint32_t s = 0; s < S; ++s) {
    const Ptr as(at_actions, s);
    const auto& row = check_.list(rows[s], as, "a state's actions");
    if (row.size() != X)
      check_.fail(as, fmt::format("{} actions are given, phase {} has {} fixed parts", row.size(),
                                  t, X));
    for (std::uint32_t x = 0; x < X; ++x) {
      const Ptr ax(as, x);
      const auto a = static_cast<std::uint32_t>(
          check_.integer(row[x], ax, "a joint action", 0, sc.num_actions() - 1));
      if (!model_.is_available(model_.row(s, a)))
        check_.fail(ax, fmt::format("action {} {} is not available in state \"{}\"", a, model_.action_label(a),
                                    model_.states[s]));
      if (!is_candidate(model_, t, s, x, a))  // under a mask a released hold may change it
        check_.fail(ax, fmt::format("action {} {} changes a factor that is fixed at phase {} "
                                    "(its fixed part is {}, not {})",
                                    a, model_.action_label(a), t, sc.fixed_part(t, a), x));
      table[std::uint64_t{s} * X + x] = a;
    }
  }
}

void SolutionReader::names_match(const json& v, const Ptr& at,
                                 const std::vector<std::string>& expected,
                                 std::string_view what) const {
  const auto& list = check_.list(v, at, what);
  bool same = list.size() == expected.size();
  for (std::size_t i = 0; same && i < list.size(); ++i)
    same = list[i].is_string() && list[i].get_ref<const std::string&>() == expected[i];
  if (!same)
    check_.fail(at, fmt::format("the {} do not match the model's: expected {}", what,
                                json(expected).dump()));
}

}  // namespace

json solution_to_json(const Solution& solution, const Model& model) {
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

Solution solution_from_json(const nlohmann::json& doc, const std::string& file,
                            const Model& model) {
  return SolutionReader(doc, file, model).read();
}

Solution load_solution(const std::filesystem::path& path, const Model& model,
                       const LoadOptions& options) {
  return solution_from_json(read_document(path, options.memory_limit, options.stop), path == "-" ? "<stdin>" : path.string(), model);
}

}  // namespace apsolve

// The front door's one path from a request to an Answer (docs/algorithms.md, "The front
// door"): admit, run the method, assemble the ap-solution/1 document.
#include <chrono>
#include <cmath>
#include <utility>

#include "apsolve/baselines.hpp"
#include "apsolve/errors.hpp"
#include "apsolve/request.hpp"

namespace apsolve {

namespace {

// The fields every ap-solution/1 has; the model's own come from the model.
Solution base_solution(const Model& model, const std::string& method, const Outcome& outcome,
                       double objective, std::vector<double> values, PeriodicPolicy policy) {
  Solution s;
  s.model = model.name;
  s.method = method;
  s.discount = model.discount;
  s.persistence = model.schedule.persistence();
  s.period = model.period();
  s.converged = outcome.converged();
  s.objective = objective;
  s.states = model.states;
  s.values = std::move(values);
  s.policy = std::move(policy);
  s.seconds = outcome.seconds;
  s.iterations = outcome.iterations;
  return s;
}

nlohmann::json history_json(const std::vector<IterationRecord>& history) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& h : history)
    out.push_back({{"iteration", h.iteration}, {"sweeps", h.sweeps}, {"changed", h.changed},
                   {"residual", h.residual},
                   {"bound", std::isfinite(h.bound) ? nlohmann::json(h.bound) : nlohmann::json()},
                   {"seconds", h.seconds}, {"evaluation_seconds", h.evaluation_seconds},
                   {"selection_seconds", h.selection_seconds}, {"improvement_seconds", h.improvement_seconds},
                   {"certificate_seconds", h.certificate_seconds}});
  return out;
}

Answer answer_from_baseline(const Model& model, BaselineResult r) {
  Answer a;
  a.outcome = r.outcome;
  a.solved = r.solved;
  a.policy_exact = r.policy_exact;
  a.solution = base_solution(model, r.method, r.outcome, r.objective, std::move(r.values), std::move(r.policy));
  Solution& s = a.solution;
  s.extra = std::move(r.extra);
  s.extra["evaluation_error_bound"] = r.outcome.error_bound;  // a baseline certifies no distance to V*
  s.extra["policy_exact"] = r.policy_exact;
  s.extra["solved"] = {{"states", r.solved.states}, {"actions", r.solved.actions},
                       {"entries", r.solved.entries}, {"bytes", r.solved.bytes}};
  return a;
}

}  // namespace

Solution property_solution(const Model& model, const PropertyResult& r) {
  auto number = [](double v) { return std::isinf(v) ? nlohmann::json("inf") : nlohmann::json(v); };
  Solution s = base_solution(model, "property", r.outcome, r.result, r.values, r.policy);
  s.error_bound = r.outcome.error_bound;
  s.extra["property"] = r.property.text;
  s.extra["result"] = number(r.result);
  s.extra["bounds"] = nlohmann::json::array({number(r.lower), number(r.upper)});
  s.extra["status"] = to_string(r.outcome.status);
  s.extra["stopping_rule"] = {{"kind", to_string(r.tolerance_kind)},
                              {"tolerance", r.tolerance},
                              {"met", r.outcome.converged()}};
  if (r.property.bounded()) s.step_policy = r.steps;
  return s;
}

Answer answer_from(const Model& model, SolveResult r, const Request& request) {
  Answer a;
  a.outcome = r.outcome;
  a.evaluates = r.method == "ap-pi";
  a.evaluation = r.evaluation;
  a.evaluation_seconds = r.evaluation_seconds;
  a.improvement_seconds = r.improvement_seconds;
  a.work = r.work;
  Solution& s = a.solution = base_solution(model, r.method, r.outcome, r.objective, std::move(r.values),
                                           std::move(r.policy));
  s.error_bound = r.outcome.error_bound;
  s.extra["status"] = to_string(r.outcome.status);
  s.extra["evaluation"] = a.evaluates ? to_string(r.evaluation.method) : "none";
  s.extra["sweeps"] = r.outcome.sweeps;
  s.extra["tolerance"] = request.limits.tolerance;
  s.extra["statistics"] = history_json(r.history);
  a.history = std::move(r.history);
  return a;
}

Answer solve(const Model& model, const Request& request, const std::string& source) {
  admit_request(request);
  if (request.property) {  // undiscounted: the discount and its overflow rule do not apply
    const Property prop = parse_property(*request.property);
    Answer a;
    PropertyResult r;
    if (request.method == kPropertyBaseline) {
      AugmentedPropertyResult ar = solve_augmented_property(model, prop, baseline_options(request));
      r = std::move(ar.result);
      a.solved = ar.solved;
    } else {
      PropertyOptions options;
      options.limits = request.limits;
      options.horizon = request.horizon;
      options.chain_bias = request.chain_bias;
      r = check_property(model, prop, options);
    }
    a.outcome = r.outcome;
    a.solution = property_solution(model, r);
    if (request.method == kPropertyBaseline) {
      a.solution.extra["route"] = kPropertyBaseline;  // solved on the augmented product
      a.solution.extra["solved"] = {{"states", a.solved.states}, {"actions", a.solved.actions},
                                    {"entries", a.solved.entries}, {"bytes", a.solved.bytes}};
    }
    a.property = std::move(r);
    return a;
  }
  admit_model(model, source);
  if (is_baseline(request.method))
    return answer_from_baseline(model, solve_baseline(request.method, model, baseline_options(request)));
  const SolveOptions options = solve_options(request);
  return answer_from(model, request.method == "ap-pi" ? solve_ap_pi(model, options) : solve_ap_vi(model, options),
                     request);
}

Answer evaluate(const Model& model, const PeriodicPolicy& policy, const Request& request,
                const std::string& method, const std::string& source) {
  Request r = request;
  r.method = "ap-pi";  // the options of an evaluation are AP-PI's: limits and evaluation
  admit_request(r);
  if (request.seed || request.budget || request.tie_tolerance != kDefaultTieTolerance || request.elimination)
    throw RequestError("an evaluation has no initial policy, budget, improvement ties or action elimination");
  admit_model(model, source);
  EvaluationResult ev = evaluate_policy(model, policy, EvaluationOptions{request.limits, request.evaluation});
  Answer a;
  a.outcome = ev.outcome;
  a.solution = base_solution(model, method, ev.outcome, ev.objective, std::move(ev.values), policy);
  a.solution.extra["evaluation_error_bound"] = ev.outcome.error_bound;
  return a;
}

Comparison compare(const Model& model, const Request& request, const std::string& source,
                   const std::function<std::uint64_t(bool)>& measure) {
  using clock = std::chrono::steady_clock;
  Comparison out;
  std::vector<std::string> methods{"ap-pi"};
  for (const std::string& name : baseline_names()) methods.push_back(name);
  for (const std::string& name : methods) {
    Request r = request;
    r.method = name;
    if (name == "ap-pi") {  // the budget bounds AP-PI too, as its memory limit
      if (r.budget) r.limits.memory_limit = *r.budget;
      r.budget.reset();
    } else {  // AP-PI's own options stay with AP-PI
      r.evaluation = Evaluation::automatic;
      r.tie_tolerance = kDefaultTieTolerance;
      r.elimination = false;
    }
    CompareRow row;
    row.method = name;
    if (request.property && name != kPropertyBaseline && name != "ap-pi") {
      row.skipped = "answers the discounted objective only";
      out.rows.push_back(std::move(row));
      continue;
    }
    if (request.property && name == kPropertyBaseline && !request.horizon.is_default()) {
      row.skipped = "answers PRISM's C<=k only (no discount, terminal reward or per-step values)";
      out.rows.push_back(std::move(row));
      continue;
    }
    try {
      if (measure) measure(true);
      const auto t0 = clock::now();
      const Answer a = solve(model, r, source);
      row.seconds = std::chrono::duration<double>(clock::now() - t0).count();
      if (measure) row.peak_bytes = measure(false);
      if (a.outcome.status == Status::interrupted) {
        out.interrupted = true;
        return out;
      }
      row.objective = a.solution.objective;
      row.lower = a.property ? a.property->lower : row.objective;
      row.upper = a.property ? a.property->upper : row.objective;
      row.converged = a.outcome.converged();
      if (name == "ap-pi") out.reference = a.solution;
      if (name == "ap-pi" && a.property) {  // the AP route of a property solves its product
        row.states = a.property->product_nodes, row.actions = a.property->product_rows;
        row.entries = a.property->product_entries;
      } else if (name == "ap-pi") {
        row.states = model.num_states(), row.actions = model.transitions.num_rows();
        row.entries = model.transitions.nnz();
      } else {
        row.states = a.solved.states, row.actions = a.solved.actions, row.entries = a.solved.entries;
      }
    } catch (const ResourceError& e) {
      if (name == "ap-pi") throw;  // the reference row must exist
      row.skipped = e.what();
    }
    out.rows.push_back(std::move(row));
  }
  return out;
}

}  // namespace apsolve

// The front door's refusals and the options a request runs with (docs/algorithms.md, "The
// front door"): every face reports the same refusal with the same message.
#include <cmath>

#include <fmt/format.h>

#include "apsolve/baselines.hpp"
#include "apsolve/errors.hpp"
#include "apsolve/properties.hpp"
#include "apsolve/request.hpp"

namespace apsolve {

const std::vector<std::string>& method_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n{"ap-pi", "ap-vi"};
    for (const std::string& b : baseline_names()) n.push_back(b);
    return n;
  }();
  return names;
}

bool is_baseline(const std::string& method) {
  for (const std::string& b : baseline_names())
    if (b == method) return true;
  return false;
}

SolveOptions solve_options(const Request& r) {
  SolveOptions o;
  o.limits = r.limits;
  o.evaluation = r.evaluation;
  o.tie_tolerance = r.tie_tolerance;
  o.elimination = r.elimination;
  if (r.method == "ap-pi") o.initial_policy_seed = r.seed;
  return o;
}

BaselineOptions baseline_options(const Request& r) {
  BaselineOptions o;
  o.limits = r.limits;  // the same tolerance, caps, threads and stop flag as AP-PI
  if (r.budget) o.limits.memory_limit = *r.budget;
  if (r.seed) o.seed = *r.seed;
  return o;
}

void admit_request(const Request& r) {
  bool known = false;
  for (const std::string& m : method_names()) known = known || m == r.method;
  if (!known) {
    std::string names;
    for (const std::string& m : method_names()) names += (names.empty() ? "" : ", ") + m;
    throw RequestError(fmt::format("method must be one of {}, got \"{}\"", names, r.method));
  }
  const Limits& l = r.limits;
  if (!(l.tolerance > 0.0) || !std::isfinite(l.tolerance))
    throw RequestError(fmt::format("tolerance must be a positive finite number, got {}", l.tolerance));
  if (l.max_iterations && *l.max_iterations == 0) throw RequestError("max_iterations must be at least 1, got 0");
  if (l.max_sweeps && *l.max_sweeps == 0) throw RequestError("max_sweeps must be at least 1, got 0");
  if (l.threads > kMaxThreads)
    throw RequestError(fmt::format("threads must be from 1 to {} (0: all cores), got {}", kMaxThreads, l.threads));
  if (r.budget && *r.budget == 0) throw RequestError("budget must be a positive size, got 0");
  if (!(r.tie_tolerance >= 0.0) || !std::isfinite(r.tie_tolerance))
    throw RequestError(fmt::format("tie tolerance must be a finite number >= 0, got {}", r.tie_tolerance));
  if (r.property) {
    std::string unused;
    auto add = [&](const std::string& what) { unused += (unused.empty() ? "" : ", ") + what; };
    if (r.method != "ap-pi" && r.method != kPropertyBaseline)
      throw RequestError(fmt::format("the {} method answers the discounted objective only; a property is "
                                     "checked by ap-pi (the default) or by the {} baseline (its product route)",
                                     r.method, kPropertyBaseline));
    if (r.evaluation != Evaluation::automatic) add(fmt::format("an evaluation method ({})", to_string(r.evaluation)));
    if (r.tie_tolerance != kDefaultTieTolerance) add(fmt::format("a tie tolerance ({:g})", r.tie_tolerance));
    if (r.elimination) add("action elimination");
    if (r.seed) add(fmt::format("a seed ({})", *r.seed));
    if (r.budget && r.method != kPropertyBaseline) add("a budget (it bounds the augmented baseline)");
    if (!unused.empty())
      throw RequestError("a property is solved on the (phase, state, held values) product by its own sound "
                         "iteration, so it takes no " + unused + " (these are the discounted solvers' options)");
    const Property parsed = parse_property(*r.property);  // refused before the model is read
    if (!r.horizon.is_default() && r.method == kPropertyBaseline)
      throw RequestError("a discount, terminal reward or per-step values are options of ap-pi's R[C<=k]; the " +
                         std::string(kPropertyBaseline) + " baseline answers PRISM's C<=k only");
    if (!r.horizon.is_default() && parsed.path != PathOperator::cumulative)
      throw RequestError("a discount, terminal reward or per-step values apply to R[C<=k] only, not to " +
                         parsed.text);
    return;
  }
  if (!r.horizon.is_default())
    throw RequestError("a discount, terminal reward or per-step values are options of an R[C<=k] property");
  if (r.limits.tolerance_kind != ToleranceKind::absolute)
    throw RequestError("a relative tolerance is a stopping rule of property checks (--property); the discounted "
                       "solvers certify an absolute bound on max_s |V(s) - V*(s)|");
  if (r.method == "ap-vi") {
    SolveOptions o = solve_options(r);
    o.initial_policy_seed = r.seed;  // AP-VI has none: refused, not ignored
    try {
      check_ap_vi_options(o);
    } catch (const std::invalid_argument& e) {
      throw RequestError(e.what());
    }
  }
  if (is_baseline(r.method) && r.elimination)
    throw RequestError(fmt::format("the {} baseline has no AP-PI improvement to eliminate actions from, but was given "
                                   "action elimination", r.method));
  if (is_baseline(r.method) && (r.evaluation != Evaluation::automatic || r.tie_tolerance != kDefaultTieTolerance))
    throw RequestError(fmt::format("the {} baseline has no AP-PI evaluation or improvement ties, but was given {}",
                                   r.method, r.evaluation != Evaluation::automatic
                                                 ? fmt::format("an evaluation method ({})", to_string(r.evaluation))
                                                 : fmt::format("a tie tolerance ({:g})", r.tie_tolerance)));
  if (!is_baseline(r.method) && r.budget)
    throw RequestError(fmt::format("a budget bounds what a baseline builds; {} builds nothing (use the memory limit)",
                                   r.method));
}

void admit_model(const Model& model, const std::string& source) {
  const std::string file = source.empty() ? model.name : source;
  require_discount(model, file);
  // Values reach max |R| / (1 - gamma): a model where that overflows is refused rather than
  // solved into inf and NaN (at discount 0 the largest rewards still solve).
  std::uint64_t worst = 0;
  for (std::uint64_t r = 0; r < model.reward.size(); ++r)
    if (std::abs(model.reward[r]) > std::abs(model.reward[worst])) worst = r;
  if (model.reward.empty() || std::isfinite(model.reward[worst] / (1.0 - model.discount))) return;
  const std::uint32_t A = model.num_actions();
  throw InputError(file, "",
                   fmt::format("reward {:g} (state {}, action {}) at discount {} would make the "
                               "values overflow: |R| / (1 - discount) exceeds the largest double",
                               model.reward[worst], model.states[worst / A],
                               model.action_label(static_cast<std::uint32_t>(worst % A)), model.discount));
}

}  // namespace apsolve

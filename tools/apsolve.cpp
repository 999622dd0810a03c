// apsolve: solve an fa-mdp/1 model with AP-PI or AP-VI, evaluate or simulate a stored policy.
// Exit status: 0 solved, 1 not converged, 2 bad input or usage, 3 I/O failure,
// 129/130/143 interrupted (docs/cli.md).
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include <fmt/format.h>

#include "apsolve/analysis.hpp"
#include "apsolve/errors.hpp"
#include "apsolve/explicit.hpp"
#include "apsolve/format.hpp"
#include "apsolve/limits.hpp"
#include "apsolve/properties.hpp"
#include "apsolve/report.hpp"
#include "apsolve/simulation.hpp"
#include "apsolve/solvers.hpp"
#include "apsolve/version.hpp"
#include "cli/compare.hpp"  // the baselines and --compare
#include "cli/common.hpp"
#include "cli/report.hpp"  // apsolve report

using namespace apsolve;
using namespace apsolve::cli;
namespace fs = std::filesystem;

namespace {

// A property run's outputs and summary (docs/cli.md, "Properties").
int report_property(const Model& model, const std::string& model_path, const Answer& a, const std::string& output,
                    const std::string& dot_path, const std::string& report_path, std::size_t show, bool quiet,
                    std::uint64_t memory_limit) {
  const Solution& sol = a.solution;
  const PropertyResult& r = *a.property;
  if (!output.empty()) write_solution(sol, model, output, memory_limit);
  if (!dot_path.empty()) write_policy_dot(model, sol.policy, dot_path, memory_limit, quiet);
  if (!report_path.empty()) write_solution_report(model, sol, model_path, report_path);
  if (!quiet) {
    print_model_summary(model, model_path);
    fmt::print("property    {}\n", r.property.text);
    if (sol.extra.contains("route"))
      fmt::print("method      {} (baseline): the reached product over (phase, state, previous action)\n",
                 sol.extra["route"].get<std::string>());
    print_property_status(r);
    print_values(model, sol.values, show);
    if (r.property.bounded())
      fmt::print("policy      one decision rule per step, {} step(s)\n", r.steps.steps());
    if (!output.empty()) fmt::print("wrote       {}\n", output);
    if (!report_path.empty()) fmt::print("report      {}\n", report_path);
  }
  return a.outcome.converged() ? 0 : 1;
}

// --export-chain: the chain of the returned policy, for PRISM or Storm to check without apsolve.
void export_chain(const Model& model, const Answer& answer, const std::string& path, std::uint64_t memory_limit,
                  bool quiet) {
  if (answer.property && !answer.property->steps.actions.empty())
    throw UsageError("--export-chain: a step-bounded property's policy depends on the step, which the chain's nodes "
                     "do not carry yet");
  const PeriodicPolicy& policy = answer.property ? answer.property->policy : answer.solution.policy;
  const Model chain = induced_chain(model, policy, memory_limit);
  write_explicit_model(chain, path, explicit_dialect_for(path, false), true, output_options(), "phase,state,held");
  if (!quiet)
    fmt::print("chain       {}: {} nodes (phase, state, held), {} transitions\n", path, chain.num_states(),
               chain.transitions.nnz());
}

int run_solve(int argc, char** argv) {
  CLI::App app{"Solve an FA-MDP with multiple action persistences for the optimal L-periodic "
               "policy (AP-PI, Algorithm 1; or AP-VI, Eq. 11).\n"
               "Subcommands: apsolve evaluate MODEL SOLUTION, apsolve simulate MODEL SOLUTION, "
               "apsolve convert IN OUT, apsolve report SOLUTION MODEL -o FILE.html.",
               "apsolve"};
  std::string model_path, output, method = "ap-pi";
  CommonOptions common;
  bool quiet = false, reachable = false, compare = false;
  std::size_t show = 10;
  std::uint64_t budget = 0;
  app.add_option("model", model_path, "fa-mdp/1 model (.json, .cbor, .msgpack, .fab) or explicit PRISM/Storm .tra")->required();
  app.add_option("--method", method, "ap-pi, ap-vi, or a baseline of Sec. 3: exhaustive, "
                 "augmented, augmented-history, naive, stationary")->check(CLI::IsMember(method_names()));
  std::string property;
  app.add_option("--property", property, "check a property over the c-persistent policies instead of the "
                 "discounted objective, in PRISM/Storm syntax, e.g. 'Pmax=? [ F \"goal\" ]' (docs/cli.md)");
  app.add_flag("--compare", compare, "run AP-PI and every baseline that fits the budget; print one table");
  app.add_option_function<std::string>("--budget", [&](const std::string& b) { budget = parse_bytes(b, "--budget"); },
                                       "memory a baseline's built problem may take (e.g. 512M, 4G; "
                 "default: the memory limit)");
  app.add_option("-o,--output", output, "write ap-solution/1 to FILE ('-' for stdout)");
  app.add_flag("-q,--quiet", quiet, "print nothing but errors");
  bool force = false;
  app.add_flag("--force", force, "allow an output to overwrite the model file");
  add_count(app, "--show", show, "how many state values to print (default 10)");
  app.add_flag("--reachable", reachable, "report the states the policy reaches from the initial distribution (Boost.Graph BFS)");
  std::string dot_path, report_path;
  app.add_option("--report", report_path, "write a self-contained HTML report of the solve (or of --compare) to FILE.html "
                 "('-': stdout; docs/cli.md)");
  app.add_option("--dot", dot_path, "write the policy's reached chain as Graphviz DOT (and FILE.png when `dot` is installed; '-': DOT on stdout, no PNG)");
  std::string chain_path;
  app.add_option("--export-chain", chain_path, "write the Markov chain the returned policy induces on (phase, state, "
                 "held values) for PRISM (FILE.tra and beside it .lab, .srew, .sta) or Storm (FILE.drn)");
  ModelInputOptions input;
  add_model_input_options(app, input);
  add_common_options(app, common);
  app.set_version_flag("--version", std::string(kVersion));
  CLI11_PARSE_OR_USAGE(app, argc, argv);
  std::vector<std::pair<std::string, std::string>> outputs;
  if (app.count("--output")) outputs.emplace_back("--output", output);
  if (app.count("--dot")) {
    outputs.emplace_back("--dot", dot_path);
    if (dot_path != "-") outputs.emplace_back("--dot's PNG", dot_path + ".png");
  }
  if (app.count("--report")) outputs.emplace_back("--report", report_path);
  if (!chain_path.empty()) {
    if (!is_explicit_transitions(chain_path) || fs::path(chain_path).extension() == ".gz")
      throw UsageError("--export-chain writes FILE.tra (PRISM's files) or FILE.drn");
    if (compare || is_baseline(method)) throw UsageError("--export-chain exports the policy of an AP-PI or AP-VI solve or a property");
    if (fs::path(chain_path).extension() == ".drn") outputs.emplace_back("--export-chain", chain_path);
    else
      for (const char* ext : {".tra", ".lab", ".srew", ".sta"})
        outputs.emplace_back("--export-chain", fs::path(chain_path).replace_extension(ext).string());
  }
  check_paths(model_input_files(model_path, input), outputs, force);

  Request request = make_request(common);
  if (compare) request.method = "ap-pi";  // --compare runs AP-PI and every baseline
  else request.method = method;
  if (app.count("--property")) request.property = property;  // --compare: the AP and the product route
  if (budget) {
    if (compare || is_baseline(method)) request.budget = budget;
    else throw UsageError(fmt::format("--budget bounds what a baseline builds; --method {} builds nothing "
                                      "(--memory-limit bounds it)", method));
  }
  try {
    Request admitted = request;  // --compare: the budget is the baselines' (compare() hands it on)
    if (compare) admitted.budget.reset();
    admit_request(admitted);  // before the model is loaded
  } catch (const RequestError& e) {
    throw UsageError(e.what());
  }
  const std::uint64_t memory_limit = request.limits.memory_limit;
  const Model model = load_input_model(model_path, common, input);
  const bool stdout_taken = output == "-" || dot_path == "-" || report_path == "-";
  if (compare || (is_baseline(method) && !request.property)) {
    BaselineRun run{model_path, output, quiet || stdout_taken, dot_path, report_path, show, common.progress};
    return compare ? run_compare(model, request, run) : run_baseline(model, request, run);
  }
  ProgressLine progress(common.progress || isatty(STDERR_FILENO));
  request.limits.progress = [&](const Progress& p) { progress.update(p); };
  const Answer answer = solve(model, request, source_name(model_path));
  progress.finish();
  if (answer.outcome.status == Status::interrupted) return interrupted_exit();

  const Solution& sol = answer.solution;
  if (!chain_path.empty()) export_chain(model, answer, chain_path, memory_limit, quiet || stdout_taken);
  if (answer.property) return report_property(model, model_path, answer, output, dot_path, report_path, show,
                                              quiet || stdout_taken, memory_limit);
  if (!output.empty()) write_solution(sol, model, output, memory_limit);
  if (!dot_path.empty()) write_policy_dot(model, sol.policy, dot_path, memory_limit, quiet || stdout_taken);
  if (!report_path.empty()) write_solution_report(model, sol, model_path, report_path);
  if (!quiet && !stdout_taken) {
    print_model_summary(model, model_path);
    fmt::print("method      {}{}, {} thread(s)\n", sol.method, evaluation_label(answer, request),
               request.limits.threads ? request.limits.threads : default_threads());
    print_solve_status(answer);
    print_values(model, sol.values, show);
    if (reachable) {
      const Reachability r = reachable_states(model, sol.policy, memory_limit);
      std::string names;
      for (std::uint32_t s = 0, n = 0; s < model.num_states() && n < show; ++s)
        if (r.state_reached[s]) names += (n++ ? " " : "") + model.states[s];
      fmt::print("reachable   {} of {} states ({}{}); {} of {} (phase, state, fixed part) nodes\n",
                 r.states_reached(), model.num_states(), names,
                 r.states_reached() > show ? " ..." : "", r.nodes_reached, r.nodes);
    }
    if (!output.empty()) fmt::print("wrote       {}\n", output);
    if (!report_path.empty()) fmt::print("report      {}\n", report_path);
  }
  return answer.outcome.converged() ? 0 : 1;
}

// evaluate and simulate: the stored policy's exact value under the common options (the front
// door's evaluate, which admits the model as a solve does).
Answer evaluate_stored(const Model& model, const Solution& stored, const CommonOptions& common,
                       const std::string& model_path) {
  return evaluate(model, stored.policy, make_request(common), stored.method, source_name(model_path));
}

int run_evaluate(int argc, char** argv) {
  CLI::App app{"Evaluate a stored L-periodic policy exactly (its value V^pi at phase 0).",
               "apsolve evaluate"};
  std::string model_path, solution_path, output;
  CommonOptions common;
  std::size_t show = 10;
  bool quiet = false, force = false;
  app.add_option("model", model_path, "fa-mdp/1 model")->required();
  app.add_option("solution", solution_path, "ap-solution/1 file holding the policy")->required();
  app.add_option("-o,--output", output, "write the evaluated ap-solution/1 to FILE ('-' for stdout)");
  app.add_flag("-q,--quiet", quiet, "print nothing but errors");
  app.add_flag("--force", force, "allow --output to overwrite the model or the solution file");
  add_count(app, "--show", show, "how many state values to print (default 10)");
  add_common_options(app, common, /*with_seed=*/false, /*solving=*/false);
  CLI11_PARSE_OR_USAGE(app, argc, argv);
  if (app.count("--output")) check_paths({model_path, solution_path}, {{"--output", output}}, force);

  const std::uint64_t memory_limit = common.request.limits.memory_limit;
  const Model model = load_input_model(model_path, common);
  const Solution stored = load_solution(solution_path, model, {memory_limit, stop_flag()});
  Answer ev = evaluate_stored(model, stored, common, model_path);
  const Outcome& o = ev.outcome;
  if (o.status == Status::interrupted) return interrupted_exit();
  Solution& sol = ev.solution;
  sol.extra["evaluated_from"] = solution_path;
  if (!output.empty()) write_solution(sol, model, output, memory_limit);
  if (!quiet && output != "-") {
    print_model_summary(model, model_path);
    fmt::print("policy      {} from {} (stored objective {:.10g})\n", stored.method, solution_path,
               stored.objective);
    fmt::print("status      {} after {} sweep(s), {:.3f} s\n", to_string(o.status), o.sweeps, o.seconds);
    fmt::print("objective   {:.10g}   certified bound max_s |V(s) - V^pi(s)| <= {:.3g}\n",
               sol.objective, o.error_bound);
    print_values(model, sol.values, show);
  }
  return o.converged() ? 0 : 1;
}

// simulate on a property's solution: the stored policy (one rule per step where bounded) run
// on the property, against the exact value the front door checks again with its enclosure.
int simulate_property_solution(const Model& model, const std::string& model_path, const Solution& stored,
                               const std::string& solution_path, const CommonOptions& common,
                               const SimulationOptions& sim, bool quiet) {
  if (!stored.extra.contains("property") || !stored.extra["property"].is_string())
    throw InputError(solution_path, "/property", "a solution of method \"property\" needs the property's text");
  const std::string text = stored.extra["property"].get<std::string>();
  Property prop;
  try {
    prop = parse_property(text);
  } catch (const PropertyError& e) {
    throw InputError(solution_path, "/property", e.what());
  }
  StepPolicy steps;
  if (prop.bounded()) {
    if (!stored.step_policy)
      throw InputError(solution_path, "/step_policy", "a step-bounded property's solution needs its step_policy");
    steps = *stored.step_policy;  // checked against the model as it was read
    if (steps.steps() != *prop.step_bound)
      throw InputError(solution_path, "/step_policy/steps",
                       fmt::format("{} has {} steps but {} decision rules", text, *prop.step_bound, steps.steps()));
  }
  Request request = make_request(common);
  request.method = "ap-pi";
  request.property = text;
  const Answer exact = solve(model, request, source_name(model_path));
  if (exact.outcome.status == Status::interrupted) return interrupted_exit();
  const PropertyResult& x = *exact.property;
  const SimulationResult r = simulate_property(model, prop, stored.policy, steps, sim);
  if (r.interrupted) return interrupted_exit();
  const SimulationVerdict verdict = property_simulation_verdict(r, x.lower, x.upper);
  if (!quiet) {
    auto number = [](double v) { return std::isinf(v) ? std::string(v > 0 ? "inf" : "-inf") : fmt::format("{:.6f}", v); };
    fmt::print("property    {}\n", text);
    fmt::print("episodes    {} x {} steps{}, seed {}\n", r.episodes, r.horizon,
               prop.bounded() ? " (the step bound)" : "", sim.seed);
    fmt::print("simulated   {:.6f} +- {:.6f} (95% CI [{:.6f}, {:.6f}]; horizon bias in [{}, {}], {} episode(s) "
               "undecided)\n", r.mean, 1.96 * r.std_error, r.ci_low, r.ci_high, number(r.bias_low),
               number(r.bias_high), static_cast<std::uint64_t>(std::llround(r.undecided * double(r.episodes))));
    fmt::print("exact       {} (certified enclosure [{}, {}])\n", number(x.result), number(x.lower), number(x.upper));
    if (std::isinf(x.lower))
      fmt::print("agreement   {}\n", verdict == SimulationVerdict::agrees
                                          ? "infinite, and some episodes never reach the goal"
                                          : "inconclusive: every episode reached the goal; a longer --horizon or more "
                                            "--episodes may show the ones that do not");
    else if (verdict == SimulationVerdict::agrees)
      fmt::print("agreement   exact value inside the 95% interval\n");
    else if (std::isinf(r.bias_low))
      fmt::print("agreement   inconclusive: the exact value is outside the 95% interval, and the average of {} "
                 "steps may differ from the long-run average by more; a longer --horizon shrinks it\n", r.horizon);
    else
      fmt::print("agreement   {}: the exact value is {} [{}, {}] (the 95% interval plus the horizon's bias and "
                 "the enclosure){}\n",
                 verdict == SimulationVerdict::disagrees ? "disagrees" : "inconclusive",
                 verdict == SimulationVerdict::disagrees ? "outside" : "inside", number(r.ci_low + r.bias_low),
                 number(r.ci_high + r.bias_high),
                 verdict == SimulationVerdict::disagrees ? "" : " only because of the bias; a longer --horizon shrinks it");
  }
  return exact.outcome.converged() ? 0 : 1;
}

int run_simulate(int argc, char** argv) {
  CLI::App app{"Execute a stored policy as App. D describes and compare the mean discounted "
               "return with the exact objective.", "apsolve simulate"};
  std::string model_path, solution_path;
  CommonOptions common;
  SimulationOptions sim;
  bool quiet = false;
  app.add_option("model", model_path, "fa-mdp/1 model")->required();
  app.add_option("solution", solution_path, "ap-solution/1 file holding the policy")->required();
  add_count(app, "--episodes", sim.episodes, "number of episodes (default 1000)", 1);
  add_count(app, "--horizon", sim.horizon,
            fmt::format("steps per episode (default 1000; episodes x horizon at most {})", kMaxSimulationSteps), 1);
  add_count(app, "--seed", sim.seed, "random seed (default 1)");
  app.add_flag("-q,--quiet", quiet, "print nothing but errors (the exit status still tells)");
  add_common_options(app, common, /*with_seed=*/false, /*solving=*/false);
  CLI11_PARSE_OR_USAGE(app, argc, argv);
  if (sim.horizon > kMaxSimulationSteps / sim.episodes)
    throw UsageError(fmt::format("--episodes {} x --horizon {} is more than the {} steps a simulation may take",
                                 sim.episodes, sim.horizon, kMaxSimulationSteps));
  sim.stop = stop_flag();

  const Model model = load_input_model(model_path, common);
  const Solution stored = load_solution(solution_path, model, {common.request.limits.memory_limit, stop_flag()});
  if (stored.method == "property") return simulate_property_solution(model, model_path, stored, solution_path, common, sim, quiet);
  const Answer ev = evaluate_stored(model, stored, common, model_path);
  if (ev.outcome.status == Status::interrupted) return interrupted_exit();
  const SimulationResult r = simulate(model, stored.policy, sim);
  if (r.interrupted) return interrupted_exit();
  const double bound = ev.outcome.error_bound;
  const SimulationVerdict verdict = simulation_verdict(r, ev.solution.objective, bound);
  if (!quiet) {
    fmt::print("episodes    {} x {} steps, seed {}\n", r.episodes, r.horizon, sim.seed);
    fmt::print("simulated   {:.6f} +- {:.6f} (95% CI [{:.6f}, {:.6f}]; horizon bias <= {:.2g})\n",
               r.mean, 1.96 * r.std_error, r.ci_low, r.ci_high, r.truncation_bound);
    fmt::print("exact       {:.6f} (certified bound {:.2g})\n", ev.solution.objective, bound);
    // The horizon's bias is the discounted tail, in [bias_low, bias_high]: the exact objective
    // is compared with the interval shifted by it, never with the truncated mean alone.
    if (verdict == SimulationVerdict::agrees)
      fmt::print("agreement   exact objective inside the 95% interval\n");
    else
      fmt::print("agreement   {}: the exact objective is {} [{:.6f}, {:.6f}] (the 95% interval plus the "
                 "horizon's bias [{:.3g}, {:.3g}] and the certified bound){}\n",
                 verdict == SimulationVerdict::disagrees ? "disagrees" : "inconclusive",
                 verdict == SimulationVerdict::disagrees ? "outside" : "inside", r.ci_low + r.bias_low - bound,
                 r.ci_high + r.bias_high + bound, r.bias_low, r.bias_high,
                 verdict == SimulationVerdict::disagrees ? "" : " only because of the bias; a longer --horizon shrinks it");
  }
  return ev.outcome.converged() ? 0 : 1;
}

int run_convert(int argc, char** argv) {
  CLI::App app{"Convert a model between encodings (by the files' endings: .json, .cbor, .msgpack, .fab; "
               ".tra or .drn: PRISM's or Storm's explicit files, read in the dialect their content shows and "
               "written in PRISM's, Storm's (--dialect storm) or DRN); the model is checked on the way and "
               "written atomically.",
               "apsolve convert"};
  std::string in, out, dialect = "prism";
  std::uint64_t memory_limit = 0;
  bool force = false;
  app.add_option("input", in, "the model")->required();
  app.add_option("output", out, "the converted model")->required();
  app.add_flag("--force", force, "allow the output to name the input file");
  app.add_option("--dialect", dialect, "an output ending in .tra: PRISM's explicit files or Storm's")
      ->check(CLI::IsMember({"prism", "storm"}));
  app.add_option_function<std::string>(
      "--memory-limit", [&](const std::string& s) { memory_limit = parse_bytes(s); },
      "refuse models that would need more (default: 3/4 of RAM), e.g. 8G");
  ModelInputOptions input;
  add_model_input_options(app, input);
  CLI11_PARSE_OR_USAGE(app, argc, argv);
  const bool to_explicit = is_explicit_transitions(out);
  if (to_explicit && fs::path(out).extension() == ".gz")
    throw UsageError("apsolve convert writes explicit models uncompressed (a name ending in .tra or .drn)");
  std::vector<std::pair<std::string, std::string>> outputs{{"output", out}};
  if (!to_explicit) check_paths(model_input_files(in, input), outputs, force);
  const Model model = load_input_model(in, memory_limit, input);  // read completely before the output is opened
  if (to_explicit) {  // the companions written depend on the model (rewards or none)
    const ExplicitDialect d = explicit_dialect_for(out, dialect == "storm");
    outputs.clear();
    for (const fs::path& f : explicit_output_files(model, out, d)) outputs.emplace_back("output", f.string());
    check_paths(model_input_files(in, input), outputs, force);
    write_explicit_model(model, out, d, false, output_options());
  } else {
    write_model(model, out, output_options());
  }
  if (out != "-")
    fmt::print("converted   {} -> {}: {} states, {} (s,a) pairs, {} transition entries\n", in, out,
               model.num_states(), model.transitions.num_rows(), model.transitions.nnz());
  for (std::size_t k = 1; k < outputs.size(); ++k) fmt::print("            and {}\n", outputs[k].second);
  return kExitSolved;
}

}  // namespace

int main(int argc, char** argv) {
  install_signal_handlers();
  return guarded_main([&] {
    const std::string sub = argc > 1 ? argv[1] : "";
    if (sub == "evaluate") return run_evaluate(argc - 1, argv + 1);
    if (sub == "simulate") return run_simulate(argc - 1, argv + 1);
    if (sub == "convert") return run_convert(argc - 1, argv + 1);
    if (sub == "report") return run_report(argc - 1, argv + 1);
    return run_solve(argc, argv);
  });
}

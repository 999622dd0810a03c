// apsolve: solve an fa-mdp/1 model with AP-PI or AP-VI, evaluate or simulate a stored policy.
// Exit status: 0 solved, 1 not converged, 2 bad input or usage, 3 I/O failure,
// 129/130/143 interrupted (docs/cli.md).
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <string>

#include <fmt/format.h>

#include "apsolve/analysis.hpp"
#include "apsolve/errors.hpp"
#include "apsolve/format.hpp"
#include "apsolve/limits.hpp"
#include "apsolve/simulation.hpp"
#include "apsolve/solvers.hpp"
#include "apsolve/version.hpp"
#include "cli/compare.hpp"  // the baselines and --compare
#include "cli/common.hpp"
#include "cli/report.hpp"  // apsolve report

using namespace apsolve;
using namespace apsolve::cli;

namespace {

int run_solve(int argc, char** argv) {
  CLI::App app{"Solve an FA-MDP with multiple action persistences for the optimal L-periodic "
               "policy (AP-PI, Algorithm 1; or AP-VI, Eq. 11).\n"
               "Subcommands: apsolve evaluate MODEL SOLUTION, apsolve simulate MODEL SOLUTION, "
               "apsolve convert IN OUT.",
               "apsolve"};
  std::string model_path, output, method = "ap-pi";
  CommonOptions common;
  bool quiet = false, reachable = false, compare = false;
  std::size_t show = 10;
  std::uint64_t budget = 0;
  std::vector<std::string> methods{"ap-pi", "ap-vi"};
  for (const auto& b : baseline_names()) methods.push_back(b);
  app.add_option("model", model_path, "fa-mdp/1 model (.json, .cbor, .msgpack, .fab)")->required();
  app.add_option("--method", method, "ap-pi, ap-vi, or a baseline of Sec. 3: exhaustive, "
                 "augmented, augmented-history, naive, stationary")->check(CLI::IsMember(methods));
  app.add_flag("--compare", compare, "run AP-PI and every baseline that fits the budget; print one table");
  app.add_option_function<std::string>("--budget", [&](const std::string& b) { budget = parse_bytes(b); },
                                       "memory a baseline's built problem may take (e.g. 512M, 4G; "
                 "default: the memory limit)");
  app.add_option("-o,--output", output, "write ap-solution/1 to FILE ('-' for stdout)");
  app.add_flag("-q,--quiet", quiet, "print nothing but errors");
  bool force = false;
  app.add_flag("--force", force, "allow an output to overwrite the model file");
  add_count(app, "--show", show, "how many state values to print (default 10)");
  app.add_flag("--reachable", reachable, "report the states the policy reaches from the initial distribution (Boost.Graph BFS)");
  std::string dot_path;
  app.add_option("--dot", dot_path, "write the policy's reached chain as Graphviz DOT (and FILE.png when `dot` is installed; '-': DOT on stdout, no PNG)");
  add_common_options(app, common);
  app.set_version_flag("--version", std::string(kVersion));
  CLI11_PARSE_OR_USAGE(app, argc, argv);
  std::vector<std::pair<std::string, std::string>> outputs;
  if (app.count("--output")) outputs.emplace_back("--output", output);
  if (app.count("--dot")) {
    outputs.emplace_back("--dot", dot_path);
    if (dot_path != "-") outputs.emplace_back("--dot's PNG", dot_path + ".png");
  }
  check_paths({model_path}, outputs, force);

  SolveOptions opts = make_solve_options(common);
  if (common.seed) opts.initial_policy_seed = common.seed;
  if (method == "ap-vi" && !compare) {
    try {
      check_ap_vi_options(opts);  // before the model is loaded
    } catch (const std::invalid_argument& e) {
      throw UsageError(e.what());
    }
  }
  const std::uint64_t memory_limit = opts.limits.memory_limit;
  const Model model = load_input_model(model_path, common);
  const bool stdout_taken = output == "-" || dot_path == "-";
  if (compare || (method != "ap-pi" && method != "ap-vi")) {
    BaselineRun run{model_path, output, quiet || stdout_taken, dot_path, show,
                    budget ? budget : memory_limit};
    return compare ? run_compare(model, common, run) : run_baseline(model, method, common, run);
  }
  ProgressLine progress(common.progress || isatty(STDERR_FILENO));
  opts.limits.progress = [&](const Progress& p) { progress.update(p); };
  const SolveResult res = method == "ap-pi" ? solve_ap_pi(model, opts) : solve_ap_vi(model, opts);
  progress.finish();
  if (res.outcome.status == Status::interrupted) return interrupted_exit();

  const Solution sol = solve_solution(model, res, opts);
  if (!output.empty()) write_solution(sol, model, output, memory_limit);
  if (!dot_path.empty()) write_policy_dot(model, res.policy, dot_path, memory_limit, quiet || stdout_taken);
  if (!quiet && !stdout_taken) {
    print_model_summary(model, model_path);
    fmt::print("method      {}{}, {} thread(s)\n", res.method, evaluation_label(res, opts),
               opts.limits.threads ? opts.limits.threads : default_threads());
    print_solve_status(res);
    print_values(model, res.values, show);
    if (reachable) {
      const Reachability r = reachable_states(model, res.policy, memory_limit);
      std::string names;
      for (std::uint32_t s = 0, n = 0; s < model.num_states() && n < show; ++s)
        if (r.state_reached[s]) names += (n++ ? " " : "") + model.states[s];
      fmt::print("reachable   {} of {} states ({}{}); {} of {} (phase, state, fixed part) nodes\n",
                 r.states_reached(), model.num_states(), names,
                 r.states_reached() > show ? " ..." : "", r.nodes_reached, r.nodes);
    }
    if (!output.empty()) fmt::print("wrote       {}\n", output);
  }
  return res.outcome.converged() ? 0 : 1;
}

// evaluate and simulate: the stored policy's exact value under the common options.
EvaluationResult evaluate_stored(const Model& model, const Solution& stored, const CommonOptions& common) {
  return evaluate_policy(model, stored.policy, evaluation_options(make_solve_options(common)));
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

  const std::uint64_t memory_limit = common.solve.limits.memory_limit;
  const Model model = load_input_model(model_path, common);
  const Solution stored = load_solution(solution_path, model, {memory_limit, stop_flag()});
  const EvaluationResult ev = evaluate_stored(model, stored, common);
  const Outcome& o = ev.outcome;
  if (o.status == Status::interrupted) return interrupted_exit();
  Solution sol = make_solution(model, {.method = stored.method, .outcome = o, .bounds_optimum = false, .objective = ev.objective,
                                       .values = ev.values, .policy = stored.policy});
  sol.extra["evaluation_error_bound"] = o.error_bound;
  sol.extra["evaluated_from"] = solution_path;
  if (!output.empty()) write_solution(sol, model, output, memory_limit);
  if (!quiet && output != "-") {
    print_model_summary(model, model_path);
    fmt::print("policy      {} from {} (stored objective {:.10g})\n", stored.method, solution_path,
               stored.objective);
    fmt::print("status      {} after {} sweep(s), {:.3f} s\n", to_string(o.status), o.sweeps, o.seconds);
    fmt::print("objective   {:.10g}   certified bound max_s |V(s) - V^pi(s)| <= {:.3g}\n",
               ev.objective, o.error_bound);
    print_values(model, ev.values, show);
  }
  return o.converged() ? 0 : 1;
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
  const Solution stored = load_solution(solution_path, model, {common.solve.limits.memory_limit, stop_flag()});
  const EvaluationResult ev = evaluate_stored(model, stored, common);
  if (ev.outcome.status == Status::interrupted) return interrupted_exit();
  const SimulationResult r = simulate(model, stored.policy, sim);
  if (r.interrupted) return interrupted_exit();
  const double bound = ev.outcome.error_bound;
  const SimulationVerdict verdict = simulation_verdict(r, ev.objective, bound);
  if (!quiet) {
    fmt::print("episodes    {} x {} steps, seed {}\n", r.episodes, r.horizon, sim.seed);
    fmt::print("simulated   {:.6f} +- {:.6f} (95% CI [{:.6f}, {:.6f}]; horizon bias <= {:.2g})\n",
               r.mean, 1.96 * r.std_error, r.ci_low, r.ci_high, r.truncation_bound);
    fmt::print("exact       {:.6f} (certified bound {:.2g})\n", ev.objective, bound);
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
  CLI::App app{"Convert an fa-mdp/1 model between encodings (by the files' endings: .json, .cbor, "
               ".msgpack, .fab); the model is checked on the way and written atomically.",
               "apsolve convert"};
  std::string in, out;
  std::uint64_t memory_limit = 0;
  bool force = false;
  app.add_option("input", in, "fa-mdp/1 model")->required();
  app.add_option("output", out, "the converted model")->required();
  app.add_flag("--force", force, "allow the output to name the input file");
  app.add_option_function<std::string>(
      "--memory-limit", [&](const std::string& s) { memory_limit = parse_bytes(s); },
      "refuse models that would need more (default: 3/4 of RAM), e.g. 8G");
  CLI11_PARSE_OR_USAGE(app, argc, argv);
  check_paths({in}, {{"output", out}}, force);
  LoadOptions load;
  load.memory_limit = memory_limit;
  load.stop = stop_flag();
  const Model model = load_model(in, load);  // read completely before the output is opened
  write_model(model, out, output_options());
  if (out != "-")
    fmt::print("converted   {} -> {}: {} states, {} (s,a) pairs, {} transition entries\n", in, out,
               model.num_states(), model.transitions.num_rows(), model.transitions.nnz());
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

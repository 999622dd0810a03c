#include "cli/report.hpp"

#include <fmt/format.h>

#include "apsolve/format.hpp"
#include "apsolve/report.hpp"
#include "apsolve/simulation.hpp"
#include "cli/common.hpp"

namespace apsolve::cli {

int run_report(int argc, char** argv) {
  CLI::App app{"Write one self-contained HTML page (inline SVG, no network) showing a stored solution: "
               "the model's summary, the answer and its certified bound, the convergence history, the "
               "periodic policy per phase, the induced chain and the values.",
               "apsolve report"};
  std::string solution_path, model_path, output, compare_path;
  bool force = false, quiet = false, simulate_it = false;
  SimulationOptions sim;
  std::uint64_t memory_limit = 0;
  app.add_option("solution", solution_path, "ap-solution/1 file")->required();
  app.add_option("model", model_path, "the fa-mdp/1 model it solves")->required();
  app.add_option("-o,--output", output, "the HTML page to write ('-' for stdout)")->required();
  app.add_option("--compare", compare_path, "also show an ap-compare/1 table (apsolve MODEL --compare -o FILE)");
  app.add_flag("--simulate", simulate_it, "also simulate the policy (App. D) and show the interval against the objective");
  add_count(app, "--episodes", sim.episodes, "with --simulate: episodes (default 1000)", 1);
  add_count(app, "--horizon", sim.horizon, "with --simulate: steps per episode (default 1000)", 1);
  add_count(app, "--seed", sim.seed, "with --simulate: random seed (default 1)");
  app.add_option_function<std::string>(
      "--memory-limit", [&](const std::string& s) { memory_limit = parse_bytes(s); },
      "refuse inputs that would need more (default: 3/4 of RAM), e.g. 8G");
  app.add_flag("--force", force, "allow the output to overwrite an input");
  app.add_flag("-q,--quiet", quiet, "print nothing but errors");
  CLI11_PARSE_OR_USAGE(app, argc, argv);
  std::vector<std::string> inputs{solution_path, model_path};
  if (!compare_path.empty()) inputs.push_back(compare_path);
  check_paths(inputs, {{"--output", output}}, force);

  LoadOptions load;
  load.memory_limit = memory_limit;
  load.stop = stop_flag();
  const Model model = load_model(model_path, load);
  const Solution solution = load_solution(solution_path, model, {memory_limit, stop_flag()});
  ReportExtras extras;
  extras.model_path = model_path;
  extras.solution_path = solution_path;
  if (!compare_path.empty()) {
    extras.compare = read_document(compare_path, memory_limit, stop_flag());
    extras.compare_source = compare_path;
  }
  if (simulate_it) {
    extras.simulation = simulate(model, solution.policy, sim);
    extras.simulation_seed = sim.seed;
  }
  ReportOptions options;
  options.memory_limit = memory_limit;
  write_report(model, solution, extras, output, output_options(), options);
  if (!quiet && output != "-") fmt::print("wrote       {}\n", output);
  return kExitSolved;
}

}  // namespace apsolve::cli

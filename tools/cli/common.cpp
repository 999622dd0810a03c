#include "cli/common.hpp"

#include <omp.h>

#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <system_error>

#include <fmt/format.h>

#include "apsolve/analysis.hpp"
#include "apsolve/errors.hpp"
#include "apsolve/limits.hpp"

namespace apsolve::cli {

namespace {
std::atomic<bool> g_stop{false};
volatile std::sig_atomic_t g_signal = 0;
extern "C" void on_signal(int sig) {
  g_signal = sig;
  g_stop.store(true);
}
}  // namespace

void install_signal_handlers() {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::signal(SIGPIPE, SIG_IGN);  // a closed stdout becomes a write error, handled below
}

const std::atomic<bool>* stop_flag() { return &g_stop; }

int interrupted_exit() {
  const int sig = g_signal ? int(g_signal) : SIGINT;
  fmt::print(stderr, "interrupted by {}: stopped cleanly, nothing written\n",
             sig == SIGTERM ? "SIGTERM" : "SIGINT");
  return 128 + sig;
}

unsigned default_threads() { return static_cast<unsigned>(std::max(1, omp_get_max_threads())); }

std::uint64_t parse_bytes(const std::string& text) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    throw CLI::ValidationError("--memory-limit", "expected a size such as 512M or 8G");
  }
  std::string unit = text.substr(used);
  if (!unit.empty() && (unit.back() == 'B' || unit.back() == 'b')) unit.pop_back();
  if (unit.size() == 2 && (unit[1] == 'i' || unit[1] == 'I')) unit.pop_back();
  double mult = 1;
  if (unit == "K" || unit == "k") mult = 1024.0;
  else if (unit == "M" || unit == "m") mult = 1024.0 * 1024;
  else if (unit == "G" || unit == "g") mult = 1024.0 * 1024 * 1024;
  else if (unit == "T" || unit == "t") mult = 1024.0 * 1024 * 1024 * 1024;
  else if (!unit.empty()) throw CLI::ValidationError("--memory-limit", "unknown unit '" + unit + "'");
  if (!(v > 0) || !std::isfinite(v * mult) || v * mult > 1.8e19)
    throw CLI::ValidationError("--memory-limit", "must be a positive size");
  return static_cast<std::uint64_t>(v * mult);
}

void add_common_options(CLI::App& app, CommonOptions& o, bool with_seed) {
  app.add_option("--evaluation", o.evaluation, "AP-PI policy evaluation: auto (default: sweeps or krylov, from gamma^L and the rows), sweeps, direct (UMFPACK), krylov (BiCGSTAB)")
      ->check(CLI::IsMember({"auto", "sweeps", "direct", "krylov"}));
  app.add_option("--tolerance", o.tolerance, "target certified bound on max_s |V(s) - V*(s)| (default 1e-8)")
      ->check(CLI::PositiveNumber);
  app.add_option_function<std::uint64_t>("--max-iterations", [&o](std::uint64_t n) { o.max_iterations = n; },
                                         "cap on AP-PI improvements / AP-VI cycles (default: what the tolerance needs at contraction gamma^L)");
  app.add_option_function<std::uint64_t>("--max-sweeps", [&o](std::uint64_t n) { o.max_sweeps = n; },
                                         "cap on evaluation sweeps over the whole solve (default: derived like --max-iterations)");
  app.add_option("--threads", o.threads, "threads for the backups (default: all cores)");
  app.add_option_function<std::string>("--memory-limit", [&o](const std::string& s) { o.memory_limit = parse_bytes(s); },
                                       "refuse work needing more memory (default: 3/4 of RAM), e.g. 8G");
  app.add_flag("--progress", o.progress, "progress line on stderr even when it is not a terminal");
  if (with_seed)
    app.add_option_function<std::uint64_t>("--seed", [&o](std::uint64_t s) { o.seed = s; },
                                           "random initial policy with this seed (Algorithm 1)");
}

SolveOptions make_solve_options(const CommonOptions& o) {
  SolveOptions s;
  s.evaluation = *parse_evaluation(o.evaluation);
  s.tolerance = o.tolerance;
  s.max_iterations = o.max_iterations;
  s.max_sweeps = o.max_sweeps;
  s.threads = o.threads;
  s.memory_limit = o.memory_limit;
  s.stop = stop_flag();
  return s;
}

int parse(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
    return -1;
  } catch (const CLI::CallForHelp&) {
    fmt::print("{}", app.help());
    return 0;
  } catch (const CLI::CallForVersion& e) {
    fmt::print("{}\n", e.what());
    return 0;
  } catch (const CLI::ParseError& e) {
    fmt::print(stderr, "{}: error: {}\nRun '{} --help' for usage.\n", app.get_name(), e.what(), app.get_name());
    return kExitBadInput;
  }
}

int guarded_main(const std::function<int()>& body) {
  try {
    const int rc = body();
    if (std::fflush(stdout) != 0 && errno == EPIPE) return rc;  // reader went away: fine
    return rc;
  } catch (const InputError& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return kExitBadInput;
  } catch (const ResourceError& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return kExitBadInput;
  } catch (const std::system_error& e) {
    if (e.code().value() == EPIPE) return kExitSolved;
    fmt::print(stderr, "error: {}\n", e.what());
    return kExitFailure;
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return kExitFailure;
  }
}

void ProgressLine::update(const Progress& p) {
  if (!enabled_ || p.seconds < 1.0) return;
  fmt::print(stderr, "\r{}: iteration {} sweeps {} residual {:.3g} bound {:.3g} changed {} [{:.1f} s]\033[K",
             p.method, p.iteration, p.sweeps, p.residual, p.bound, p.changed, p.seconds);
  std::fflush(stderr);
  shown_ = true;
}

void ProgressLine::finish() {
  if (shown_) fmt::print(stderr, "\n");
  shown_ = false;
}

Solution make_solution(const Model& model, const std::string& method, bool converged,
                       double objective, const std::vector<double>& values,
                       std::optional<double> error_bound, const PeriodicPolicy& policy,
                       double seconds, std::uint64_t iterations) {
  Solution s;
  s.model = model.name;
  s.method = method;
  s.discount = model.discount;
  s.persistence = model.schedule.persistence();
  s.period = model.period();
  s.converged = converged;
  s.objective = objective;
  s.states = model.states;
  s.values = values;
  s.error_bound = error_bound;
  s.policy = policy;
  s.seconds = seconds;
  s.iterations = iterations;
  return s;
}

nlohmann::json history_json(const std::vector<IterationRecord>& history) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& h : history)
    out.push_back({{"iteration", h.iteration}, {"sweeps", h.sweeps}, {"changed", h.changed},
                   {"residual", h.residual},
                   {"bound", std::isfinite(h.bound) ? nlohmann::json(h.bound) : nlohmann::json()},
                   {"seconds", h.seconds}});
  return out;
}

void print_model_summary(const Model& model, const std::string& path) {
  fmt::print("model       {} ({})\n", model.name, path);
  std::string factors;
  for (const Factor& f : model.factors)
    factors += fmt::format("{}{}: {} values, c={}", factors.empty() ? "" : "; ", f.name,
                           f.values.size(), f.persistence);
  fmt::print("sizes       {} states, {} joint actions, {} (s,a) pairs, {} transition entries\n",
             model.num_states(), model.num_actions(),
             std::uint64_t{model.num_states()} * model.num_actions(), model.transitions.nnz());
  fmt::print("factors     {}\n", factors);
  fmt::print("period      L = {}, discount {}\n", model.period(), model.discount);
}

void write_policy_dot(const Model& model, const PeriodicPolicy& policy, const std::string& path,
                      std::uint64_t memory_limit, bool quiet) {
  const Reachability reach = reachable_states(model, policy, memory_limit);
  write_file_atomic(path, policy_graph_dot(model, policy, reach));
  const bool png = render_png(path, path + ".png");
  if (!quiet)
    fmt::print("graph       {} ({} of {} states reached){}\n", path, reach.states_reached(),
               model.num_states(), png ? fmt::format(", {}.png", path) : " (no PNG: Graphviz `dot` not found)");
}

void print_values(const Model& model, const std::vector<double>& values, std::size_t show) {
  const std::size_t n = std::min(show, values.size());
  std::string line;
  for (std::size_t s = 0; s < n; ++s) line += fmt::format("{}{}={:.6g}", s ? "  " : "", model.states[s], values[s]);
  if (n < values.size()) line += fmt::format("  ... ({} more)", values.size() - n);
  if (n) fmt::print("values      {}\n", line);
}

}  // namespace apsolve::cli

#include "cli/common.hpp"

#include <omp.h>

#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <system_error>

#include <signal.h>
#include <sys/stat.h>

#include <fmt/format.h>

#include "apsolve/analysis.hpp"
#include "apsolve/errors.hpp"
#include "apsolve/explicit.hpp"
#include "apsolve/limits.hpp"
#include "apsolve/report.hpp"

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
  // No SA_RESTART: a blocked open or read of a FIFO or stdin returns EINTR and sees the flag.
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) ::sigaction(sig, &sa, nullptr);
  std::signal(SIGPIPE, SIG_IGN);  // a closed stdout becomes a write error, handled below
}

OutputOptions output_options() { return OutputOptions{stop_flag()}; }

void check_paths(const std::vector<std::string>& inputs,
                 const std::vector<std::pair<std::string, std::string>>& outputs, bool force) {
  for (const auto& [option, path] : outputs)
    if (path.empty()) throw UsageError(option + ": the file name is empty");
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    const std::string id = output_identity(outputs[i].second);
    for (std::size_t j = 0; j < i; ++j)
      if (outputs[j].second == outputs[i].second || (!id.empty() && output_identity(outputs[j].second) == id))
        throw UsageError(fmt::format("{} {} and {} {} name the same file", outputs[j].first,
                                     outputs[j].second, outputs[i].first, outputs[i].second));
    if (force) continue;
    for (const std::string& in : inputs) {
      struct stat st {};
      if (in == "-" || ::stat(in.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) continue;
      if (output_identity(in) == id)
        throw UsageError(fmt::format("{} {} would overwrite the input {} (--force allows it)",
                                     outputs[i].first, outputs[i].second, in));
    }
  }
}

const std::atomic<bool>* stop_flag() { return &g_stop; }

int received_signal() { return int(g_signal); }

int interrupted_exit() { return interrupted_exit(g_signal ? int(g_signal) : SIGINT); }

int interrupted_exit(int sig) {
  fmt::print(stderr, "interrupted by {}: stopped cleanly, nothing written\n",
             sig == SIGTERM ? "SIGTERM" : sig == SIGHUP ? "SIGHUP" : "SIGINT");
  return 128 + sig;
}

unsigned default_threads() { return static_cast<unsigned>(std::max(1, omp_get_max_threads())); }

// strtod without its ERANGE on underflow: a subnormal is a number (1e-320 is positive and
// finite); overflow gives inf, which the callers refuse as too large.
namespace {
double parse_double(const std::string& text, std::size_t* used) {
  const char* begin = text.c_str();
  char* end = nullptr;
  const double v = std::strtod(begin, &end);
  *used = static_cast<std::size_t>(end - begin);
  return v;
}
}  // namespace

std::uint64_t parse_bytes(const std::string& text, const std::string& option) {
  std::size_t used = 0;
  const double v = parse_double(text, &used);
  // strtod also reads "nan", "inf" and hex floats: a size is digits, a point and an exponent.
  if (used == 0 || text.find_first_not_of("0123456789.eE+-") < used)
    throw CLI::ValidationError(option, fmt::format("expected a size such as 512M or 8G, got '{}'", text));
  std::string unit = text.substr(used);
  if (!unit.empty() && (unit.back() == 'B' || unit.back() == 'b')) unit.pop_back();
  if (unit.size() == 2 && (unit[1] == 'i' || unit[1] == 'I')) unit.pop_back();
  double mult = 1;
  if (unit == "K" || unit == "k") mult = 1024.0;
  else if (unit == "M" || unit == "m") mult = 1024.0 * 1024;
  else if (unit == "G" || unit == "g") mult = 1024.0 * 1024 * 1024;
  else if (unit == "T" || unit == "t") mult = 1024.0 * 1024 * 1024 * 1024;
  else if (!unit.empty()) throw CLI::ValidationError(option, "unknown unit '" + unit + "'");
  const double bytes = v * mult;
  if (!(bytes >= 1))
    throw CLI::ValidationError(option, fmt::format("must be a positive size (at least 1 byte), got '{}'", text));
  if (!(bytes < 18446744073709551616.0))  // 2^64, the last double below it fits
    throw CLI::ValidationError(option, fmt::format("'{}' is too large: at most 16 EiB (2^64 - 1 bytes)", text));
  return static_cast<std::uint64_t>(bytes);
}

std::uint64_t parse_count(const std::string& option, const std::string& text, std::uint64_t min,
                          std::uint64_t max) {
  const bool digits = !text.empty() && text.size() <= 20 &&
                      text.find_first_not_of("0123456789") == std::string::npos;
  errno = 0;
  const unsigned long long v = digits ? std::strtoull(text.c_str(), nullptr, 10) : 0;
  if (!digits || errno == ERANGE)
    throw CLI::ValidationError(option, fmt::format("expected a whole number from {} to {}, got '{}'", min, max, text));
  if (v < min || v > max)
    throw CLI::ValidationError(option, fmt::format("must be from {} to {}, got {}", min, max, v));
  return v;
}

double parse_positive(const std::string& option, const std::string& text) {
  std::size_t used = 0;
  const double v = text.empty() ? NAN : parse_double(text, &used);
  if (used != text.size() || !std::isfinite(v) || !(v > 0))
    throw CLI::ValidationError(option, fmt::format("expected a positive finite number, got '{}'", text));
  return v;
}

void add_common_options(CLI::App& app, CommonOptions& o, bool with_seed, bool solving) {
  Request& r = o.request;
  Limits& limits = r.limits;
  app.add_option_function<std::string>(
         "--evaluation", [&r](const std::string& e) { r.evaluation = *parse_evaluation(e); },
         fmt::format("AP-PI policy evaluation: auto (sweeps or krylov, from gamma^L and the rows), sweeps, "
                     "direct (UMFPACK), krylov (BiCGSTAB) (default {})", to_string(r.evaluation)))
      ->check(CLI::IsMember({"auto", "sweeps", "direct", "krylov"}));
  app.add_option_function<std::string>(
      "--tolerance", [&limits](const std::string& t) { limits.tolerance = parse_positive("--tolerance", t); },
      fmt::format("target certified bound on max_s |V(s) - {}(s)|{} (default {:g})", solving ? "V*" : "V^pi",
                  solving ? "" : " of the evaluation", limits.tolerance));
  if (solving)
    add_count(app, "--max-iterations", limits.max_iterations,
              "cap on AP-PI improvements / AP-VI cycles (default: what the tolerance needs at contraction gamma^L)", 1);
  add_count(app, "--max-sweeps", limits.max_sweeps,
            "cap on evaluation sweeps over the whole solve (default: derived like --max-iterations)", 1);
  add_count(app, "--threads", limits.threads,
            fmt::format("threads for the backups, 1 to {} (default: all cores)", kMaxThreads), 1, kMaxThreads);
  app.add_option_function<std::string>("--memory-limit", [&limits](const std::string& s) { limits.memory_limit = parse_bytes(s); },
                                       fmt::format("refuse work needing more memory (default: 3/4 of RAM, here {}), e.g. 8G",
                                                   format_bytes(default_memory_limit())));
  if (solving)
    app.add_flag_callback("--relative", [&limits] { limits.tolerance_kind = ToleranceKind::relative; },
                          "--property: --tolerance is relative, per state width <= tolerance * |value| (Storm's --relative)");
  if (solving)
    app.add_flag_callback("--elimination", [&r] { r.elimination = true; },
                          "AP-PI: action elimination (improvements skip the rows of candidates proved never optimal; same policy up to ties, same bound)");
  app.add_flag("--progress", o.progress, "progress line on stderr even when it is not a terminal");
  if (with_seed)
    app.add_option_function<std::string>(
        "--seed", [&r](const std::string& s) { r.seed = parse_count("--seed", s); },
        "random initial policy with this seed (Algorithm 1); the stationary baseline's search");
}

Request make_request(const CommonOptions& o) {
  Request r = o.request;
  r.limits.stop = stop_flag();
  return r;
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

namespace {
// Everything printed reaches stdout, or the run fails: a full disk loses no output silently.
int flush_stdout(int rc) {
  errno = 0;
  if (std::fflush(stdout) == 0 && !std::ferror(stdout)) return rc;
  if (errno == EPIPE) return rc;  // the reader went away: the documented quiet exit
  if (stop_flag()->load()) return interrupted_exit();
  fmt::print(stderr, "error: cannot write to standard output: {}\n",
             errno ? std::strerror(errno) : "write error");
  return kExitFailure;
}
}  // namespace

int guarded_main(const std::function<int()>& body) {
  int rc = kExitFailure;
  try {
    rc = body();
  } catch (const std::exception& e) {
    // A signal may surface as any failure of the call it interrupted.
    if (stop_flag()->load() || dynamic_cast<const Interrupted*>(&e)) return interrupted_exit();
    if (const auto* se = dynamic_cast<const std::system_error*>(&e); se && se->code().value() == EPIPE)
      return kExitSolved;  // stdout's reader went away: quiet
    fmt::print(stderr, "error: {}\n", e.what());
    const bool bad_input = dynamic_cast<const InputError*>(&e) || dynamic_cast<const ResourceError*>(&e) ||
                           dynamic_cast<const UsageError*>(&e);
    std::fflush(stdout);  // one message per failure: a flush error now adds none
    return bad_input ? kExitBadInput : kExitFailure;
  }
  return flush_stdout(rc);
}

void ProgressLine::update(const Progress& p) {
  if (!enabled_ || !rate_.due(p.seconds)) return;
  fmt::print(stderr, "\r{}: iteration {} sweeps {} residual {:.3g} bound {:.3g} changed {} [{:.1f} s]\033[K",
             p.method, p.iteration, p.sweeps, p.residual, p.bound, p.changed, p.seconds);
  std::fflush(stderr);
  shown_ = true;
}

void ProgressLine::finish() {
  if (shown_) fmt::print(stderr, "\n");
  shown_ = false;
}

std::string evaluation_label(const Answer& a, const Request& request) {
  if (!a.evaluates) return {};
  if (request.evaluation == Evaluation::automatic)
    return fmt::format(" (evaluation: {}, auto: {})", to_string(a.evaluation.method), a.evaluation.reason);
  return fmt::format(" (evaluation: {})", to_string(a.evaluation.method));
}

void print_property_status(const PropertyResult& r) {
  auto number = [](double v) { return std::isinf(v) ? std::string("inf") : fmt::format("{:.10g}", v); };
  fmt::print("status      {} after {} sweep(s), {:.3f} s (product: {} nodes, {} rows)\n",
             to_string(r.outcome.status), r.outcome.iterations, r.outcome.seconds, r.product_nodes, r.product_rows);
  fmt::print("result      {}   certified enclosure [{}, {}]\n", number(r.result), number(r.lower), number(r.upper));
  // The stopping rule, where it is not the plain absolute width that was met.
  if (r.tolerance_kind == ToleranceKind::relative || r.outcome.status == Status::precision_limit)
    fmt::print("rule        per state width <= {:g}{} ({}): {}\n", r.tolerance,
               r.tolerance_kind == ToleranceKind::relative ? " * |value|" : "", to_string(r.tolerance_kind),
               r.outcome.converged() ? "met" : "not met");
}

void print_solve_status(const Answer& a) {
  const Outcome& o = a.outcome;
  fmt::print("status      {} after {} iteration(s), {} sweep(s), {:.3f} s "
             "(evaluation {:.3f} s, improvement {:.3f} s)\n",
             to_string(o.status), o.iterations, o.sweeps, o.seconds,
             a.evaluation_seconds, a.improvement_seconds);
  fmt::print("objective   {:.10g}   certified bound max_s |V(s) - V*(s)| <= {:.3g}\n",
             a.solution.objective, o.error_bound);
}

void print_model_summary(const Model& model, const std::string& path, std::optional<std::uint64_t> entries) {
  fmt::print("model       {} ({})\n", model.name, path);
  std::string factors;
  for (const Factor& f : model.factors)
    factors += fmt::format("{}{}: {} values, c={}", factors.empty() ? "" : "; ", f.name,
                           f.values.size(), f.persistence);
  fmt::print("sizes       {} states, {} joint actions, {} (s,a) pairs, {} transition entries\n",
             model.num_states(), model.num_actions(),
             std::uint64_t{model.num_states()} * model.num_actions(), entries.value_or(model.transitions.nnz()));
  fmt::print("factors     {}\n", factors);
  if (model.has_discount) fmt::print("period      L = {}, discount {}\n", model.period(), model.discount);
  else fmt::print("period      L = {}, no discount (undiscounted properties only)\n", model.period());
}

void write_policy_dot(const Model& model, const PeriodicPolicy& policy, const std::string& path,
                      std::uint64_t memory_limit, bool quiet) {
  const Reachability reach = reachable_states(model, policy, memory_limit);
  const std::string dot = policy_graph_dot(model, policy, reach, memory_limit);
  OutputFile file(path, output_options());
  file.write(dot);
  file.commit();
  const std::string png = path + ".png";
  std::string note;
  if (!file.replaces()) {
    note = "";  // stdout, a FIFO or a device: no file name to put the PNG beside
  } else if (dot.size() > kMaxRenderBytes) {
    note = fmt::format(" (no PNG: {} of DOT is over the {} Graphviz is given; render it with `dot -Tpng`)",
                       format_bytes(dot.size()), format_bytes(kMaxRenderBytes));
  } else {
    const RenderResult r = render_png(dot, RenderOptions{kRenderSeconds, 64ull << 20, stop_flag()});
    switch (r.outcome) {
      case RenderResult::Outcome::rendered: write_file_atomic(png, r.png, output_options()); note = ", " + png; break;
      case RenderResult::Outcome::not_installed: note = " (no PNG: Graphviz `dot` not found)"; break;
      case RenderResult::Outcome::interrupted: throw Interrupted();
      case RenderResult::Outcome::timed_out:
      case RenderResult::Outcome::too_large: note = fmt::format(" (no PNG: {})", r.message); break;
      case RenderResult::Outcome::failed: throw std::runtime_error(fmt::format("cannot render {}: {}", png, r.message));
    }
  }
  if (!quiet)
    fmt::print("graph       {} ({} of {} states reached){}\n", path, reach.states_reached(),
               model.num_states(), note);
}

void write_solution(const Solution& solution, const Model& model, const std::string& path,
                    std::uint64_t memory_limit) {
  check_memory(fmt::format("writing the solution to {}", path), solution_write_bytes(solution, model, path),
               memory_limit_or_default(memory_limit));
  save_solution(solution, model, path, output_options());
}

void add_model_input_options(CLI::App& app, ModelInputOptions& options) {
  app.add_option("--labels", options.labels, "labels of an explicit model (.lab, PRISM or Storm)");
  app.add_option("--state-rewards", options.state_rewards, "state rewards of an explicit model (.srew, Storm's state rewards)");
  app.add_option("--transition-rewards", options.transition_rewards,
                 "transition rewards of an explicit model (.trew, Storm's transition rewards)");
  app.add_option("--states", options.states, "state names of an explicit model (PRISM's .sta)");
  app.add_option("--reward-model", options.reward_model, "the reward model of a DRN file that gives R (default: its only one)");
  app.add_option_function<std::string>(
      "--persistence",
      [&options](const std::string& text) {
        options.persistence.clear();
        std::size_t start = 0;
        for (;;) {
          const std::size_t comma = text.find(',', start);
          options.persistence.push_back(static_cast<std::uint32_t>(
              parse_count("--persistence", text.substr(start, comma - start), 1, UINT32_MAX)));
          if (comma == std::string::npos) break;
          start = comma + 1;
        }
      },
      "c1,c2,...: set the action factors' persistences (one positive integer per factor)");
}

std::vector<std::string> model_input_files(const std::string& path, const ModelInputOptions& options) {
  std::vector<std::string> files{path};
  for (const std::string* f : {&options.labels, &options.state_rewards, &options.transition_rewards, &options.states})
    if (!f->empty()) files.push_back(*f);
  return files;
}

Model load_input_model(const std::string& path, std::uint64_t memory_limit, const ModelInputOptions& input) {
  LoadOptions load;
  load.memory_limit = memory_limit;
  load.stop = stop_flag();
  Model model;
  if (is_explicit_transitions(path)) {
    model = load_explicit_model(
        {path, input.labels, input.state_rewards, input.transition_rewards, input.states, input.reward_model}, load);
  } else {
    if (model_input_files(path, input).size() > 1 || !input.reward_model.empty())
      throw UsageError("--labels, --state-rewards, --transition-rewards, --states and --reward-model belong to an "
                       "explicit model (a .tra or .drn file)");
    model = load_model(path, load);
  }
  if (!input.persistence.empty()) {
    try {
      set_persistence(model, input.persistence);
    } catch (const std::invalid_argument& e) {
      throw UsageError(e.what());
    }
  }
  return model;
}

Model load_input_model(const std::string& path, const CommonOptions& options, const ModelInputOptions& input) {
  return load_input_model(path, options.request.limits.memory_limit, input);
}

void write_solution_report(const Model& model, const Solution& solution, const std::string& model_path,
                           const std::string& path, nlohmann::json compare) {
  ReportExtras extras;
  extras.model_path = model_path;
  extras.compare = std::move(compare);
  write_report(model, solution, extras, path, output_options());
}

std::string source_name(const std::string& path) { return path == "-" ? "<stdin>" : path; }

void print_values(const Model& model, const std::vector<double>& values, std::size_t show) {
  const std::size_t n = std::min(show, values.size());
  std::string line;
  for (std::size_t s = 0; s < n; ++s) line += fmt::format("{}{}={:.6g}", s ? "  " : "", model.states[s], values[s]);
  if (n < values.size()) line += fmt::format("  ... ({} more)", values.size() - n);
  if (n) fmt::print("values      {}\n", line);
}

}  // namespace apsolve::cli

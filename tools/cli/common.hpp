// Command-line plumbing shared by apsolve, apgen and apbench: common options, exit statuses,
// signal handling, the progress line and the ap-solution/1 assembly.
#pragma once
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdint>
#include <functional>
#include <limits>
#include <stdexcept>
#include <utility>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "apsolve/format.hpp"
#include "apsolve/request.hpp"
#include "apsolve/solvers.hpp"

namespace apsolve::cli {

inline constexpr int kExitSolved = 0, kExitNotConverged = 1, kExitBadInput = 2, kExitFailure = 3;
// --dot renders a PNG only for DOT text up to this size, within this time (docs/cli.md).
inline constexpr std::size_t kMaxRenderBytes = 10 * 1024;  // 9 KiB of random-model DOT: 3.5 s, 21 KiB: over 30 s
inline constexpr double kRenderSeconds = 30;

// A command line that cannot work (clashing outputs, an empty file name): exit 2.
class UsageError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

// The options every tool shares: a front-door Request (apsolve/request.hpp) as the flags set
// it, so every default is the library's.
struct CommonOptions {
  Request request;
  bool progress = false;
};

// `solving`: the options of a solve (evaluate has no --max-iterations and its --tolerance
// bounds V^pi).
void add_common_options(CLI::App& app, CommonOptions& options, bool with_seed = true,
                        bool solving = true);
Request make_request(const CommonOptions& options);  // the request with the stop flag wired
unsigned default_threads();

// Parses "123", "512M", "8G", "1.5GiB" into bytes; throws CLI::ValidationError.
std::uint64_t parse_bytes(const std::string& text, const std::string& option = "--memory-limit");
// Digits only (no sign), no overflow, within [min, max]; otherwise CLI::ValidationError.
std::uint64_t parse_count(const std::string& option, const std::string& text, std::uint64_t min = 0,
                          std::uint64_t max = UINT64_MAX);
// A finite number > 0 (NaN and infinities refused).
double parse_positive(const std::string& option, const std::string& text);
inline CLI::Option* add_count(CLI::App& app, const std::string& name, std::optional<std::uint64_t>& into,
                              const std::string& help, std::uint64_t min = 0, std::uint64_t max = UINT64_MAX) {
  const std::string option = name.substr(name.rfind(',') + 1);
  return app.add_option_function<std::string>(
      name, [&into, option, min, max](const std::string& t) { into = parse_count(option, t, min, max); }, help);
}
template <class T>
CLI::Option* add_count(CLI::App& app, const std::string& name, T& into, const std::string& help,
                       std::uint64_t min = 0, std::uint64_t max = std::numeric_limits<T>::max()) {
  const std::string option = name.substr(name.rfind(',') + 1);
  return app.add_option_function<std::string>(
      name, [&into, option, min, max](const std::string& t) { into = static_cast<T>(parse_count(option, t, min, max)); },
      help);
}

// Every tool's writes: OutputFile polling the signal flag.
OutputOptions output_options();
// Refuses (UsageError) an empty output name, two outputs naming one node and, unless
// `force`, an output naming a regular-file input. `outputs`: (option, path) pairs.
void check_paths(const std::vector<std::string>& inputs,
                 const std::vector<std::pair<std::string, std::string>>& outputs, bool force);

// Parse or return: help/version -> 0, usage errors -> 2 with one message.
#define CLI11_PARSE_OR_USAGE(app, argc, argv)                         \
  do {                                                                \
    if (const int rc_ = ::apsolve::cli::parse(app, argc, argv); rc_ >= 0) return rc_; \
  } while (0)
int parse(CLI::App& app, int argc, char** argv);  // -1 when parsing succeeded

// Maps exceptions to exit statuses with one line on stderr.
int guarded_main(const std::function<int()>& body);

void install_signal_handlers();
const std::atomic<bool>* stop_flag();
int interrupted_exit();  // prints the message, returns 130 (SIGINT) or 143 (SIGTERM)
int interrupted_exit(int signal);  // the same for a signal another process received (apsolve-mpi's ranks)
int received_signal();             // the SIGINT/SIGTERM/SIGHUP this process received, 0 if none

// One self-overwriting stderr line, shown only after the solve has run for a second.
class ProgressLine {
public:
  explicit ProgressLine(bool enabled) : enabled_(enabled) {}
  void update(const Progress& p);
  void finish();

private:
  bool enabled_, shown_ = false;
  ProgressRate rate_{1.0};
};

// " (evaluation: sweeps, auto: REASON)" for AP-PI, "" otherwise: the method line's middle.
std::string evaluation_label(const Answer& answer, const Request& request);
// The status and objective lines of an AP-PI or AP-VI summary.
void print_solve_status(const Answer& answer);
// The status, result and (bounded) policy lines of a property's summary (apsolve, apsolve-mpi).
void print_property_status(const PropertyResult& r);

// --report FILE.html: the solution's page, naming the model file (compare rows: `compare`).
void write_solution_report(const Model& model, const Solution& solution, const std::string& model_path,
                           const std::string& path, nlohmann::json compare = nullptr);
// `entries`: the transition entries when `model` holds the header alone (apsolve-mpi on a .fab).
void print_model_summary(const Model& model, const std::string& path,
                         std::optional<std::uint64_t> entries = std::nullopt);
// --dot: the policy's reached chain as Graphviz DOT through OutputFile, plus PATH.png when
// PATH was a regular or new file, the graph is small enough and Graphviz is installed
// (`dot`'s own error: exit 3). Prints what it wrote unless quiet.
void write_policy_dot(const Model& model, const PeriodicPolicy& policy, const std::string& path,
                      std::uint64_t memory_limit, bool quiet);
// --output: ap-solution/1 through OutputFile, refused (ResourceError) when its JSON would not
// fit the memory limit (0: the default).
void write_solution(const Solution& solution, const Model& model, const std::string& path,
                    std::uint64_t memory_limit);
// Where a model comes from beyond its path: PRISM's and Storm's companion files (for a .tra)
// and --persistence, which sets the factors' persistences of any model.
struct ModelInputOptions {
  std::string labels, state_rewards, transition_rewards, states;
  std::string reward_model;                // DRN: which of its reward models gives R
  std::vector<std::uint32_t> persistence;  // empty: the model's own
};
void add_model_input_options(CLI::App& app, ModelInputOptions& options);
// The companion files given, for check_paths.
std::vector<std::string> model_input_files(const std::string& path, const ModelInputOptions& options);
// load_model, or load_explicit_model for a .tra or .drn, with the limit and the stop flag (the front
// door admits the model before a solve); companion files for another model are a UsageError.
Model load_input_model(const std::string& path, const CommonOptions& options,
                       const ModelInputOptions& input = {});
Model load_input_model(const std::string& path, std::uint64_t memory_limit, const ModelInputOptions& input);
// How messages name an input path ("-" is standard input).
std::string source_name(const std::string& path);
void print_values(const Model& model, const std::vector<double>& values, std::size_t show);

}  // namespace apsolve::cli

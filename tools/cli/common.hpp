// Command-line plumbing shared by apsolve, apgen and apbench: common options, exit statuses,
// signal handling, the progress line and the ap-solution/1 assembly.
#pragma once
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "apsolve/format.hpp"
#include "apsolve/solvers.hpp"

namespace apsolve::cli {

inline constexpr int kExitSolved = 0, kExitNotConverged = 1, kExitBadInput = 2, kExitFailure = 3;

struct CommonOptions {
  std::string evaluation = "auto";
  double tolerance = 1e-8;
  std::optional<std::uint64_t> max_iterations;  // unset: the library's default_caps
  std::optional<std::uint64_t> max_sweeps;
  unsigned threads = 0;
  std::uint64_t memory_limit = 0;
  bool progress = false;
  std::optional<std::uint64_t> seed;
};

void add_common_options(CLI::App& app, CommonOptions& options, bool with_seed = true);
SolveOptions make_solve_options(const CommonOptions& options);  // wires the stop flag
unsigned default_threads();

// Parses "123", "512M", "8G", "1.5GiB" into bytes; throws CLI::ValidationError.
std::uint64_t parse_bytes(const std::string& text);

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

// One self-overwriting stderr line, shown only after the solve has run for a second.
class ProgressLine {
public:
  explicit ProgressLine(bool enabled) : enabled_(enabled) {}
  void update(const Progress& p);
  void finish();

private:
  bool enabled_, shown_ = false;
};

Solution make_solution(const Model& model, const std::string& method, bool converged,
                       double objective, const std::vector<double>& values,
                       std::optional<double> error_bound, const PeriodicPolicy& policy,
                       double seconds, std::uint64_t iterations);
nlohmann::json history_json(const std::vector<IterationRecord>& history);

void print_model_summary(const Model& model, const std::string& path);
// --dot: the policy's reached chain as Graphviz DOT, written atomically, plus PATH.png when
// Graphviz is installed. Prints what it wrote unless quiet.
void write_policy_dot(const Model& model, const PeriodicPolicy& policy, const std::string& path,
                      std::uint64_t memory_limit, bool quiet);
void print_values(const Model& model, const std::vector<double>& values, std::size_t show);

}  // namespace apsolve::cli

// apgen: write generated fa-mdp/1 models (docs/generators.md).
//   apgen figure1 | random | portfolio | traffic [family options] [-o FILE]
// The encoding follows FILE's ending (.json, .cbor, .msgpack, .fab); "-" (the default) is JSON on
// standard output. Exit status: 0 written, 2 usage error, bad option or size over a limit
// (refused before anything large is allocated), 3 a write that failed.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <functional>
#include <stdexcept>
#include <string>

#include "apsolve/errors.hpp"
#include "apsolve/format.hpp"
#include "apsolve/generators.hpp"
#include "apsolve/limits.hpp"
#include "apsolve/version.hpp"
#include "cli/common.hpp"

using namespace apsolve;

namespace {

struct Output {
  std::string path = "-";
  std::uint64_t memory_limit = 0;
  bool dry_run = false, quiet = false;
};

// Peak memory of writing. A generator emits the model state by state (model_writer): the
// binary container to a regular file holds only the header (state names, the initial
// distribution) and a 1 MiB buffer per array; JSON to a file or standard output the names,
// the header's document (about 100 bytes a state name) and a 1 MiB buffer. The container to
// a FIFO or standard output collects the model first; CBOR and MessagePack go through the
// model and its nlohmann DOM (one rule object per (s,a) pair and one object member per
// entry: measured about 700 + 16 m bytes a rule and 100 bytes an entry, plus long names)
// and the encoded bytes (up to twice them while the buffer grows).
std::uint64_t writing_bytes(const ModelSize& z, std::uint64_t factors, Encoding encoding,
                            bool seekable) {
  const std::uint64_t header = add_sat(mul_sat(z.states, 8 + 32), z.name_bytes);
  if (encoding == Encoding::binary)
    return seekable ? add_sat(header, 8u << 20) : z.bytes();
  if (encoding == Encoding::json && z.pairs >= 2)
    return add_sat(add_sat(header, mul_sat(z.states, 100)), add_sat(mul_sat(z.name_bytes, 2), 2u << 20));
  std::uint64_t dom = mul_sat(z.pairs, 700 + 16 * factors);
  dom = add_sat(dom, mul_sat(z.nnz, 100));
  dom = add_sat(dom, mul_sat(z.name_bytes, 2));  // names are copied into keys and values
  const std::uint64_t text = mul_sat(2, add_sat(mul_sat(z.pairs, 200), mul_sat(z.nnz, 40)));
  return add_sat(add_sat(z.bytes(), dom), text);
}

// The emitted rows checked as Model::check_consistency checks a built model (the generators
// are trusted less than that): lengths, sorted distinct columns in range, stochastic rows.
class CheckedSink final : public ModelSink {
public:
  explicit CheckedSink(ModelSink& out) : out_(out) {}
  void begin(const Model& header, const ModelSize& size) override {
    size_ = size;
    out_.begin(header, size);
  }
  void add_row(std::span<const std::uint32_t> column, std::span<const double> value,
               double reward) override {
    double sum = 0.0;
    bool ok = column.size() == value.size() && !column.empty() && std::isfinite(reward);
    for (std::size_t j = 0; ok && j < column.size(); ++j) {
      ok = column[j] < size_.states && (j == 0 || column[j - 1] < column[j]) && value[j] >= 0.0;
      sum += value[j];
    }
    if (!ok || std::abs(sum - 1.0) > 1e-9)
      throw std::logic_error(fmt::format("generator: row {} is not a distribution over distinct states", rows_));
    ++rows_;
    out_.add_row(column, value, reward);
  }
  void end_state() override { out_.end_state(); }
  void finish() override { out_.finish(); }

private:
  ModelSink& out_;
  ModelSize size_;
  std::uint64_t rows_ = 0;
};

void describe(const std::string& family, const ModelSize& z, std::uint64_t factors,
              Encoding encoding, bool seekable) {
  fmt::print(stderr,
             "apgen {}: {} states, {} joint actions, {} (s,a) pairs, {} transition entries; "
             "model {}, writing needs about {}\n",
             family, z.states, z.actions, z.pairs, z.nnz, format_bytes(z.bytes()),
             format_bytes(writing_bytes(z, factors, encoding, seekable)));
}

// Checks the size guard, then generates straight into the writer. `size` validates the
// options and computes the exact sizes without allocating; `emit` runs the generator.
int generate(const std::string& family, const Output& out, const std::function<ModelSize()>& size,
             std::uint64_t factors, const std::function<void(ModelSink&)>& emit) {
  const ModelSize z = size();
  // The count limits first, so that no saturated size is ever printed.
  if (z.states > kMaxStates || z.pairs > kMaxPairs)
    throw std::invalid_argument(
        fmt::format("{}: the model would exceed the limit of {} states or {} (state, action) pairs",
                    family, kMaxStates, kMaxPairs));
  const bool to_file = out.path != "-";
  const Encoding encoding = to_file ? encoding_for(out.path) : Encoding::json;
  // A missing path or a regular file (through symlinks) is replaced through a temporary.
  std::error_code ec;
  const auto type = std::filesystem::status(out.path, ec).type();
  const bool seekable = to_file && (type == std::filesystem::file_type::not_found ||
                                    type == std::filesystem::file_type::regular);
  if (out.dry_run || !out.quiet) describe(family, z, factors, encoding, seekable);
  check_memory(
      fmt::format("apgen {} ({} pairs, {} entries, written as fa-mdp/1)", family, z.pairs, z.nnz),
      writing_bytes(z, factors, encoding, seekable), memory_limit_or_default(out.memory_limit));
  if (out.dry_run) return cli::kExitSolved;
  cli::check_paths({}, {{"--output", out.path}}, false);
  const std::unique_ptr<ModelSink> writer = model_writer(out.path, z, cli::output_options());
  CheckedSink checked(*writer);
  emit(checked);
  return cli::kExitSolved;
}

CLI::App* subcommand(CLI::App& app, const std::string& name, const std::string& about) {
  CLI::App* sub = app.add_subcommand(name, about);
  sub->option_defaults()->always_capture_default();
  return sub;
}

int run(int argc, char** argv) {
  CLI::App app{
      "Generate fa-mdp/1 models: the paper's Figure 1, seeded random FA-MDPs and "
      "two structured families (docs/generators.md).",
      "apgen"};
  app.require_subcommand(1);
  app.fallthrough();  // -o and friends may follow the subcommand
  Output out;
  app.add_option("-o,--output", out.path,
                 "write to FILE; .cbor, .msgpack and .fab (binary container) endings select those "
                 "encodings, anything else JSON; '-' is standard output")
      ->capture_default_str();
  app.add_option_function<std::string>(
      "--memory-limit", [&out](const std::string& s) { out.memory_limit = cli::parse_bytes(s); },
      "refuse models whose generation and writing would need more (default: 3/4 of RAM), "
      "e.g. 8G");
  app.add_flag("--dry-run", out.dry_run, "print the sizes and memory estimate, write nothing");
  app.add_flag("-q,--quiet", out.quiet, "no summary line on stderr");
  app.set_version_flag("--version", std::string(kVersion));

  subcommand(app, "figure1",
             "the paper's Figure 1 counterexample (docs/figure1.md): 4 states, factors x (c=2) "
             "and y (c=3)");

  RandomOptions ro;
  CLI::App* rnd =
      subcommand(app, "random", "a seeded random FA-MDP (identical for a seed on every platform)");
  rnd->add_option("--states", ro.states, "number of states");
  rnd->add_option("--sizes", ro.sizes, "values per factor, e.g. 2,3")->delimiter(',');
  rnd->add_option("--persistence", ro.persistence, "persistence c_k per factor, e.g. 1,2")
      ->delimiter(',');
  rnd->add_option("--successors", ro.successors,
                  "distinct successors per (s,a), clamped to |S|; 1: deterministic");
  rnd->add_option("--reward-min", ro.reward_min, "smallest reward");
  rnd->add_option("--reward-max", ro.reward_max, "largest reward");
  rnd->add_option("--discount", ro.discount, "gamma in [0, 1)");
  cli::add_count(*rnd, "--seed", ro.seed, "seed of std::mt19937_64 (digits only)");
  rnd->add_flag("--uniform-initial", ro.uniform_initial,
                "uniform initial distribution (default: state 0)");

  PortfolioOptions po;
  CLI::App* pf = subcommand(app, "portfolio",
                            "assets rebalanced at different frequencies: state = regime per "
                            "asset x drawdown bucket, factor k = allocation of asset k");
  pf->add_option("--persistence", po.persistence,
                 "rebalancing period of each asset in steps (one per asset), e.g. 1,4")
      ->delimiter(',');
  pf->add_option("--levels", po.levels, "allocation levels per asset");
  pf->add_option("--regimes", po.regimes, "market regimes per asset");
  pf->add_option("--drawdown", po.drawdown, "drawdown buckets");
  pf->add_option("--regime-stay", po.regime_stay,
                 "probability that no asset changes regime in a step, in (0, 1)");
  pf->add_option("--return-low", po.return_low, "mean return in the worst regime, % per step");
  pf->add_option("--return-high", po.return_high, "mean return in the best regime, % per step");
  pf->add_option("--volatility", po.volatility, "volatility per asset (% per step; one value: all)")
      ->delimiter(',');
  pf->add_option("--risk-aversion", po.risk_aversion, "penalty per unit of portfolio variance");
  pf->add_option("--drawdown-penalty", po.drawdown_penalty, "penalty per drawdown bucket per step");
  pf->add_option("--move-rate", po.move_rate,
                 "drawdown move probability at full volatility exposure, in (0, 1)");
  pf->add_option("--tilt", po.tilt, "how far the mean return tilts the move direction, in [0, 1)");
  pf->add_option("--discount", po.discount, "gamma in [0, 1)");

  TrafficOptions to;
  CLI::App* tf = subcommand(app, "traffic",
                            "a grid of signalised junctions switching at different rates: state "
                            "= queue per approach, factor k = green direction of junction k");
  tf->add_option("--rows", to.rows, "junction rows");
  tf->add_option("--cols", to.cols, "junction columns");
  tf->add_option("--persistence", to.persistence,
                 "signal persistence per junction, row-major (one value: all)")
      ->delimiter(',');
  tf->add_option("--capacity", to.capacity, "cars per approach queue");
  tf->add_option("--arrival", to.arrival, "per-step arrival probability per queue");
  tf->add_option("--service", to.service, "per-step discharge probability of a green queue");
  tf->add_option("--discount", to.discount, "gamma in [0, 1)");

  // CLI11 would report a misspelt family as "a subcommand is required".
  const std::string first = argc > 1 ? argv[1] : "-";
  if (first[0] != '-' && first != "figure1" && first != "random" && first != "portfolio" &&
      first != "traffic") {
    fmt::print(stderr,
               "apgen: error: unknown family '{}' (figure1, random, portfolio, traffic)\n"
               "Run 'apgen --help' for usage.\n",
               first);
    return cli::kExitBadInput;
  }
  CLI11_PARSE_OR_USAGE(app, argc, argv);

  const std::string family = app.get_subcommands().front()->get_name();
  ro.memory_limit = po.memory_limit = to.memory_limit = out.memory_limit;
  if (family == "figure1")
    return generate(
        family, out,
        [] { return figure1_size(); }, 2, [](ModelSink& sink) { generate_figure1(sink); });
  if (family == "random")
    return generate(
        family, out, [&] { return random_size(ro); }, ro.sizes.size(),
        [&](ModelSink& sink) { generate_random(ro, sink); });
  if (family == "portfolio")
    return generate(
        family, out, [&] { return portfolio_size(po); }, po.persistence.size(),
        [&](ModelSink& sink) { generate_portfolio(po, sink); });
  return generate(
      family, out, [&] { return traffic_size(to); }, std::uint64_t{to.rows} * to.cols,
      [&](ModelSink& sink) { generate_traffic(to, sink); });
}

}  // namespace

int main(int argc, char** argv) {
  cli::install_signal_handlers();
  return cli::guarded_main([&] {
    try {
      return run(argc, argv);
    } catch (const std::invalid_argument& e) {  // a bad family option: a usage error
      fmt::print(stderr, "apgen: error: {}\nRun 'apgen --help' for usage.\n", e.what());
      return cli::kExitBadInput;
    }
  });
}

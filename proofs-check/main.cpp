// proofs-check: states each claim of the paper as a property, checks it on a seeded family of
// random models plus the shipped ones, and fails (exit 1) with a shrunk counterexample when a
// claim does not hold. README.md describes every property and the meaning of the margins.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <optional>

#include <fmt/ranges.h>

#include "apsolve/errors.hpp"
#include "apsolve/format.hpp"
#include "apsolve/generators.hpp"
#include "models.hpp"
#include "mutants.hpp"
#include "properties.hpp"
#include "report.hpp"

#ifndef APSOLVE_SOURCE_DIR
#define APSOLVE_SOURCE_DIR "."
#endif

namespace {

using namespace proofs;

constexpr std::uint64_t kMaxShippedSize = 2000;
constexpr int kExitBadInput = 2, kExitFailure = 3;  // the tools' statuses (docs/cli.md)

// Help/version -> 0, a usage error -> 2 with one message, success -> -1.
int parse_arguments(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
    return -1;
  } catch (const CLI::CallForHelp&) {
    fmt::print("{}", app.help());
    return 0;
  } catch (const CLI::ParseError& e) {
    fmt::print(stderr, "{}: error: {}\nRun '{} --help' for usage.\n", app.get_name(), e.what(), app.get_name());
    return kExitBadInput;
  }
}

// One line on stderr per failure: bad input or a resource limit -> 2, anything else -> 3; and
// everything printed reaches stdout, or the run fails.
int guarded(const std::function<int()>& body) {
  int rc = kExitFailure;
  try {
    rc = body();
  } catch (const std::exception& e) {
    fmt::print(stderr, "proofs-check: error: {}\n", e.what());
    const bool bad_input = dynamic_cast<const apsolve::InputError*>(&e) || dynamic_cast<const apsolve::ResourceError*>(&e);
    return bad_input ? kExitBadInput : kExitFailure;
  }
  if (std::fflush(stdout) != 0 || std::ferror(stdout)) {
    fmt::print(stderr, "proofs-check: error: cannot write to standard output\n");
    return kExitFailure;
  }
  return rc;
}

struct Options {
  std::uint64_t seed = 1;
  std::uint32_t models = 50, counterexamples = 1;
  std::string only, output, models_dir, counterexample_dir = ".";
  std::string mutant, replay;
  bool inject_fault = false, list = false, list_mutants = false, all_mutants = false;
};

std::uint64_t fnv1a(const std::string& text) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char ch : text) h = (h ^ ch) * 1099511628211ull;
  return h;
}

std::string lower(std::string s) {
  for (char& ch : s) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return s;
}

std::uint64_t draw_seed_of(const ModelCase& c) {
  return c.draw_seed ? *c.draw_seed : c.recipe ? c.recipe->seed : fnv1a(c.label);
}

// One property on one model. The random draws depend on the run's seed, the property and
// the model's own seed only, so a shrunk model (same recipe seed) replays the same kind of
// draws. An exception from the library while checking a claim counts as a violation.
std::mt19937_64 case_rng(const Property& p, const ModelCase& c, const Context& ctx) {
  const std::uint64_t model_seed = draw_seed_of(c);
  const std::uint64_t name = fnv1a(p.name);
  std::seed_seq seq{std::uint32_t(ctx.seed), std::uint32_t(ctx.seed >> 32), std::uint32_t(name),
                    std::uint32_t(name >> 32), std::uint32_t(model_seed), std::uint32_t(model_seed >> 32)};
  return std::mt19937_64(seq);
}

Tally run_case(const Property& p, const ModelCase& c, const Context& ctx) {
  std::mt19937_64 rng = case_rng(p, c, ctx);
  Tally t;
  try {
    p.check(c.model, rng, ctx, t);
  } catch (const std::exception& e) {
    t.check(false, INFINITY, [&] { return std::string("exception: ") + e.what(); });
  }
  if (t.violations) t.first = c.label + ": " + t.first;
  t.worst = c.label + ": " + t.worst;
  return t;
}

// The properties, the model family and Figure 1 for one run.
struct Suite {
  std::vector<Property> properties;
  std::vector<ModelCase> family, parallel;
  ModelCase figure;
  Context ctx;
  std::uint32_t shipped_used = 0;
};

// nullopt after printing a usage error.
std::optional<Suite> prepare(const Options& o) {
  Suite su;
  su.properties = operator_properties();
  for (Property& p : optimality_properties()) su.properties.push_back(std::move(p));
  for (Property& p : solver_properties()) su.properties.push_back(std::move(p));
  for (Property& p : temporal_properties()) su.properties.push_back(std::move(p));
  if (!o.only.empty()) {
    std::erase_if(su.properties, [&](const Property& p) { return lower(p.name).find(lower(o.only)) == std::string::npos; });
    if (su.properties.empty()) {
      fmt::print(stderr, "proofs-check: error: no property name contains '{}' (see --list)\n", o.only);
      return std::nullopt;
    }
  }
  su.ctx.seed = o.seed;
  su.ctx.inject_fault = o.inject_fault;
  std::vector<ModelCase> shipped;
  const std::filesystem::path dir = o.models_dir.empty() ? std::filesystem::path(APSOLVE_SOURCE_DIR) / "models" : std::filesystem::path(o.models_dir);
  if (std::filesystem::is_directory(dir)) {
    shipped = shipped_models(dir);
    for (const ModelCase& c : shipped)
      if (c.label == "shipped figure1.json") su.ctx.figure1 = c.model;
  } else {
    fmt::print(stderr, "proofs-check: warning: no shipped models at {}; Figure 1 uses make_figure1()\n", dir.string());
  }
  su.figure.label = su.ctx.figure1 ? "shipped figure1.json" : "make_figure1()";
  su.figure.model = su.ctx.figure1 ? *su.ctx.figure1 : apsolve::make_figure1();
  su.family = random_family(o.seed, o.models);
  su.parallel = parallel_models(o.seed);
  for (const ModelCase& c : shipped) {
    // Brute force is polynomial in L |S| |A| with high powers; large shipped models are left
    // to the solver tests.
    const std::uint64_t size = std::uint64_t{c.model.period()} * c.model.num_states() * c.model.num_actions();
    if (size > kMaxShippedSize) {
      if (!o.all_mutants) fmt::print(stderr, "proofs-check: {} skipped (L|S||A| = {} > {})\n", c.label, size, kMaxShippedSize);
      continue;
    }
    su.family.push_back(c);
    ++su.shipped_used;
  }
  return su;
}

// Every property on its models. With `shrink`, the first failing model of each property is
// shrunk and written as a counterexample, and `notes` says where.
std::vector<PropertyResult> run_properties(const Suite& su, const Context& ctx, const Options& o, bool shrink_failures,
                                           std::vector<std::string>& notes) {
  std::vector<PropertyResult> results;
  for (const Property& p : su.properties) {
    const auto t0 = std::chrono::steady_clock::now();
    const std::vector<ModelCase> one{su.figure};
    const std::vector<ModelCase>& cases =
        p.scope == Scope::family ? su.family : p.scope == Scope::parallel ? su.parallel : one;
    PropertyResult res;
    res.name = p.name, res.statement = p.statement, res.models = cases.size();
    std::vector<const ModelCase*> failing;
    for (const ModelCase& c : cases) {
      const Tally t = run_case(p, c, ctx);
      if (t.violations) failing.push_back(&c), res.failing.push_back({c.label, t.first, t.violations});
      res.tally.merge(t);
    }
    const std::size_t written_count = shrink_failures ? std::min<std::size_t>(failing.size(), o.counterexamples) : 0;
    for (std::size_t k = 0; k < written_count; ++k) {
      // Figure 1's model is the paper's: a smaller one would not be the claim's model.
      std::uint32_t tries = 0;
      const ModelCase small = p.scope == Scope::figure1 ? *failing[k] : shrink(
          *failing[k], [&](const ModelCase& c) { return run_case(p, c, ctx).violations > 0; }, draw_seed_of(*failing[k]),
          &tries);
      // The smallest model's own first violation, without the label run_case puts in front.
      std::string violation = run_case(p, small, ctx).first;
      if (violation.rfind(small.label + ": ", 0) == 0) violation.erase(0, small.label.size() + 2);
      const Replay replay{p.name, small.label, o.mutant, violation, o.seed, draw_seed_of(small), o.inject_fault, small.model.name};
      ModelCase written = small;
      if (p.as_checked) {
        std::mt19937_64 rng = case_rng(p, small, ctx);
        written.model = p.as_checked(small.model, rng);
      }
      const std::string file =
          write_counterexample(written, res, replay, o.counterexample_dir, static_cast<std::uint32_t>(k + 1)).string();
      if (k == 0) {
        res.counterexample_model = small.label, res.counterexample_file = file, res.shrink_tries = tries;
        notes.push_back(fmt::format("{}: {} violation(s) in {} model(s); the first: {}\n  shrunk (tried {} smaller "
                                    "model{}) to: {}\n  where: {}\n  counterexample written to {}",
                                    p.name, res.tally.violations, failing.size(), res.tally.first, tries,
                                    tries == 1 ? "" : "s", small.label, violation, file));
      } else {
        res.more_files.push_back(file);
        notes.push_back(fmt::format("  counterexample {} ({}, shrunk to {}): {}\n    written to {}", k + 1,
                                    failing[k]->label, small.label, violation, file));
      }
    }
    // Every failing model, so that each can be looked at (--counterexamples N writes N).
    constexpr std::size_t kListed = 20;
    if (shrink_failures && written_count == 0 && !failing.empty())
      notes.push_back(fmt::format("{}: {} violation(s) in {} model(s)", p.name, res.tally.violations, failing.size()));
    for (std::size_t k = written_count; k < failing.size() && shrink_failures && k < kListed; ++k)
      notes.push_back(fmt::format("  also failing: {}", res.failing[k].first));
    if (shrink_failures && failing.size() > kListed)
      notes.push_back(fmt::format("  ... and {} more failing model(s) (--output lists every one)", failing.size() - kListed));
    res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    results.push_back(std::move(res));
  }
  return results;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// --all-mutants: every mutant against every property, without shrinking. Exit 0 iff each
// mutant is caught by at least one property.
int run_all_mutants(const Options& o, const Suite& su) {
  const auto start = std::chrono::steady_clock::now();
  nlohmann::json doc = {{"format", "proofs-check-mutants/1"}, {"seed", o.seed}, {"random_models", o.models},
                        {"shipped_models", su.shipped_used}, {"mutants", nlohmann::json::array()}};
  fmt::print("{:<24} {:>8} {:>11} {:>8}  {}\n", "mutant", "checks", "violations", "seconds", "caught by");
  std::uint32_t missed = 0;
  for (const Mutant& mu : mutants()) {
    const auto t0 = std::chrono::steady_clock::now();
    Context ctx = su.ctx;
    ctx.operators = mu.make;
    std::vector<std::string> notes;
    const std::vector<PropertyResult> results = run_properties(su, ctx, o, false, notes);
    std::uint64_t checks = 0, violations = 0;
    std::vector<std::string> by;
    nlohmann::json caught = nlohmann::json::array();
    for (const auto& r : results) {
      checks += r.tally.checks, violations += r.tally.violations;
      if (r.tally.violations) by.push_back(r.name), caught.push_back({{"property", r.name}, {"violations", r.tally.violations}, {"first", r.tally.first}});
    }
    missed += by.empty();
    const double secs = seconds_since(t0);
    fmt::print("{:<24} {:>8} {:>11} {:>8.1f}  {}\n", mu.name, checks, violations, secs,
               by.empty() ? std::string("NOT CAUGHT") : fmt::format("{}", fmt::join(by, ", ")));
    doc["mutants"].push_back({{"name", mu.name}, {"fault", mu.fault}, {"checks", checks}, {"violations", violations},
                              {"caught", !by.empty()}, {"caught_by", caught}, {"seconds", secs}});
  }
  doc["seconds"] = seconds_since(start);
  fmt::print("\n{} of {} mutants caught; seed {}, {} random + {} shipped models; {:.1f} s\n", mutants().size() - missed,
             mutants().size(), o.seed, o.models, su.shipped_used, seconds_since(start));
  if (!o.output.empty()) apsolve::write_file_atomic(o.output, doc.dump(2) + "\n");
  return missed ? 1 : 0;
}

// --replay FILE: the written counterexample's property, run seed, draw seed and mutant, on
// the model as written. Exit 1 when it violates again (saying whether it is the same check).
int replay(const Options& o) {
  apsolve::Model model = apsolve::load_model(o.replay);
  Replay r;
  try {
    r = read_replay(model.description);
  } catch (const std::invalid_argument& e) {
    fmt::print(stderr, "proofs-check: error: {}: {}\n", o.replay, e.what());
    return kExitBadInput;
  }
  std::vector<Property> all = operator_properties();
  for (Property& p : optimality_properties()) all.push_back(std::move(p));
  for (Property& p : solver_properties()) all.push_back(std::move(p));
  for (Property& p : temporal_properties()) all.push_back(std::move(p));
  const auto p = std::find_if(all.begin(), all.end(), [&](const Property& q) { return q.name == r.property; });
  const Mutant* mutant = r.mutant.empty() ? nullptr : find_mutant(r.mutant);
  if (p == all.end() || (!r.mutant.empty() && !mutant)) {
    fmt::print(stderr, "proofs-check: error: {}: unknown {} '{}'\n", o.replay, p == all.end() ? "property" : "mutant",
               p == all.end() ? r.property : r.mutant);
    return kExitBadInput;
  }
  model.name = r.model_name;
  Context ctx;
  ctx.seed = r.seed, ctx.inject_fault = r.inject_fault;
  if (p->scope == Scope::figure1) ctx.figure1 = model;
  if (mutant) ctx.operators = mutant->make;
  ModelCase c;
  c.label = r.label, c.model = model, c.draw_seed = r.draw_seed;
  Tally t = run_case(*p, c, ctx);
  std::string got = t.first;
  if (got.rfind(c.label + ": ", 0) == 0) got.erase(0, c.label.size() + 2);
  fmt::print("replay of {}: {}, seed {}, draw seed {}{}{}\n", o.replay, r.property, r.seed, r.draw_seed,
             mutant ? ", mutant " + r.mutant : std::string(), r.inject_fault ? ", fault injected" : "");
  if (!t.violations) {
    fmt::print("no violation in {} checks: the counterexample does not reproduce\n", t.checks);
    return 0;
  }
  fmt::print("{} violation(s) in {} checks; the first: {}\n{}\n", t.violations, t.checks, got,
             got == r.violation ? "the same violation as recorded" : "recorded: " + r.violation);
  return 1;
}

int run(const Options& o) {
  const auto start = std::chrono::steady_clock::now();
  if (!o.replay.empty()) return replay(o);
  if (o.list_mutants) {
    for (const Mutant& mu : mutants()) fmt::print("{:<24} {}\n", mu.name, mu.fault);
    return 0;
  }
  const Mutant* mutant = nullptr;
  if (!o.mutant.empty() && !(mutant = find_mutant(o.mutant))) {
    fmt::print(stderr, "proofs-check: error: no mutant named '{}' (see --list-mutants)\n", o.mutant);
    return kExitBadInput;
  }
  std::optional<Suite> su = prepare(o);
  if (!su) return kExitBadInput;
  if (o.list) {
    for (const Property& p : su->properties) fmt::print("{:<24} {}\n", p.name, p.statement);
    return 0;
  }
  if (o.all_mutants) return run_all_mutants(o, *su);
  Context ctx = su->ctx;
  if (mutant) ctx.operators = mutant->make;

  std::vector<std::string> notes;
  const std::vector<PropertyResult> results = run_properties(*su, ctx, o, true, notes);
  RunInfo info;
  info.seed = o.seed;
  info.random_models = o.models;
  info.shipped_models = su->shipped_used;
  info.inject_fault = o.inject_fault;
  info.mutant = o.mutant;
  info.seconds = seconds_since(start);
  print_table(stdout, results);
  std::uint64_t checks = 0, violations = 0;
  for (const auto& r : results) checks += r.tally.checks, violations += r.tally.violations;
  fmt::print("\n{} checks, {} violations; seed {}, {} random + {} shipped models{}{}; {:.1f} s\n", checks, violations,
             o.seed, o.models, su->shipped_used, o.inject_fault ? ", fault injected into Theorem 1" : "",
             mutant ? fmt::format(", mutant {} ({})", mutant->name, mutant->fault) : std::string(), info.seconds);
  for (const auto& n : notes) fmt::print("\n{}\n", n);
  if (!o.output.empty()) apsolve::write_file_atomic(o.output, report_json(results, info).dump(2) + "\n");
  return violations ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  // The reference solves are small: Eigen's OpenMP threads in them only add contention.
  Eigen::setNbThreads(1);
  return guarded([&] {
    Options o;
    CLI::App app{"Checks every claim of the paper (Theorems 1-3, Lemmas 1-3, Corollaries 1-2, the complexity "
                 "remark, Figure 1 and the solvers' certified bounds) on many models. Exit 0: no violation; "
                 "1: a violation (the smallest counterexample is written); 2: usage error.",
                 "proofs-check"};
    app.add_option("--seed", o.seed, "seed of the random model family and of every random draw (default 1)");
    app.add_option("--models", o.models, "random models per property (default 50), plus the shipped models")
        ->check(CLI::Range(0u, 1000000u));
    app.add_option("--only", o.only, "run only the properties whose name contains this text (case-insensitive)");
    app.add_option("--output", o.output, "write the JSON report to this file ('-': standard output)");
    app.add_option("--models-dir", o.models_dir, "shipped fa-mdp/1 models (default: the source tree's models/)")
        ->check(CLI::ExistingDirectory);
    app.add_option("--counterexample-dir", o.counterexample_dir,
                   "where proofs-check-counterexample-<property>.json is written (default: .)");
    app.add_option("--counterexamples", o.counterexamples,
                   "shrink and write the first N failing models of each property (default 1; the k-th file, k > 1, "
                   "ends -k.json); the rest are listed")
        ->check(CLI::Range(0u, 1000u));
    app.add_flag("--inject-fault", o.inject_fault,
                 "deliberately claim half of Theorem 1's modulus, to see a failure, the shrinking and the file");
    app.add_flag("--list", o.list, "list the properties and exit");
    app.add_option("--mutant", o.mutant,
                   "run every property against a solver assembled with this known fault (see --list-mutants); "
                   "exit 1 means the fault was caught");
    app.add_flag("--list-mutants", o.list_mutants, "list the mutants and exit");
    app.add_option("--replay", o.replay,
                   "rerun a written counterexample (its property, seed, draws and mutant); exit 1 if it still fails")
        ->check(CLI::ExistingFile);
    app.add_flag("--all-mutants", o.all_mutants,
                 "run every mutant (without shrinking) and exit 0 iff each is caught by some property");
    if (const int rc = parse_arguments(app, argc, argv); rc >= 0) return rc;
    return run(o);
  });
}

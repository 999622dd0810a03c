// apsolve-mpi: AP-PI / AP-VI over MPI with PETSc (docs/mpi.md). Same model files, solver
// options and ap-solution/1 output as apsolve; rank 0 prints and writes.
// Exit status: 0 solved, 1 not converged, 2 bad input or usage, 3 I/O failure, 130/143 interrupted.
#include <mpi.h>
#include <petscsys.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>
#include <limits>
#include <optional>
#include <string>

#include <fmt/format.h>

#include "apsolve/table_layout.hpp"
#include "apsolve/errors.hpp"
#include "apsolve/format.hpp"
#include "apsolve/limits.hpp"
#include "apsolve/mpi/distributed.hpp"
#include "apsolve/mpi/partition.hpp"
#include "apsolve/properties.hpp"
#include "apsolve/version.hpp"
#include "cli/common.hpp"

using namespace apsolve;
using namespace apsolve::cli;

namespace {

// The exit status and message apsolve's guarded_main gives an exception.
mpi::Failure classify(const std::exception& e) {
  const bool input = dynamic_cast<const InputError*>(&e) || dynamic_cast<const ResourceError*>(&e);
  return {input ? kExitBadInput : kExitFailure, e.what()};
}

// Back to the model's own state numbering after --order rcm: new state i is order[i], and a
// table holds X entries per state.
template <class T>
void restore_order(const std::vector<std::uint32_t>& order, std::uint64_t X, std::vector<T>& table) {
  std::vector<T> out(table.size());
  for (std::size_t i = 0; i < order.size(); ++i) std::copy_n(table.begin() + i * X, X, out.begin() + order[i] * X);
  table = std::move(out);
}
void restore_order(const std::vector<std::uint32_t>& order, const Schedule& sc, PeriodicPolicy& policy) {
  for (std::uint32_t t = 0; t < policy.period(); ++t) restore_order(order, sc.fixed_count(t), policy.actions[t]);
}
void restore_order(const std::vector<std::uint32_t>& order, const Schedule& sc, SolveResult& res) {
  restore_order(order, 1, res.values);
  restore_order(order, sc, res.policy);
}
void restore_order(const std::vector<std::uint32_t>& order, const Schedule& sc, PropertyResult& res) {
  restore_order(order, 1, res.values), restore_order(order, 1, res.lower_values), restore_order(order, 1, res.upper_values);
  restore_order(order, sc, res.policy);
  for (std::uint32_t i = 0; i < res.steps.steps(); ++i)
    restore_order(order, sc.fixed_count(i % sc.period()), res.steps.actions[i]);
}

int run(int argc, char** argv, MPI_Comm comm, int rank, int size) {
  CLI::App app{"Solve an FA-MDP for the optimal L-periodic policy with AP-PI or AP-VI, its states "
               "distributed over MPI ranks with PETSc: mpirun -n N apsolve-mpi MODEL.", "apsolve-mpi"};
  std::string model_path, output, method = "ap-pi", order = "none";
  CommonOptions common;
  common.request.limits.threads = 1;  // one thread per rank unless asked
  bool quiet = false;
  std::size_t show = 10;
  app.add_option("model", model_path, "fa-mdp/1 model (.json, .cbor, .msgpack, or .fab: each rank reads its rows)")->required();
  app.add_option("--method", method, "ap-pi (default) or ap-vi")->check(CLI::IsMember({"ap-pi", "ap-vi"}));
  app.add_option("--order", order, "renumber states before distribution: none (default) or rcm "
                 "(reverse Cuthill-McKee, fewer successors on other ranks)")->check(CLI::IsMember({"none", "rcm"}));
  app.add_option("-o,--output", output, "write ap-solution/1 to FILE ('-' for stdout), from rank 0");
  app.add_flag("-q,--quiet", quiet, "print nothing but errors");
  app.add_option("--show", show, "how many state values to print (default 10)");
  std::string property;
  app.add_option("--property", property, "check a step-bounded property (F<=k, U<=k, C<=k) instead of the discounted "
                 "objective, distributed; the unbounded ones are refused with exit 2 (docs/mpi.md)");
  add_common_options(app, common, false);
  app.get_option("--evaluation")->description("AP-PI policy evaluation: auto (default: sweeps or krylov from gamma^L and the row length), sweeps, or krylov (PETSc KSP BiCGStab)");
  app.get_option("--threads")->description("OpenMP threads per rank (default 1)");
  app.set_version_flag("--version", std::string(kVersion));
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    if (rank == 0) fmt::print("{}", app.help());
    return 0;
  } catch (const CLI::CallForVersion& e) {
    if (rank == 0) fmt::print("{}\n", e.what());
    return 0;
  } catch (const CLI::ParseError& e) {
    if (rank == 0) fmt::print(stderr, "apsolve-mpi: error: {}\nRun 'apsolve-mpi --help' for usage.\n", e.what());
    return kExitBadInput;
  }
  if (common.request.evaluation == Evaluation::direct) {
    if (rank == 0) fmt::print(stderr, "apsolve-mpi: error: --evaluation direct is serial only; use sweeps or krylov\n");
    return kExitBadInput;
  }
  Request request = make_request(common);
  request.method = method;
  if (app.count("--property")) request.property = property;
  std::optional<Property> prop;
  try {
    admit_request(request);  // the front door's refusals, before the model is read
    if (request.property) prop = parse_property(*request.property);
  } catch (const std::exception& e) {  // RequestError; PropertyError cannot follow admit_request's parse
    if (rank == 0) fmt::print(stderr, "error: {}\n", e.what());
    return kExitBadInput;
  }
  SolveOptions opts = solve_options(request);
  const std::uint64_t limit = opts.limits.memory_bytes();

  // A .fab container is read by range: every rank reads the header and its own rows, and rank
  // 0 streams the whole arrays for their checksums. With --order rcm, rank 0 loads the whole
  // model for the ordering (which needs the whole graph) and broadcasts it. Other encodings
  // load the whole model on every rank (docs/mpi.md).
  const bool by_range = encoding_for(model_path) == Encoding::binary;
  Model loaded;
  std::optional<BinaryModelFile> file;
  std::vector<std::uint32_t> perm;
  mpi::RowSlice slice;
  std::optional<mpi::Failure> failure;
  try {
    if (by_range) {
      // The renumbered states are read one by one: plain reads, since the mapped pages that a
      // small read leaves partly used would stay resident.
      LoadOptions load{limit};
      load.map_file = order != "rcm";
      file.emplace(model_path, load);
      if (order == "rcm" && rank == 0) perm = mpi::cuthill_mckee_order(load_model(model_path, {limit}));
    } else {
      loaded = load_model(model_path, {limit});
      if (!prop) admit_model(loaded, model_path);  // the message apsolve gives (a property needs no discount)
      if (order == "rcm") {
        perm = mpi::cuthill_mckee_order(loaded);
        loaded = mpi::renumber_states(loaded, perm);
      }
    }
  } catch (const std::exception& e) {
    failure = classify(e);
  }
  if (auto code = mpi::agree_on_failure(comm, failure)) return *code;
  // The whole model, or with a range read its header alone (names, factors, schedule).
  const Model& model = file ? file->header() : loaded;
  const std::uint64_t entries = file ? file->entries() : model.transitions.nnz();
  if (file && order == "rcm") {
    perm.resize(model.num_states());
    MPI_Bcast(perm.data(), int(perm.size()), MPI_UINT32_T, 0, comm);
  }
  const mpi::RowRange range = mpi::row_range(comm, model.num_states());
  try {
    if (file && order == "rcm") {
      slice = mpi::read_slice(*file, perm, range.first, range.count);  // rank 0 has checked the file
    } else if (file) {
      if (rank == 0) file->check_whole_arrays();  // before its rows: a damaged file is named so
      slice = mpi::read_slice(*file, range.first, range.count);
    } else {
      slice = mpi::slice_rows(model, range.first, range.count);
    }
    if (file && !prop) admit_model(slice.local, model_path);  // each rank its own rows
    std::uint64_t bytes = PhaseOperators::workspace_bytes(slice.local, opts.limits.threads, opts.elimination);
    for (std::uint32_t t = 0; t < model.period(); ++t)
      bytes = add_sat(bytes, mul_sat(model.schedule.fixed_count(t), 8ull * slice.columns() + 4ull * slice.count));
    check_memory(fmt::format("rank {}'s value and policy tables", rank), bytes, limit);
    const std::uint64_t unknowns = TableLayout(model.schedule, model.num_states()).entries();
    const bool over_index = unknowns > std::uint64_t(std::numeric_limits<PetscInt>::max());
    if (opts.evaluation == Evaluation::automatic && over_index) opts.evaluation = Evaluation::sweeps;
    if (opts.evaluation == Evaluation::krylov && over_index)
      throw ResourceError(fmt::format("the Krylov evaluation's L-cyclic system has {} unknowns, over "
                                      "PETSc's {}-bit index range; use --evaluation sweeps", unknowns, 8 * sizeof(PetscInt)));
  } catch (const std::exception& e) {
    failure = classify(e);
  }
  if (auto code = mpi::agree_on_failure(comm, failure)) return *code;

  const mpi::DistributedOperators ops(comm, std::move(slice), model.num_states(), opts.limits.threads);
  auto interrupted = [&] {
    // The ranks stop together; the one that got the signal names it (0 on the others).
    int sig = received_signal();
    MPI_Allreduce(MPI_IN_PLACE, &sig, 1, MPI_INT, MPI_MAX, comm);
    if (sig == 0) sig = SIGINT;
    if (rank == 0) return interrupted_exit(sig);
    return 128 + sig;
  };
  // A .fab's header holds no mask: rank 0 gathers the ranks' bits (collectively, in the slices'
  // order), so that the written policy is checked against the mask as apsolve's is.
  Model masked_header;
  if (file && ops.any(ops.slice().local.has_mask())) {
    const std::vector<bool>& own = ops.slice().local.available;
    const std::vector<std::uint32_t> bits = ops.gather(std::vector<std::uint32_t>(own.begin(), own.end()), model.num_actions());
    if (rank == 0) {
      const std::uint64_t A = model.num_actions();
      masked_header = model;
      masked_header.available.resize(bits.size());
      for (std::uint64_t i = 0; i < bits.size(); ++i)  // new state i is the file's perm[i] (--order rcm)
        masked_header.available[(perm.empty() ? i / A : perm[i / A]) * A + i % A] = bits[i] != 0;
    }
  }
  const Model& written = masked_header.has_mask() ? masked_header : model;
  auto restore_loaded = [&] {  // rank 0, --order rcm: a .fab's header kept the model's own order
    if (perm.empty() || file) return;
    std::vector<std::uint32_t> inverse(perm.size());
    for (std::uint32_t i = 0; i < perm.size(); ++i) inverse[perm[i]] = i;
    loaded = mpi::renumber_states(loaded, inverse);
  };
  if (prop) {
    PropertyOptions popts;
    popts.limits = opts.limits;
    ProgressLine progress(rank == 0 && !quiet && (common.progress || isatty(STDERR_FILENO)));
    popts.limits.progress = [&](const Progress& p) { progress.update(p); };
    PropertyResult r;
    try {
      r = mpi::check_property(ops, *prop, popts);
    } catch (const mpi::ReportedFailure& f) {
      progress.finish();
      return f.status();
    } catch (const Interrupted&) {
      progress.finish();
      return interrupted();
    }
    progress.finish();
    int rc = r.outcome.converged() ? kExitSolved : kExitNotConverged;
    if (rank == 0) {
      if (!perm.empty()) restore_order(perm, model.schedule, r), restore_loaded();
      try {
        Solution sol = property_solution(model, r);
        sol.extra["ranks"] = size;
        if (!output.empty()) write_solution(sol, written, output, opts.limits.memory_limit);
        if (!quiet && output != "-") {
          print_model_summary(model, model_path, entries);
          fmt::print("property    {}\n", r.property.text);
          if (prop->bounded())
            fmt::print("method      backward induction, {} rank(s), one exchange per step\n", size);
          else if (prop->path == PathOperator::long_run)
            fmt::print("method      end components gathered on rank 0, relative value iteration and interval "
                       "iteration, {} rank(s)\n", size);
          else
            fmt::print("method      probability-0/1 fixpoints, policy iteration (KSP) or interval iteration, {} rank(s)\n", size);
          print_property_status(r);
          print_values(model, sol.values, show);
          if (prop->bounded()) fmt::print("policy      one decision rule per step, {} step(s)\n", r.steps.steps());
          if (!output.empty()) fmt::print("wrote       {}\n", output);
        }
      } catch (const std::exception& e) {
        fmt::print(stderr, "error: {}\n", e.what());
        rc = kExitFailure;
      }
    }
    MPI_Bcast(&rc, 1, MPI_INT, 0, comm);
    return rc;
  }
  ProgressLine progress(rank == 0 && !quiet && (common.progress || isatty(STDERR_FILENO)));
  opts.limits.progress = [&](const Progress& p) { progress.update(p); };
  SolveResult res = method == "ap-pi" ? mpi::solve_ap_pi(ops, opts) : mpi::solve_ap_vi(ops, opts);
  progress.finish();
  if (res.outcome.status == Status::interrupted) return interrupted();
  int rc = res.outcome.converged() ? kExitSolved : kExitNotConverged;
  Answer answer;
  if (rank == 0) {
    if (!perm.empty()) restore_order(perm, model.schedule, res), restore_loaded();
    try {
      answer = answer_from(model, std::move(res), request);
      Solution& sol = answer.solution;
      sol.extra["ranks"] = size;
      if (!output.empty())
        write_solution(sol, written, output, opts.limits.memory_limit);
    } catch (const std::exception& e) {
      fmt::print(stderr, "error: {}\n", e.what());
      rc = kExitFailure;
    }
    if (rc != kExitFailure && !quiet && output != "-") {
      print_model_summary(model, model_path, entries);
      fmt::print("method      {}{}, {} rank(s) x {} thread(s)\n", method, evaluation_label(answer, request),
                 size, opts.limits.threads ? opts.limits.threads : default_threads());
      const mpi::ExchangeStats& ex = ops.exchange_stats();
      fmt::print("ranks       order {}, ghost fraction {:.4f}, {} ghost states, {} bytes exchanged per cycle\n",
                 order, ex.ghost_fraction, ex.ghost_states, ex.bytes_per_cycle);
      if (answer.outcome.sweeps > 0 && answer.evaluates && answer.evaluation.method == Evaluation::sweeps)
        fmt::print("per sweep   {:.4f} s (evaluation time / sweeps)\n", answer.evaluation_seconds / double(answer.outcome.sweeps));
      print_solve_status(answer);
      print_values(model, answer.solution.values, show);
      if (!output.empty()) fmt::print("wrote       {}\n", output);
    }
  }
  MPI_Bcast(&rc, 1, MPI_INT, 0, comm);
  return rc;
}

}  // namespace

int main(int argc, char** argv) {
  if (PetscInitializeNoArguments() != 0) return kExitFailure;
  install_signal_handlers();  // after PETSc's, which would otherwise catch SIGINT
  MPI_Comm comm = PETSC_COMM_WORLD;
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  int rc = kExitFailure;
  try {
    rc = run(argc, argv, comm, rank, size);
  } catch (const std::exception& e) {
    // A failure inside the collective solve: the other ranks may be waiting on this one.
    fmt::print(stderr, "error: rank {}: {}\n", rank, e.what());
    std::fflush(stderr);
    MPI_Abort(comm, kExitFailure);
  }
  std::fflush(stdout);
  PetscFinalize();
  return rc;
}

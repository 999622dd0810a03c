// Solvers, evaluation, simulation and the baselines, called with the GIL released. Ctrl-C:
// only the main thread may run Python's signal handlers (PyErr_CheckSignals does nothing
// elsewhere), and the solve runs on the calling thread, so while a solve runs on the main
// thread a SIGINT handler sets the library's stop flag and chains to Python's own C handler;
// afterwards PyErr_CheckSignals runs the Python-level handler (KeyboardInterrupt by default).
// Two sigaction calls per solve, against a worker thread and a new OpenMP team per call.
#include <pybind11/stl.h>

#include <pythread.h>
#include <signal.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "apsolve/baselines.hpp"
#include "apsolve/errors.hpp"
#include "apsolve/simulation.hpp"
#include "apsolve/solvers.hpp"
#include "bindings.hpp"

namespace apsolve::python {

namespace {

// The stop flag of the solve running on the main thread (at most one at a time).
std::atomic<std::atomic<bool>*> g_main_stop{nullptr};
struct sigaction g_python_sigint;  // Python's C-level handler, restored after the solve
unsigned long g_main_thread = 0;   // threading.main_thread().ident

extern "C" void on_sigint(int sig, siginfo_t* info, void* context) {
  if (std::atomic<bool>* stop = g_main_stop.load()) stop->store(true);
  if (g_python_sigint.sa_flags & SA_SIGINFO) g_python_sigint.sa_sigaction(sig, info, context);
  else g_python_sigint.sa_handler(sig);
}

// Held with the GIL; the solve itself runs inside a gil_scoped_release.
class Interruptible {
public:
  Interruptible() {
    if (PyThread_get_thread_ident() != g_main_thread) return;
    if (sigaction(SIGINT, nullptr, &g_python_sigint) != 0) return;
    const bool python_handles = (g_python_sigint.sa_flags & SA_SIGINFO) ||
                                (g_python_sigint.sa_handler != SIG_DFL &&
                                 g_python_sigint.sa_handler != SIG_IGN);
    if (!python_handles) return;  // SIG_DFL or SIG_IGN: keep what the user chose
    struct sigaction ours {};
    ours.sa_sigaction = on_sigint;
    ours.sa_flags = SA_SIGINFO | (g_python_sigint.sa_flags & SA_ONSTACK);
    sigemptyset(&ours.sa_mask);
    g_main_stop.store(&stop_);
    installed_ = sigaction(SIGINT, &ours, nullptr) == 0;
    if (!installed_) g_main_stop.store(nullptr);
  }
  ~Interruptible() { release(); }
  Interruptible(const Interruptible&) = delete;
  Interruptible& operator=(const Interruptible&) = delete;

  const std::atomic<bool>* flag() const { return &stop_; }
  // After the solve, with the GIL: runs the Python handler of a Ctrl-C that stopped it.
  void raise_if_interrupted() {
    release();
    if (stop_.load() && PyErr_CheckSignals() != 0) throw py::error_already_set();
  }

private:
  void release() {
    if (!installed_) return;
    sigaction(SIGINT, &g_python_sigint, nullptr);
    g_main_stop.store(nullptr);
    installed_ = false;
  }
  std::atomic<bool> stop_{false};
  bool installed_ = false;
};

// The Python API's keywords. evaluation unset: AP-PI's Python default ("sweeps"), and nothing
// for AP-VI, which refuses an evaluation (check_ap_vi_options).
struct Options {
  std::string method = "ap-pi";
  std::optional<std::string> evaluation;
  double tolerance = 1e-8;
  std::uint64_t max_iterations = 1000, max_sweeps = 10'000'000, memory_limit = 0, budget = 0;
  unsigned threads = 0;
  std::optional<std::uint64_t> seed;
};

std::string evaluation_name(const Options& o) { return o.evaluation.value_or("sweeps"); }

Limits limits(const Options& o, const std::atomic<bool>* stop) {
  Limits l;
  l.tolerance = o.tolerance;
  l.max_iterations = o.max_iterations;
  l.max_sweeps = o.max_sweeps;
  l.threads = o.threads;
  l.memory_limit = o.memory_limit;
  l.stop = stop;
  return l;
}

SolveOptions solve_options(const Options& o, const std::atomic<bool>* stop) {
  SolveOptions so;
  so.limits = limits(o, stop);
  if (o.method != "ap-vi" || o.evaluation) {
    const auto ev = parse_evaluation(evaluation_name(o));
    if (!ev) throw py::value_error("evaluation must be \"sweeps\", \"direct\" or \"krylov\", got \"" +
                                   evaluation_name(o) + "\"");
    so.evaluation = *ev;
  }
  so.initial_policy_seed = o.seed;
  return so;
}

BaselineOptions baseline_options(const Options& o, const std::atomic<bool>* stop) {
  BaselineOptions bo;
  bo.limits = limits(o, stop);
  if (o.budget) bo.limits.memory_limit = o.budget;
  if (o.seed) bo.seed = *o.seed;
  return bo;
}

void check_tolerance(const Options& o) {
  if (!(o.tolerance > 0.0) || !std::isfinite(o.tolerance))
    throw py::value_error(
        fmt::format("tolerance must be a positive finite number, got {}", o.tolerance));
}

bool is_baseline(const std::string& method) {
  for (const auto& b : baseline_names())
    if (b == method) return true;
  return false;
}

void check_method(const std::string& method) {
  if (method == "ap-pi" || method == "ap-vi" || is_baseline(method)) return;
  std::string names = "ap-pi, ap-vi";
  for (const auto& b : baseline_names()) names += ", " + b;
  throw py::value_error("method must be one of " + names + ", got \"" + method + "\"");
}

py::array_t<double> numpy(const std::vector<double>& v) {
  py::array_t<double> a(v.size());
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

py::array_t<double> history_array(const std::vector<IterationRecord>& h) {
  py::array_t<double> a({h.size(), std::size_t{6}});
  double* p = a.mutable_data();
  for (const IterationRecord& r : h) {
    *p++ = double(r.iteration), *p++ = double(r.sweeps), *p++ = double(r.changed);
    *p++ = r.residual, *p++ = r.bound, *p++ = r.seconds;
  }
  return a;
}

py::dict solve_result(const Model& model, const SolveResult& r, const Options& o) {
  py::dict d;
  d["method"] = r.method;
  d["evaluation"] = r.method == "ap-pi" ? evaluation_name(o) : std::string("none");
  d["status"] = std::string(to_string(r.outcome.status));
  d["converged"] = r.outcome.converged();
  d["values"] = numpy(r.values);
  d["objective"] = r.objective;
  d["error_bound"] = r.outcome.error_bound;
  d["policy"] = policy_to_python(model, r.policy);
  d["iterations"] = r.outcome.iterations;
  d["sweeps"] = r.outcome.sweeps;
  d["seconds"] = r.outcome.seconds;
  d["evaluation_seconds"] = r.evaluation_seconds;
  d["improvement_seconds"] = r.improvement_seconds;
  d["history"] = history_array(r.history);
  return d;
}

py::dict baseline_result(const Model& model, const BaselineResult& r) {
  py::dict d;
  d["method"] = r.method;
  d["evaluation"] = std::string("none");
  d["status"] = std::string(to_string(r.outcome.status));
  d["converged"] = r.outcome.converged();
  d["values"] = numpy(r.values);
  d["objective"] = r.objective;
  d["error_bound"] = py::none();  // a baseline certifies no distance to the optimum
  d["evaluation_error_bound"] = r.outcome.error_bound;
  d["policy"] = policy_to_python(model, r.policy);
  d["policy_exact"] = r.policy_exact;
  d["iterations"] = r.outcome.iterations;
  d["seconds"] = r.outcome.seconds;
  d["solved"] = py::dict(py::arg("states") = r.solved.states, py::arg("actions") = r.solved.actions,
                         py::arg("entries") = r.solved.entries, py::arg("bytes") = r.solved.bytes);
  d["extra"] = r.extra.dump();
  return d;
}

py::dict solve(const ModelPtr& model, const Options& o) {
  check_method(o.method);
  check_tolerance(o);
  Interruptible guard;
  if (is_baseline(o.method)) {
    const BaselineOptions bo = baseline_options(o, guard.flag());
    BaselineResult r;
    {
      py::gil_scoped_release release;
      r = solve_baseline(o.method, *model, bo);
    }
    guard.raise_if_interrupted();
    return baseline_result(*model, r);
  }
  const SolveOptions so = solve_options(o, guard.flag());
  SolveResult r;
  {
    py::gil_scoped_release release;
    r = o.method == "ap-pi" ? solve_ap_pi(*model, so) : solve_ap_vi(*model, so);
  }
  guard.raise_if_interrupted();
  return solve_result(*model, r, o);
}

py::dict evaluate(const ModelPtr& model, const py::sequence& policy_tables, const Options& o) {
  check_tolerance(o);
  const PeriodicPolicy policy = policy_from_python(policy_tables);
  TableLayout(model->schedule, model->num_states()).check(policy);  // std::invalid_argument: ValueError
  Interruptible guard;
  const SolveOptions so = solve_options(o, guard.flag());
  EvaluationResult r;
  {
    py::gil_scoped_release release;
    r = evaluate_policy(*model, policy, evaluation_options(so));
  }
  guard.raise_if_interrupted();
  py::dict d;
  d["status"] = std::string(to_string(r.outcome.status));
  d["converged"] = r.outcome.converged();
  d["values"] = numpy(r.values);
  d["objective"] = r.objective;
  d["error_bound"] = r.outcome.error_bound;
  d["sweeps"] = r.outcome.sweeps;
  d["seconds"] = r.outcome.seconds;
  return d;
}

py::dict simulate_policy(const ModelPtr& model, const py::sequence& policy_tables,
                         std::uint64_t episodes, std::uint64_t horizon, std::uint64_t seed) {
  const PeriodicPolicy policy = policy_from_python(policy_tables);
  TableLayout(model->schedule, model->num_states()).check(policy);
  if (episodes == 0 || horizon == 0) throw py::value_error("episodes and horizon must be positive");
  Interruptible guard;  // Ctrl-C stops the simulation through its stop flag
  SimulationResult r;
  {
    py::gil_scoped_release release;
    r = simulate(*model, policy, {episodes, horizon, seed, guard.flag()});
  }
  guard.raise_if_interrupted();
  if (r.interrupted) {  // stopped, and the script's own SIGINT handler raised nothing
    PyErr_SetNone(PyExc_KeyboardInterrupt);
    throw py::error_already_set();
  }
  py::dict d;
  d["mean"] = r.mean, d["std_error"] = r.std_error;
  d["ci_low"] = r.ci_low, d["ci_high"] = r.ci_high;
  d["truncation_bound"] = r.truncation_bound, d["episodes"] = r.episodes, d["horizon"] = r.horizon;
  return d;
}

// AP-PI, then every baseline; one row each, a baseline over the budget is skipped with the
// library's reason (the rows of apsolve --compare, without the CLI's peak-memory column).
py::list compare(const ModelPtr& model, const Options& o) {
  check_tolerance(o);
  Interruptible guard;
  const SolveOptions so = [&] {
    SolveOptions s = solve_options(o, guard.flag());
    if (o.budget) s.limits.memory_limit = o.budget;
    return s;
  }();
  const BaselineOptions bo = baseline_options(o, guard.flag());
  struct Row {
    std::string method, skipped;
    double objective = NAN, seconds = 0;
    std::uint64_t states = 0, actions = 0, entries = 0;
    bool converged = false;
  };
  std::vector<Row> rows;
  {
    py::gil_scoped_release release;
    using clock = std::chrono::steady_clock;
    auto t0 = clock::now();
    const SolveResult r = solve_ap_pi(*model, so);
    rows.push_back({"ap-pi", "", r.objective,
                    std::chrono::duration<double>(clock::now() - t0).count(), model->num_states(),
                    model->transitions.num_rows(), model->transitions.nnz(), r.outcome.converged()});
    for (const std::string& name : baseline_names()) {
      if (guard.flag()->load()) break;
      Row row;
      row.method = name;
      try {
        t0 = clock::now();
        const BaselineResult b = solve_baseline(name, *model, bo);
        row.seconds = std::chrono::duration<double>(clock::now() - t0).count();
        row.objective = b.objective;
        row.states = b.solved.states, row.actions = b.solved.actions;
        row.entries = b.solved.entries;
        row.converged = b.outcome.converged();
      } catch (const ResourceError& e) {
        row.skipped = e.what();
      }
      rows.push_back(row);
    }
  }
  guard.raise_if_interrupted();
  py::list out;
  const double ref = rows[0].objective;
  for (const Row& r : rows) {
    py::dict d;
    d["method"] = r.method;
    if (!r.skipped.empty()) {
      d["skipped"] = r.skipped;
    } else {
      const double gap = ref - r.objective;
      d["objective"] = r.objective, d["gap"] = gap;
      d["relative_gap"] = ref != 0 ? py::cast(gap / std::abs(ref)) : py::none();
      d["states"] = r.states, d["actions"] = r.actions, d["entries"] = r.entries;
      d["seconds"] = r.seconds, d["converged"] = r.converged;
    }
    out.append(std::move(d));
  }
  return out;
}

// The overhead benchmark's reference: the same solve `repeat` times through the C++ API.
double cpp_solve_loop(const std::vector<ModelPtr>& models, const Options& o) {
  const SolveOptions so = solve_options(o, nullptr);
  py::gil_scoped_release release;
  const auto t0 = std::chrono::steady_clock::now();
  double checksum = 0;
  for (const ModelPtr& m : models)
    checksum += (o.method == "ap-vi" ? solve_ap_vi(*m, so) : solve_ap_pi(*m, so)).objective;
  const auto elapsed = std::chrono::steady_clock::now() - t0;
  const double seconds = std::chrono::duration<double>(elapsed).count();
  if (!std::isfinite(checksum)) throw std::runtime_error("non-finite objective");
  return seconds;
}

#define APSOLVE_OPTION_ARGS                                                                     \
  py::arg("method") = "ap-pi", py::arg("evaluation") = py::none(), py::arg("tolerance") = 1e-8, \
  py::arg("max_iterations") = 1000, py::arg("max_sweeps") = 10'000'000, py::arg("threads") = 0, \
  py::arg("seed") = py::none(), py::arg("memory_limit") = 0, py::arg("budget") = 0

Options make_options(std::string method, std::optional<std::string> evaluation, double tolerance,
                     std::uint64_t max_iterations, std::uint64_t max_sweeps, unsigned threads,
                     std::optional<std::uint64_t> seed, std::uint64_t memory_limit,
                     std::uint64_t budget) {
  return {std::move(method), std::move(evaluation), tolerance, max_iterations, max_sweeps,
          memory_limit, budget, threads, seed};
}

}  // namespace

void register_solve(py::module_& m) {
  g_main_thread =
      py::module_::import("threading").attr("main_thread")().attr("ident").cast<unsigned long>();
  m.def("solve", [](const ModelPtr& model, std::string method, std::optional<std::string> evaluation,
                    double tolerance, std::uint64_t max_iterations, std::uint64_t max_sweeps,
                    unsigned threads, std::optional<std::uint64_t> seed, std::uint64_t memory_limit,
                    std::uint64_t budget) {
    return solve(model, make_options(std::move(method), std::move(evaluation), tolerance,
                                     max_iterations, max_sweeps, threads, seed, memory_limit,
                                     budget));
  }, py::arg("model"), APSOLVE_OPTION_ARGS);
  m.def("evaluate", [](const ModelPtr& model, const py::sequence& policy, double tolerance,
                       std::uint64_t max_sweeps, unsigned threads, std::uint64_t memory_limit) {
    return evaluate(model, policy, make_options("ap-pi", "sweeps", tolerance, 1000, max_sweeps,
                                                threads, std::nullopt, memory_limit, 0));
  }, py::arg("model"), py::arg("policy"), py::arg("tolerance") = 1e-8,
     py::arg("max_sweeps") = 10'000'000, py::arg("threads") = 0, py::arg("memory_limit") = 0);
  m.def("simulate", &simulate_policy, py::arg("model"), py::arg("policy"),
        py::arg("episodes") = 1000, py::arg("horizon") = 1000, py::arg("seed") = 1);
  m.def("compare", [](const ModelPtr& model, double tolerance, std::uint64_t max_iterations,
                      unsigned threads, std::optional<std::uint64_t> seed, std::uint64_t budget) {
    return compare(model, make_options("ap-pi", "sweeps", tolerance, max_iterations, 10'000'000,
                                       threads, seed, 0, budget));
  }, py::arg("model"), py::arg("tolerance") = 1e-8, py::arg("max_iterations") = 1000,
     py::arg("threads") = 0, py::arg("seed") = py::none(), py::arg("budget") = 0);
  m.def("baseline_names", &baseline_names);
  m.def("cpp_solve_loop", [](const std::vector<ModelPtr>& models, std::string method,
                             double tolerance, unsigned threads) {
    return cpp_solve_loop(models, make_options(std::move(method), std::nullopt, tolerance, 1000,
                                               10'000'000, threads, std::nullopt, 0, 0));
  }, py::arg("models"), py::arg("method") = "ap-pi", py::arg("tolerance") = 1e-8,
     py::arg("threads") = 0, "Seconds to solve every model through the C++ API (the benchmark)");
}

}  // namespace apsolve::python

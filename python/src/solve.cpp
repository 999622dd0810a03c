// Solvers, evaluation, simulation and the baselines, called with the GIL released. Ctrl-C:
// only the main thread may run Python's signal handlers (PyErr_CheckSignals does nothing
// elsewhere), and the solve runs on the calling thread, so while a solve runs on the main
// thread a SIGINT handler sets the library's stop flag and chains to Python's own C handler;
// afterwards PyErr_CheckSignals runs the Python-level handler (KeyboardInterrupt by default).
// Two sigaction calls per solve, against a worker thread and a new OpenMP team per call.
// The progress callback is Limits::progress, thinned by ProgressRate and called with the GIL
// taken back; what it raises sets the same stop flag and is raised when the solve returns.
#include <pybind11/stl.h>

#include <pythread.h>
#include <signal.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>

#include "apsolve/baselines.hpp"
#include "apsolve/errors.hpp"
#include "apsolve/limits.hpp"
#include "apsolve/request.hpp"
#include "apsolve/simulation.hpp"
#include "apsolve/solvers.hpp"
#include "bindings.hpp"

namespace apsolve::python {

using OptU = std::optional<std::uint64_t>;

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

// The stop flag of one solve, set by Ctrl-C or by an exception from the progress callback.
// Held with the GIL; the solve itself runs inside a gil_scoped_release.
class Interruptible {
public:
  explicit Interruptible(py::object progress = py::none()) : progress_(std::move(progress)) {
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
  // The request's stop flag and, when a callback was given, its progress hook.
  void watch(Limits& limits) {
    limits.stop = &stop_;
    if (!progress_.is_none()) limits.progress = [this](const Progress& p) { report(p); };
  }
  // After the solve, with the GIL: raises what the callback raised, else runs the Python
  // handler of a Ctrl-C that stopped it.
  void raise_if_interrupted() {
    release();
    if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
    if (stop_.load() && PyErr_CheckSignals() != 0) throw py::error_already_set();
  }

private:
  // On the solve's thread, without the GIL. After an exception the callback is not called again.
  void report(const Progress& p) {
    if (error_ || !rate_.due(p.seconds)) return;
    py::gil_scoped_acquire gil;
    try {
      progress_(p.method, p.iteration, p.sweeps, p.residual, p.bound, p.changed, p.seconds);
    } catch (...) {
      error_ = std::current_exception();
      stop_.store(true);
    }
  }
  void release() {
    if (!installed_) return;
    sigaction(SIGINT, &g_python_sigint, nullptr);
    g_main_stop.store(nullptr);
    installed_ = false;
  }
  std::atomic<bool> stop_{false};
  bool installed_ = false;
  py::object progress_;
  ProgressRate rate_;
  std::exception_ptr error_;
};

// The Python API's keywords; None (unset) takes the library's default, as the CLI does.
struct Options {
  std::string method = "ap-pi";
  std::optional<std::string> evaluation;
  std::optional<double> tolerance;
  std::optional<std::uint64_t> max_iterations, max_sweeps, memory_limit, budget, threads, seed;
  std::optional<bool> elimination;  // AP-PI only
  py::object progress = py::none();  // called (method, iteration, sweeps, residual, bound, changed, seconds)
  bool relative = false;             // check only: Limits::tolerance_kind relative
};

// The front door's request for these keywords. Values the library would read as "unset" (0
// threads, a 0 memory limit) are refused here, since Python's unset is None.
Request make_request(const Options& o, Interruptible* guard) {
  Request r;
  r.method = o.method;
  if (o.evaluation) {
    const auto ev = parse_evaluation(*o.evaluation);
    if (!ev) throw py::value_error("evaluation must be \"auto\", \"sweeps\", \"direct\" or \"krylov\", got \"" +
                                   *o.evaluation + "\"");
    r.evaluation = *ev;
  }
  if (o.tolerance) r.limits.tolerance = *o.tolerance;
  if (o.relative) r.limits.tolerance_kind = ToleranceKind::relative;
  r.limits.max_iterations = o.max_iterations;
  r.limits.max_sweeps = o.max_sweeps;
  if (o.threads) {
    if (*o.threads == 0 || *o.threads > kMaxThreads)
      throw py::value_error(fmt::format("threads must be from 1 to {} (None: all cores), got {}", kMaxThreads, *o.threads));
    r.limits.threads = static_cast<unsigned>(*o.threads);
  }
  if (const auto m = memory_limit_argument(o.memory_limit)) r.limits.memory_limit = *m;
  r.budget = o.budget;
  r.seed = o.seed;
  if (o.elimination) r.elimination = *o.elimination;
  if (guard) guard->watch(r.limits);
  return r;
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

// The Result fields of an Answer (python/apsolve/_solve.py's Result).
py::dict answer_dict(const Model& model, const Answer& a) {
  const Solution& s = a.solution;
  py::dict d;
  d["method"] = s.method;
  d["evaluation"] = a.evaluates ? std::string(to_string(a.evaluation.method)) : std::string("none");
  d["status"] = std::string(to_string(a.outcome.status));
  d["converged"] = a.outcome.converged();
  d["values"] = numpy(s.values);
  d["objective"] = s.objective;
  d["policy"] = policy_to_python(model, s.policy);
  d["iterations"] = a.outcome.iterations;
  d["sweeps"] = a.outcome.sweeps;
  d["seconds"] = a.outcome.seconds;
  if (is_baseline(s.method)) {
    d["error_bound"] = py::none();  // a baseline certifies no distance to the optimum
    d["evaluation_error_bound"] = a.outcome.error_bound;
    d["policy_exact"] = a.policy_exact;
    d["solved"] = py::dict(py::arg("states") = a.solved.states, py::arg("actions") = a.solved.actions,
                           py::arg("entries") = a.solved.entries, py::arg("bytes") = a.solved.bytes);
    nlohmann::json extra = s.extra;  // the method's own keys: the rest have fields of their own
    for (const char* key : {"evaluation_error_bound", "policy_exact", "solved"}) extra.erase(key);
    d["extra"] = extra.dump();
  } else {
    d["error_bound"] = a.outcome.error_bound;
    d["evaluation_seconds"] = a.evaluation_seconds;
    d["improvement_seconds"] = a.improvement_seconds;
    d["history"] = history_array(a.history);
    d["eliminated_entries"] = a.work.eliminated_entries;  // 0 unless elimination skipped some
  }
  return d;
}

py::dict solve(const ModelPtr& model, const Options& o) {
  Interruptible guard(o.progress);
  const Request request = make_request(o, &guard);
  Answer a;
  {
    py::gil_scoped_release release;
    a = apsolve::solve(*model, request, model->name);
  }
  guard.raise_if_interrupted();
  return answer_dict(*model, a);
}

py::dict evaluate(const ModelPtr& model, const py::sequence& policy_tables, const Options& o) {
  const PeriodicPolicy policy = policy_from_python(policy_tables);
  TableLayout(model->schedule, model->num_states()).check(policy, true, &*model);  // std::invalid_argument: ValueError
  Interruptible guard(o.progress);
  const Request request = make_request(o, &guard);
  Answer a;
  {
    py::gil_scoped_release release;
    a = apsolve::evaluate(*model, policy, request, "policy", model->name);
  }
  guard.raise_if_interrupted();
  py::dict d;
  d["status"] = std::string(to_string(a.outcome.status));
  d["converged"] = a.outcome.converged();
  d["values"] = numpy(a.solution.values);
  d["objective"] = a.solution.objective;
  d["error_bound"] = a.outcome.error_bound;
  d["sweeps"] = a.outcome.sweeps;
  d["seconds"] = a.outcome.seconds;
  return d;
}

// None (unset) takes SimulationOptions' defaults, as the CLI's simulate does.
py::dict simulate_policy(const ModelPtr& model, const py::sequence& policy_tables, OptU episodes, OptU horizon,
                         OptU seed) {
  const PeriodicPolicy policy = policy_from_python(policy_tables);
  TableLayout(model->schedule, model->num_states()).check(policy, true, &*model);  // under a mask, released holds
  SimulationOptions options;
  if (episodes) options.episodes = *episodes;
  if (horizon) options.horizon = *horizon;
  if (seed) options.seed = *seed;
  if (options.episodes == 0 || options.horizon == 0) throw py::value_error("episodes and horizon must be positive");
  Interruptible guard;  // Ctrl-C stops the simulation through its stop flag
  options.stop = guard.flag();
  SimulationResult r;
  {
    py::gil_scoped_release release;
    r = simulate(*model, policy, options);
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

// AP-PI, then every baseline: the front door's compare, one dict per row (the rows of apsolve
// --compare, without the CLI's peak-memory column).
py::list compare(const ModelPtr& model, const Options& o) {
  Interruptible guard(o.progress);
  const Request request = make_request(o, &guard);
  admit_request(request);
  Comparison c;
  {
    py::gil_scoped_release release;
    c = apsolve::compare(*model, request, model->name);
  }
  guard.raise_if_interrupted();
  py::list out;
  const double ref = c.rows.empty() ? 0.0 : c.rows[0].objective;
  for (const CompareRow& r : c.rows) {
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

// A property through the front door (apsolve.check): the enclosure, per-state bounds, the
// periodic policy and, for step-bounded properties, one decision rule per step.
py::dict check(const ModelPtr& model, const std::string& property, const Options& o, const HorizonOptions& horizon) {
  Interruptible guard(o.progress);
  Request request = make_request(o, &guard);
  request.property = property;
  request.horizon = horizon;
  request.chain_bias = true;  // the result's recurrent_classes, policy_gain, relative_values
  Answer a;
  {
    py::gil_scoped_release release;
    a = apsolve::solve(*model, request, model->name);
  }
  guard.raise_if_interrupted();
  const PropertyResult& r = *a.property;
  py::dict d;
  d["property"] = r.property.text;
  d["result"] = r.result;
  d["bounds"] = py::make_tuple(r.lower, r.upper);
  d["values"] = numpy(r.values);
  d["lower_values"] = numpy(r.lower_values);
  d["upper_values"] = numpy(r.upper_values);
  d["policy"] = policy_to_python(*model, r.policy);
  py::list step_tables;
  const Schedule& sc = model->schedule;
  for (std::uint32_t i = 0; i < r.steps.steps(); ++i) {
    const std::uint32_t X = sc.fixed_count(i % sc.period());
    py::array_t<std::uint32_t> table({std::size_t{model->num_states()}, std::size_t{X}});
    std::copy(r.steps.actions[i].begin(), r.steps.actions[i].end(), table.mutable_data());
    step_tables.append(std::move(table));
  }
  d["step_policy"] = step_tables;
  if (horizon.keep_values) {  // k + 1 tables (S, X_{i mod L}), the last the terminal reward
    py::list value_tables;
    for (std::size_t i = 0; i < r.step_values.size(); ++i) {
      const std::uint32_t X = sc.fixed_count(static_cast<std::uint32_t>(i % sc.period()));
      py::array_t<double> table({std::size_t{model->num_states()}, std::size_t{X}});
      std::copy(r.step_values[i].begin(), r.step_values[i].end(), table.mutable_data());
      value_tables.append(std::move(table));
    }
    d["step_values"] = value_tables;
  }
  d["status"] = std::string(to_string(r.outcome.status));
  d["converged"] = r.outcome.converged();
  py::dict rule;  // ap-solution/1's stopping_rule
  rule["kind"] = std::string(to_string(r.tolerance_kind)), rule["tolerance"] = r.tolerance;
  rule["met"] = r.outcome.converged();
  d["stopping_rule"] = rule;
  d["iterations"] = r.outcome.iterations;
  d["seconds"] = r.outcome.seconds;
  d["product_nodes"] = r.product_nodes;
  const bool lra = r.property.path == PathOperator::long_run && !r.property.bounded();
  d["recurrent_classes"] = lra ? py::cast(r.recurrent_classes) : py::none();
  d["policy_gain"] = lra ? py::cast(r.policy_gain) : py::none();
  d["relative_values"] = lra && !r.relative_values.empty() ? py::object(numpy(r.relative_values)) : py::none();
  return d;
}

// The overhead benchmark's reference: the same solves through the C++ front door.
double cpp_solve_loop(const std::vector<ModelPtr>& models, const Options& o) {
  const Request request = make_request(o, nullptr);
  py::gil_scoped_release release;
  const auto t0 = std::chrono::steady_clock::now();
  double checksum = 0;
  for (const ModelPtr& m : models) checksum += apsolve::solve(*m, request, m->name).solution.objective;
  const auto elapsed = std::chrono::steady_clock::now() - t0;
  const double seconds = std::chrono::duration<double>(elapsed).count();
  if (!std::isfinite(checksum)) throw std::runtime_error("non-finite objective");
  return seconds;
}

// The library's defaults, for the docstrings (help(apsolve.solve) prints them).
py::dict defaults() {
  const Request r;
  py::dict d;
  d["method"] = r.method;
  d["evaluation"] = std::string(to_string(r.evaluation));
  d["tolerance"] = r.limits.tolerance;
  d["tie_tolerance"] = r.tie_tolerance;
  d["elimination"] = r.elimination;
  const SimulationOptions sim;
  d["episodes"] = sim.episodes, d["horizon"] = sim.horizon, d["seed"] = sim.seed;
  d["memory_limit"] = default_memory_limit();
  d["max_threads"] = kMaxThreads;
  return d;
}

}  // namespace

void register_solve(py::module_& m) {
  g_main_thread =
      py::module_::import("threading").attr("main_thread")().attr("ident").cast<unsigned long>();
  m.def("solve", [](const ModelPtr& model, std::string method, std::optional<std::string> evaluation,
                    std::optional<double> tolerance, OptU max_iterations, OptU max_sweeps, OptU threads,
                    OptU seed, OptU memory_limit, OptU budget, std::optional<bool> elimination,
                    py::object progress) {
    return solve(model, {std::move(method), std::move(evaluation), tolerance, max_iterations, max_sweeps,
                         memory_limit, budget, threads, seed, elimination, std::move(progress)});
  }, py::arg("model"), py::arg("method") = "ap-pi", py::arg("evaluation") = py::none(),
     py::arg("tolerance") = py::none(), py::arg("max_iterations") = py::none(),
     py::arg("max_sweeps") = py::none(), py::arg("threads") = py::none(), py::arg("seed") = py::none(),
     py::arg("memory_limit") = py::none(), py::arg("budget") = py::none(), py::arg("elimination") = py::none(),
     py::arg("progress") = py::none());
  m.def("evaluate", [](const ModelPtr& model, const py::sequence& policy, std::optional<std::string> evaluation,
                       std::optional<double> tolerance, OptU max_sweeps, OptU threads, OptU memory_limit,
                       py::object progress) {
    return evaluate(model, policy, {"ap-pi", std::move(evaluation), tolerance, std::nullopt, max_sweeps,
                                    memory_limit, std::nullopt, threads, std::nullopt, std::nullopt,
                                    std::move(progress)});
  }, py::arg("model"), py::arg("policy"), py::arg("evaluation") = py::none(), py::arg("tolerance") = py::none(),
     py::arg("max_sweeps") = py::none(), py::arg("threads") = py::none(), py::arg("memory_limit") = py::none(),
     py::arg("progress") = py::none());
  m.def("simulate", &simulate_policy, py::arg("model"), py::arg("policy"),
        py::arg("episodes") = py::none(), py::arg("horizon") = py::none(), py::arg("seed") = py::none());
  m.def("compare", [](const ModelPtr& model, std::optional<double> tolerance, OptU max_iterations,
                      OptU threads, OptU seed, OptU budget, std::optional<bool> elimination,
                      py::object progress) {
    return compare(model, {"ap-pi", std::nullopt, tolerance, max_iterations, std::nullopt, std::nullopt,
                           budget, threads, seed, elimination, std::move(progress)});
  }, py::arg("model"), py::arg("tolerance") = py::none(), py::arg("max_iterations") = py::none(),
     py::arg("threads") = py::none(), py::arg("seed") = py::none(), py::arg("budget") = py::none(),
     py::arg("elimination") = py::none(), py::arg("progress") = py::none());
  m.def("check", [](const ModelPtr& model, const std::string& property, std::optional<double> tolerance,
                    OptU max_iterations, OptU threads, OptU memory_limit, std::optional<double> discount,
                    std::optional<std::vector<double>> terminal, bool step_values, py::object progress, bool relative) {
    HorizonOptions horizon;  // R[C<=k] only (FiniteHorizon): None keeps PRISM's C<=k
    if (discount) horizon.discount = *discount;
    if (terminal) horizon.terminal = std::move(*terminal);
    horizon.keep_values = step_values;
    return check(model, property, {"ap-pi", std::nullopt, tolerance, max_iterations, std::nullopt, memory_limit,
                                   std::nullopt, threads, std::nullopt, std::nullopt, std::move(progress), relative}, horizon);
  }, py::arg("model"), py::arg("property"), py::arg("tolerance") = py::none(), py::arg("max_iterations") = py::none(),
     py::arg("threads") = py::none(), py::arg("memory_limit") = py::none(), py::arg("discount") = py::none(),
     py::arg("terminal") = py::none(), py::arg("step_values") = false, py::arg("progress") = py::none(), py::arg("relative") = false);
  m.def("baseline_names", &baseline_names);
  m.def("defaults", &defaults, "The library's defaults (tolerance, evaluation, memory limit, ...)");
  m.def("cpp_solve_loop", [](const std::vector<ModelPtr>& models, std::string method,
                             std::optional<double> tolerance, OptU threads) {
    return cpp_solve_loop(models, {std::move(method), std::nullopt, tolerance, std::nullopt, std::nullopt,
                                   std::nullopt, std::nullopt, threads, std::nullopt, std::nullopt, py::none()});
  }, py::arg("models"), py::arg("method") = "ap-pi", py::arg("tolerance") = py::none(),
     py::arg("threads") = py::none(), "Seconds to solve every model through the C++ API (the benchmark)");
}

}  // namespace apsolve::python

namespace apsolve::python {

std::optional<std::uint64_t> memory_limit_argument(std::optional<std::uint64_t> bytes) {
  if (bytes && *bytes == 0) throw py::value_error("memory_limit must be a positive number of bytes (None: the default), got 0");
  return bytes;
}

}  // namespace apsolve::python

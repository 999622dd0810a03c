// apsolve._apsolve: the library's Model, loaders and writers; arrays.cpp and solve.cpp add
// the builders and the solvers. The pure-Python package (python/apsolve) wraps these.
#include <pybind11/stl.h>

#include <fmt/format.h>

#include "apsolve/errors.hpp"
#include "apsolve/explicit.hpp"
#include "apsolve/format.hpp"
#include "apsolve/model_checks.hpp"
#include "apsolve/version.hpp"
#include "bindings.hpp"

namespace apsolve::python {

namespace {

py::tuple factor_tuple(const Factor& f) {
  return py::make_tuple(f.name, f.values, f.persistence);
}

std::string model_repr(const Model& m) {
  std::string factors;
  for (const Factor& f : m.factors)
    factors += (factors.empty() ? "" : ", ") + f.name + ":" + std::to_string(f.values.size()) +
               "/c=" + std::to_string(f.persistence);
  return "<apsolve.Model " + m.name + ": " + std::to_string(m.num_states()) + " states, " +
         std::to_string(m.num_actions()) + " joint actions (" + factors + "), L = " +
         std::to_string(m.period()) + ", discount " + std::to_string(m.discount) + ">";
}

}  // namespace

PeriodicPolicy policy_from_python(const py::sequence& tables) {
  PeriodicPolicy policy;
  for (const py::handle t : tables) {
    const py::array raw = py::array::ensure(t);
    const char kind = raw ? raw.dtype().kind() : '?';
    if (kind != 'i' && kind != 'u')
      throw py::value_error("a policy is one integer array per phase, got " +
                            std::string(py::str(raw ? py::object(raw.dtype()) : py::type::of(t))));
    using Int64 = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>;
    const auto a = Int64::ensure(raw);  // an integer dtype: no value changes
    auto& table = policy.actions.emplace_back();
    table.reserve(a.size());
    for (py::ssize_t i = 0; i < a.size(); ++i) {
      if (a.data()[i] < 0 || a.data()[i] > UINT32_MAX)
        throw py::value_error(fmt::format("phase {} entry {} is action {}, out of range",
                                          policy.actions.size() - 1, i, a.data()[i]));
      table.push_back(static_cast<std::uint32_t>(a.data()[i]));
    }
  }
  return policy;
}

py::list policy_to_python(const Model& model, const PeriodicPolicy& policy) {
  py::list out;
  const std::size_t S = model.num_states();
  for (std::uint32_t t = 0; t < policy.period(); ++t) {
    const auto& table = policy.actions[t];
    const std::size_t X = S ? table.size() / S : 0;
    py::array_t<std::uint32_t> a({S, X});
    std::copy(table.begin(), table.end(), a.mutable_data());
    out.append(std::move(a));
  }
  return out;
}

PYBIND11_MODULE(_apsolve, m) {
  m.doc() = "apsolve's C++ library (include/apsolve) for the Python package apsolve";
  m.attr("__version__") = std::string(kVersion);
  // The row-sum rule of every builder and loader, for mdptoolbox.util's checks.
  m.attr("probability_sum_tolerance") = kProbabilitySumTolerance;

  // Loader errors keep the loader's message: "file: at /pointer: problem".
  static py::exception<InputError> input_error(m, "InputError", PyExc_ValueError);
  static py::exception<ResourceError> resource_error(m, "ResourceError", PyExc_MemoryError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      const py::handle type = input_error;
      py::object err = type(e.what());
      err.attr("file") = e.file();
      err.attr("pointer") = e.pointer();
      err.attr("problem") = e.problem();
      PyErr_SetObject(input_error.ptr(), err.ptr());
    } catch (const ResourceError& e) {
      resource_error(e.what());
    }
  });

  py::class_<Model, ModelPtr>(m, "Model", "An FA-MDP (apsolve::Model); build it with "
                                          "apsolve.model(), apsolve.from_csr() or apsolve.load()")
      .def_readonly("name", &Model::name)
      .def_readonly("description", &Model::description)
      .def_readonly("discount", &Model::discount)
      .def_readonly("states", &Model::states)
      .def_property_readonly("factors", [](const Model& md) {
        py::list out;
        for (const Factor& f : md.factors) out.append(factor_tuple(f));
        return out;
      }, "(name, value names, persistence) per factor, first factor most significant")
      .def_property_readonly("labels", [](const Model& md) {
        py::dict out;
        for (const Label& l : md.labels) out[py::str(l.name)] = l.states;
        return out;
      }, "the model's labels: name -> ascending state indices")
      .def_property_readonly("num_states", &Model::num_states)
      .def_property_readonly("num_actions", &Model::num_actions)
      .def_property_readonly("period", &Model::period, "L = lcm of the persistences")
      .def_property_readonly("persistence",
                             [](const Model& md) { return md.schedule.persistence(); })
      .def_property_readonly("sizes", [](const Model& md) { return md.schedule.sizes(); })
      .def_property_readonly("nnz", [](const Model& md) { return md.transitions.nnz(); })
      // Zero-copy read-only views of the model's own arrays.
      .def_property_readonly("indptr", [](py::object self) {
        const auto& t = self.cast<const Model&>().transitions.row_start();
        return readonly_view(t.data(), t.size(), self);
      }, "row offsets (S*A + 1, uint64); row s*A + a")
      .def_property_readonly("indices", [](py::object self) {
        const auto& t = self.cast<const Model&>().transitions.column();
        return readonly_view(t.data(), t.size(), self);
      }, "successor states (uint32)")
      .def_property_readonly("data", [](py::object self) {
        const auto& t = self.cast<const Model&>().transitions.value();
        return readonly_view(t.data(), t.size(), self);
      }, "successor probabilities (float64)")
      .def_property_readonly("reward", [](py::object self) {
        const auto& r = self.cast<const Model&>().reward;
        return readonly_view(r.data(), r.size(), self);
      }, "expected reward R(s, a), one per row s*A + a")
      .def_property_readonly("initial", [](py::object self) {
        const auto& r = self.cast<const Model&>().initial;
        return readonly_view(r.data(), r.size(), self);
      })
      .def("action_label", &Model::action_label, py::arg("action"))
      .def("fixed_parts", [](const Model& md, std::uint32_t phase) {
        std::vector<std::uint32_t> table;
        md.schedule.fixed_part_table(phase % md.period(), table);
        py::array_t<std::uint32_t> out(table.size());
        std::copy(table.begin(), table.end(), out.mutable_data());
        return out;
      }, py::arg("phase"),
      "fixed_parts(t)[a]: the fixed factors' values of joint action a at phase t (mixed-radix, "
      "factor order; 0 where every factor is free), the index x of the policy's tables")
      .def("stationary_policy", [](const Model& md, const py::sequence& proposals) {
        // The policy that proposes proposals[s] in state s at every step: at phase t it takes
        // the proposal's free factors and keeps the held ones (Gamma_t of Eq. 4), under a mask
        // as the persistence rule executes it (executed_action).
        const PeriodicPolicy given = policy_from_python(py::make_tuple(proposals));
        const std::size_t S = md.num_states();
        if (given.actions[0].size() != S)
          throw py::value_error(fmt::format("a stationary policy has one action per state ({}), "
                                            "got {}", S, given.actions[0].size()));
        for (std::size_t s = 0; s < S; ++s)
          if (given.actions[0][s] >= md.num_actions())
            throw py::value_error(fmt::format("policy[{}] = {} is not one of the {} joint actions",
                                              s, given.actions[0][s], md.num_actions()));
        const PeriodicPolicy policy = stationary_policy(md, given.actions[0]);
        return policy_to_python(md, policy);
      }, py::arg("proposals"),
      "One (S, X_t) table per phase executing proposals[s] in state s at every step, with the "
      "held factors kept (the layout of Result.policy); under a mask, a proposal the state does not "
      "offer is executed as the persistence rule says")
      .def("save", [](const Model& md, const std::string& path) {
        py::gil_scoped_release release;
        write_model(md, path);
      }, py::arg("path"), "Writes fa-mdp/1 atomically; the ending picks JSON, CBOR or MessagePack")
      .def("__repr__", &model_repr)
      .def(py::pickle(
          [](const Model& md) {
            const auto bytes = nlohmann::json::to_cbor(model_to_json(md));
            return py::bytes(reinterpret_cast<const char*>(bytes.data()), bytes.size());
          },
          [](const py::bytes& state) {
            const std::string bytes = state;
            return std::make_shared<Model>(model_from_json(
                parse_document(bytes, Encoding::cbor, "<pickle>"), "<pickle>"));
          }));

  // LoadOptions' memory_limit 0 is the default, which Python spells None.
  m.def("load", [](const std::string& path, std::optional<std::uint64_t> memory_limit) {
    const std::uint64_t limit = memory_limit_argument(memory_limit).value_or(0);
    py::gil_scoped_release release;
    return std::make_shared<Model>(load_model(path, {limit}));
  }, py::arg("path"), py::arg("memory_limit") = py::none(),
  "Loads fa-mdp/1 (JSON, CBOR or MessagePack by the file's ending) with the CLI's loader");

  m.def("load_explicit", [](const std::string& transitions, const std::string& labels, const std::string& state_rewards,
                            const std::string& transition_rewards, const std::string& states,
                            const std::string& reward_model, const std::vector<std::uint32_t>& persistence,
                            std::optional<std::uint64_t> memory_limit) {
    const std::uint64_t limit = memory_limit_argument(memory_limit).value_or(0);
    py::gil_scoped_release release;
    ExplicitFiles files{transitions, labels, state_rewards, transition_rewards, states, reward_model};
    auto model = std::make_shared<Model>(load_explicit_model(files, {limit}));
    if (!persistence.empty()) set_persistence(*model, persistence);  // std::invalid_argument: ValueError
    return model;
  }, py::arg("transitions"), py::arg("labels"), py::arg("state_rewards"), py::arg("transition_rewards"),
  py::arg("states"), py::arg("reward_model"), py::arg("persistence"), py::arg("memory_limit") = py::none(),
  "Loads PRISM's or Storm's explicit files or a DRN file with the CLI's reader (\"\": no such file)");

  register_arrays(m);
  register_solve(m);
}

}  // namespace apsolve::python

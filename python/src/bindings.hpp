// Internal to the extension apsolve._apsolve: the pieces module.cpp registers.
#pragma once
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstdint>
#include <memory>
#include <optional>

#include "apsolve/model.hpp"
#include "apsolve/policy.hpp"

namespace apsolve::python {

namespace py = pybind11;
using ModelPtr = std::shared_ptr<Model>;

// arrays.cpp: a Model from row-grouped CSR arrays plus the header the loader checks.
void register_arrays(py::module_& m);
// solve.cpp: solve, evaluate, simulate, compare, and the C++ loop of the overhead benchmark.
void register_solve(py::module_& m);

// memory_limit as every function takes it: None for the default (docs/python.md), else a
// positive number of bytes; 0 raises ValueError (it is no limit anywhere).
std::optional<std::uint64_t> memory_limit_argument(std::optional<std::uint64_t> bytes);

// A read-only numpy view of `data` kept alive by `owner`.
template <class T>
py::array readonly_view(const T* data, std::size_t n, py::handle owner) {
  py::array a(py::dtype::of<T>(), {n}, {sizeof(T)}, data, owner);
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

// A policy given as one array per phase (any shape; flattened in C order).
PeriodicPolicy policy_from_python(const py::sequence& tables);
// One (S, X_t) uint32 array per phase: the documented layout actions[t][s * X_t + x].
py::list policy_to_python(const Model& model, const PeriodicPolicy& policy);

}  // namespace apsolve::python

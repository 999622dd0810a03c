// Models from arrays. The header (name, discount, states, factors, initial) goes through the
// fa-mdp/1 loader itself, so it is checked by the loader's own rules and messages; the
// transitions and rewards, which arrive as CSR arrays instead of rules, are checked value by
// value with the rules the loader shares (apsolve/model_checks.hpp). Locations are named in
// the caller's terms (P[a][s, s'], R[s, a], ...) by a Python callback, only on error.
#include <algorithm>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "apsolve/errors.hpp"
#include "apsolve/format.hpp"
#include "apsolve/model_checks.hpp"
#include "bindings.hpp"

namespace apsolve::python {

namespace {

using nlohmann::json;

// `at` names the value in the caller's terms (factors[1].persistence, states[3]) for the
// ValueErrors of what JSON cannot hold: integers past 64 bits, text with lone surrogates.
json to_json(py::handle v, const std::string& at) {
  if (v.is_none()) return nullptr;
  if (PyBool_Check(v.ptr())) return v.cast<bool>();
  if (PyFloat_Check(v.ptr())) return v.cast<double>();
  if (PyLong_Check(v.ptr()) || (PyIndex_Check(v.ptr()) && !PyUnicode_Check(v.ptr()))) {
    const py::int_ i = py::reinterpret_steal<py::int_>(PyNumber_Index(v.ptr()));
    if (!i) throw py::error_already_set();
    int overflow = 0;
    const long long s = PyLong_AsLongLongAndOverflow(i.ptr(), &overflow);
    if (overflow == 0) return s < 0 ? json(static_cast<std::int64_t>(s)) : json(static_cast<std::uint64_t>(s));
    const unsigned long long u = overflow > 0 ? PyLong_AsUnsignedLongLong(i.ptr()) : 0;
    if (overflow < 0 || PyErr_Occurred()) {
      PyErr_Clear();
      throw py::value_error(fmt::format("{}: {} is out of range (integers from -2^63 to 2^64 - 1)", at,
                                        py::repr(i).cast<std::string>()));
    }
    return static_cast<std::uint64_t>(u);
  }
  if (PyUnicode_Check(v.ptr())) {
    Py_ssize_t n = 0;
    const char* text = PyUnicode_AsUTF8AndSize(v.ptr(), &n);
    if (!text) {  // a lone surrogate ("\udc80") has no UTF-8 form
      PyErr_Clear();
      throw py::value_error(fmt::format("{}: {} is not valid text (it holds a lone surrogate, which "
                                        "has no UTF-8 form)", at, py::repr(v).cast<std::string>()));
    }
    return std::string(text, static_cast<std::size_t>(n));
  }
  if (py::isinstance<py::dict>(v)) {
    json out = json::object();
    for (auto [key, value] : v.cast<py::dict>()) {
      const json k = to_json(py::str(key), at + " key");
      const std::string name = k.get<std::string>();
      out[name] = to_json(value, at.empty() ? name : at + "." + name);
    }
    return out;
  }
  if (py::isinstance<py::list>(v) || py::isinstance<py::tuple>(v)) {
    json out = json::array();
    std::size_t k = 0;
    for (py::handle item : v.cast<py::sequence>()) out.push_back(to_json(item, fmt::format("{}[{}]", at, k++)));
    return out;
  }
  if (PyNumber_Check(v.ptr())) return v.cast<double>();  // numpy floating scalars
  // Left for the loader to reject with its own description of the value's type.
  return json::binary({});
}

// "/factors/1/persistence" -> "factors[1].persistence", "/initial/3" -> "initial[3]".
std::string python_location(const std::string& pointer) {
  if (pointer.empty()) return "model";
  std::string out;
  std::size_t i = 1;
  bool first = true;
  while (i <= pointer.size()) {
    const std::size_t j = std::min(pointer.find('/', i), pointer.size());
    std::string token = pointer.substr(i, j - i);
    for (std::size_t k; (k = token.find("~1")) != std::string::npos;) token.replace(k, 2, "/");
    for (std::size_t k; (k = token.find("~0")) != std::string::npos;) token.replace(k, 2, "~");
    const bool index = !token.empty() && std::all_of(token.begin(), token.end(), ::isdigit);
    if (first) out = token;
    else if (index || out == "initial") out += "[" + token + "]";
    else out += "." + token;
    first = false;
    i = j + 1;
  }
  return out;
}

[[noreturn]] void fail(const py::object& where, const char* kind, std::uint64_t row,
                       std::uint64_t entry, std::int64_t column, const std::string& problem) {
  const std::string at = py::str(where(kind, row, entry, column));
  throw py::value_error(at + ": " + problem);
}

template <class T>
py::array_t<T> exact(const py::array& a, const char* name) {
  if (!py::isinstance<py::array_t<T>>(a) || a.ndim() != 1 ||
      !(a.flags() & py::array::c_style))
    throw py::value_error(fmt::format("{} must be a contiguous one-dimensional {} array", name,
                                      std::is_same_v<T, double> ? "float64" : "int64"));
  return py::array_t<T>::ensure(a);
}

ModelPtr build_model(const py::dict& header, const py::array& indptr_in,
                     const py::array& indices_in, const py::array& data_in,
                     const py::array& reward_in, const py::object& where, const py::object& available_in) {
  json doc = to_json(header, "");
  doc["format"] = "fa-mdp/1";
  // One placeholder rule: the loader checks the header; the rows come from the arrays below.
  doc["transitions"] = json::array({{{"state", "*"}, {"action", "*"},
                                     {"next", json::array({{{"state", 0}, {"prob", 1.0}}})}}});
  Model m;
  try {
    m = model_from_json(doc, "<arrays>");
  } catch (const InputError& e) {
    throw py::value_error(python_location(e.pointer()) + ": " + e.problem());
  }
  const auto indptr = exact<std::int64_t>(indptr_in, "indptr");
  const auto indices = exact<std::int64_t>(indices_in, "indices");
  const auto data = exact<double>(data_in, "data");
  const auto reward = exact<double>(reward_in, "reward");
  const std::uint64_t S = m.num_states(), A = m.num_actions(), rows = S * A;
  if (static_cast<std::uint64_t>(indptr.size()) != rows + 1)
    throw py::value_error(fmt::format("indptr has {} entries; {} states x {} joint actions need "
                                      "{} (rows s*A + a, then the end)",
                                      indptr.size(), S, A, rows + 1));
  if (indices.size() != data.size())
    throw py::value_error(fmt::format("indices has {} entries but data has {}", indices.size(),
                                      data.size()));
  if (static_cast<std::uint64_t>(reward.size()) != rows)
    throw py::value_error(fmt::format("reward has {} entries; {} states x {} joint actions need {}",
                                      reward.size(), S, A, rows));
  const std::int64_t* ip = indptr.data();
  const std::int64_t nnz = indices.size();
  if (ip[0] != 0) throw py::value_error(fmt::format("indptr[0] must be 0, got {}", ip[0]));
  for (std::uint64_t r = 0; r < rows; ++r)
    if (ip[r + 1] < ip[r] || ip[r + 1] > nnz)
      throw py::value_error(fmt::format("indptr[{}] = {} must lie between indptr[{}] = {} and the "
                                        "{} entries", r + 1, ip[r + 1], r, ip[r], nnz));
  if (ip[rows] != nnz)
    throw py::value_error(fmt::format("indptr[{}] = {} but indices and data have {} entries", rows,
                                      ip[rows], nnz));

  // The availability mask (contract, "next": null): S*A booleans; an unavailable row's entries
  // and reward are dropped (pymdptoolbox's P often holds zeros there).
  if (!available_in.is_none()) {
    const auto mask = py::array_t<bool, py::array::c_style | py::array::forcecast>::ensure(available_in);
    if (!mask || mask.ndim() != 1 || static_cast<std::uint64_t>(mask.size()) != rows)
      throw py::value_error(fmt::format("available must hold one boolean per (state, joint action): {} x {} = {}",
                                        S, A, rows));
    m.available.assign(mask.data(), mask.data() + rows);
    for (std::uint64_t s = 0; s < S; ++s)
      if (std::none_of(m.available.begin() + s * A, m.available.begin() + (s + 1) * A, [](bool b) { return b; }))
        throw py::value_error(fmt::format("available: state {} has no available joint action", s));
    if (std::all_of(m.available.begin(), m.available.end(), [](bool b) { return b; })) m.available.clear();
  }
  const std::int64_t* col = indices.data();
  const double* val = data.data();
  const double* rew = reward.data();
  TransitionBuilder builder;
  builder.reserve(S, rows, static_cast<std::uint64_t>(nnz));
  std::vector<std::pair<std::uint32_t, std::int64_t>> row;  // (successor, entry)
  for (std::uint64_t s = 0, r = 0; s < S; ++s) {
    for (std::uint64_t a = 0; a < A; ++a, ++r) {
      row.clear();
      if (!m.is_available(r)) {
        builder.end_row();
        continue;
      }
      for (std::int64_t j = ip[r]; j < ip[r + 1]; ++j) {
        if (col[j] < 0 || static_cast<std::uint64_t>(col[j]) >= S)
          fail(where, "column", r, j, col[j], state_index_problem(std::to_string(col[j]), S));
        if (std::string problem = probability_problem(val[j]); !problem.empty())
          fail(where, "probability", r, j, col[j], problem);
        row.emplace_back(static_cast<std::uint32_t>(col[j]), j);
      }
      std::sort(row.begin(), row.end());
      double sum = 0.0;  // in successor order, as the loader sums
      for (std::size_t i = 0; i < row.size(); ++i) {
        if (i > 0 && row[i].first == row[i - 1].first)
          fail(where, "duplicate", r, row[i].second, row[i].first,
               duplicate_successor_problem(std::to_string(row[i].first), "this row",
                                           row[i - 1].second));
        sum += val[row[i].second];
        builder.add_entry(row[i].first, val[row[i].second]);
      }
      if (std::string problem = probability_sum_problem(sum, "the probabilities"); !problem.empty())
        fail(where, "sum", r, 0, -1, problem);
      builder.end_row();
      if (std::string problem = finite_problem(rew[r], "reward"); !problem.empty())
        fail(where, "reward", r, 0, -1, problem);
    }
    builder.end_state();
  }
  m.transitions = builder.finish_checked();  // every entry and row checked above
  m.reward.assign(rew, rew + rows);
  for (std::uint64_t r = 0; r < rows && m.has_mask(); ++r)
    if (!m.is_available(r)) m.reward[r] = 0.0;
  m.check_consistency(kProbabilitySumTolerance);  // guards this builder; never fails on valid input
  return std::make_shared<Model>(std::move(m));
}

}  // namespace

void register_arrays(py::module_& m) {
  m.def("build_model", &build_model, py::arg("header"), py::arg("indptr"), py::arg("indices"),
        py::arg("data"), py::arg("reward"), py::arg("where"), py::arg("available") = py::none(),
        "A Model from an fa-mdp/1 header (dict) and row-grouped CSR arrays; see apsolve.from_csr");
  m.def("finite_problem", [](double v, const std::string& what) { return finite_problem(v, what); },
        "The loader's message for a value that must be finite ('' when it is)");
}

}  // namespace apsolve::python

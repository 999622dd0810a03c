// Small helpers shared by the suites: a self-removing temporary directory and a CSR row as a
// comparable list.
#pragma once
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "apsolve/generators.hpp"
#include "apsolve/model.hpp"

namespace support {

struct TempDir {
  std::filesystem::path path;
  explicit TempDir(const std::string& tag = "test") {
    static int counter = 0;
    path = std::filesystem::temp_directory_path() /
           ("apsolve-" + tag + "-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
    std::filesystem::create_directories(path);
  }
  ~TempDir() { std::filesystem::remove_all(path); }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::vector<std::string> entries() const {
    std::vector<std::string> names;
    for (const auto& e : std::filesystem::directory_iterator(path)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }
};

// apgen's random model with its default successors and discount.
inline apsolve::Model random_model(std::uint32_t states, std::vector<std::uint32_t> sizes,
                                   std::vector<std::uint32_t> persistence, std::uint64_t seed) {
  apsolve::RandomOptions o;
  o.states = states, o.sizes = std::move(sizes), o.persistence = std::move(persistence), o.seed = seed;
  return apsolve::make_random(o);
}

using Row = std::vector<std::pair<std::uint32_t, double>>;

inline Row row_of(const apsolve::Model& m, std::uint32_t s, std::uint32_t a) {
  Row out;
  const std::uint64_t r = m.row(s, a);
  for (std::uint64_t j = m.transitions.row_start()[r]; j < m.transitions.row_start()[r + 1]; ++j)
    out.emplace_back(m.transitions.column()[j], m.transitions.value()[j]);
  return out;
}

}  // namespace support

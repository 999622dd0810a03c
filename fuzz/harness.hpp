// What the fuzz harnesses share: the memory limit every input is loaded under, bug() (an
// exception the loader must not let escape aborts, naming the harness and the stage), and the
// catch ladder: InputError and ResourceError are the loader's answers to bad input, anything
// else is a bug.
#pragma once
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <optional>
#include <utility>

#include "apsolve/errors.hpp"

namespace fuzz {

// Small enough that one input never takes long; big enough for every seed.
constexpr std::uint64_t kMemoryLimit = 64ull << 20;

[[noreturn]] inline void bug(const char* harness, const char* stage, const std::exception& e) {
  std::fprintf(stderr, "%s: unexpected exception in %s: %s\n", harness, stage, e.what());
  std::abort();
}

[[noreturn]] inline void fail(const char* harness, const char* what) {
  std::fprintf(stderr, "%s: %s\n", harness, what);
  std::abort();
}

// load() under the ladder: its result, or nullopt when the input was refused as bad input.
template <class Load>
auto load_or_refuse(const char* harness, const char* stage, Load&& load) -> std::optional<decltype(load())> {
  try {
    return std::forward<Load>(load)();
  } catch (const apsolve::InputError&) {
    return std::nullopt;
  } catch (const apsolve::ResourceError&) {
    return std::nullopt;
  } catch (const std::exception& e) {
    bug(harness, stage, e);
  }
}

// fn() must not throw at all (writing back and reloading what loaded).
template <class Fn>
void must_not_throw(const char* harness, const char* stage, Fn&& fn) {
  try {
    std::forward<Fn>(fn)();
  } catch (const std::exception& e) {
    bug(harness, stage, e);
  }
}

}  // namespace fuzz

// What the explicit-model tests share: a property's value through the front door, and the
// message with which loading explicit files is refused.
#pragma once
#include <string>

#include <doctest/doctest.h>

#include "apsolve/errors.hpp"
#include "apsolve/explicit.hpp"
#include "apsolve/request.hpp"

namespace support {

inline double property(const apsolve::Model& m, const std::string& text) {
  apsolve::Request r;
  r.property = text;
  r.limits.tolerance = 1e-10;
  const apsolve::Answer a = apsolve::solve(m, r);
  REQUIRE(a.property);
  CHECK(a.outcome.converged());
  CHECK(a.property->lower <= a.property->upper);
  return a.property->result;
}

// The InputError's message for loading `files`, or "(loaded)".
inline std::string refusal(const apsolve::ExplicitFiles& files) {
  try {
    apsolve::load_explicit_model(files);
  } catch (const apsolve::InputError& e) {
    return e.what();
  }
  return "(loaded)";
}

}  // namespace support

#include <algorithm>
#include <cstring>

#include "reference.hpp"

namespace ref {

namespace {
// Bit for bit: a writer and reader must not round a double, nor turn -0 into 0.
bool same_bits(const double* a, const double* b, std::size_t n) {
  return n == 0 || std::memcmp(a, b, sizeof(double) * n) == 0;
}
bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && same_bits(a.data(), b.data(), a.size());
}
}  // namespace

std::string model_differences(const apsolve::Model& a, const apsolve::Model& b) {
  std::string out;
  auto same = [&](bool equal, const std::string& what) {
    if (!equal) out += (out.empty() ? "" : ", ") + what;
  };
  same(a.name == b.name, "name");
  same(a.description == b.description, "description");
  same(same_bits(&a.discount, &b.discount, 1), "discount");
  same(a.has_discount == b.has_discount, "has_discount");
  bool labels = a.labels.size() == b.labels.size();
  for (std::size_t i = 0; labels && i < a.labels.size(); ++i)
    labels = a.labels[i].name == b.labels[i].name && a.labels[i].states == b.labels[i].states;
  same(labels, "labels");
  same(a.states == b.states, "states");
  same(a.factors.size() == b.factors.size(), "number of factors");
  for (std::size_t k = 0; k < std::min(a.factors.size(), b.factors.size()); ++k) {
    same(a.factors[k].name == b.factors[k].name, "factor " + std::to_string(k) + " name");
    same(a.factors[k].values == b.factors[k].values, "factor " + std::to_string(k) + " values");
    same(a.factors[k].persistence == b.factors[k].persistence, "factor " + std::to_string(k) + " persistence");
  }
  const auto &p = a.transitions, &q = b.transitions;
  same(p.group_start() == q.group_start(), "transitions.group_start()");
  same(p.row_start() == q.row_start(), "transitions.row_start()");
  same(p.column() == q.column(), "transitions.column()");
  same(same_bits(p.value(), q.value()), "transitions.value()");
  same(same_bits(a.reward, b.reward), "reward");
  same(same_bits(a.initial, b.initial), "initial");
  same(a.available == b.available, "available");
  same(a.schedule.sizes() == b.schedule.sizes() && a.schedule.persistence() == b.schedule.persistence(),
       "schedule");
  same(a.period() == b.period(), "period");
  return out;
}

}  // namespace ref

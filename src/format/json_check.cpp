#include "json_check.hpp"

#include <charconv>
#include <cmath>
#include <vector>

#include <fmt/format.h>

#include "apsolve/errors.hpp"
#include "apsolve/model_checks.hpp"

namespace apsolve::format_detail {

std::string Ptr::str() const {
  std::vector<const Ptr*> chain;
  for (const Ptr* p = this; p && p->kind_ != Kind::root; p = p->parent_) chain.push_back(p);
  std::string out;
  for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
    out += '/';
    if ((*it)->kind_ == Kind::key) out += pointer_token(std::string((*it)->key_));
    else out += std::to_string((*it)->index_);
  }
  return out;
}

std::string quote(std::string_view name) {
  constexpr std::size_t kMax = 60;
  if (name.size() <= kMax) return fmt::format("\"{}\"", name);
  return fmt::format("\"{}...\"", name.substr(0, kMax));
}

std::string describe(const json& v) {
  switch (v.type()) {
    case json::value_t::null: return "null";
    case json::value_t::boolean: return v.get<bool>() ? "true" : "false";
    case json::value_t::number_integer:
    case json::value_t::number_unsigned: return "the integer " + v.dump();
    case json::value_t::number_float: return number_description(v.get<double>());
    case json::value_t::string: return "the string " + quote(v.get_ref<const std::string&>());
    case json::value_t::array: return "a list";
    case json::value_t::object: return "an object";
    case json::value_t::binary: return "binary data";
    case json::value_t::discarded: break;
  }
  return "an invalid value";
}

std::optional<std::uint64_t> non_negative(const json& v) {
  if (v.is_number_unsigned()) return v.get<std::uint64_t>();
  const auto i = v.get<std::int64_t>();
  if (i < 0) return std::nullopt;
  return static_cast<std::uint64_t>(i);
}

void Checker::fail(const Ptr& at, const std::string& problem) const {
  throw InputError(file_, at.str(), problem);
}

const json* Checker::find(const json& object, std::string_view key) const {
  const auto it = object.find(key);
  return it == object.end() ? nullptr : &*it;
}

const json& Checker::need(const json& object, std::string_view key, const Ptr& object_at) const {
  if (const json* v = find(object, key)) return *v;
  fail(Ptr(object_at, key), "required key is missing");
}

void Checker::only_keys(const json& object, const Ptr& at,
                        std::initializer_list<std::string_view> keys, std::string_view what) const {
  for (const auto& [key, value] : object.items()) {
    bool known = false;
    for (std::string_view k : keys) known = known || key == k;
    if (known) continue;
    std::string list;
    for (std::string_view k : keys) list += (list.empty() ? "" : ", ") + std::string(k);
    fail(Ptr(at, key), fmt::format("unknown key {} in {} (allowed: {})", quote(key), what, list));
  }
}

void Checker::object(const json& v, const Ptr& at, std::string_view what) const {
  if (!v.is_object()) fail(at, fmt::format("{} must be an object, got {}", what, describe(v)));
}

const json::array_t& Checker::list(const json& v, const Ptr& at, std::string_view what) const {
  if (!v.is_array()) fail(at, fmt::format("{} must be a list, got {}", what, describe(v)));
  return v.get_ref<const json::array_t&>();
}

const std::string& Checker::string(const json& v, const Ptr& at, std::string_view what) const {
  if (!v.is_string()) fail(at, fmt::format("{} must be a string, got {}", what, describe(v)));
  return v.get_ref<const std::string&>();
}

bool Checker::boolean(const json& v, const Ptr& at, std::string_view what) const {
  if (!v.is_boolean()) fail(at, fmt::format("{} must be true or false, got {}", what, describe(v)));
  return v.get<bool>();
}

double Checker::finite(const json& v, const Ptr& at, std::string_view what) const {
  if (!v.is_number() || !std::isfinite(v.get<double>()))
    fail(at, fmt::format("{} must be a finite number, got {}", what, describe(v)));
  return v.get<double>();
}

std::uint64_t Checker::integer(const json& v, const Ptr& at, std::string_view what,
                               std::uint64_t min, std::uint64_t max) const {
  const auto value = v.is_number_integer() ? non_negative(v) : std::nullopt;
  if (!value || *value < min || *value > max)
    fail(at, integer_range_problem(what, min, max, describe(v)));
  return *value;
}

NameIndex NameIndex::counted(std::uint64_t n) {
  NameIndex index;
  index.counted_ = true;
  index.count_ = n;
  return index;
}

std::optional<std::uint32_t> NameIndex::add(std::string_view name, std::uint32_t index) {
  const auto [it, inserted] = map_.emplace(name, index);
  if (inserted) return std::nullopt;
  return it->second;
}

std::optional<std::uint32_t> NameIndex::find(std::string_view name) const {
  if (!counted_) {
    const auto it = map_.find(name);
    if (it == map_.end()) return std::nullopt;
    return it->second;
  }
  // Only the canonical decimal is a name: "07" and "+7" are not.
  if (name.empty() || (name.size() > 1 && name[0] == '0')) return std::nullopt;
  std::uint64_t value = 0;
  const auto [end, ec] = std::from_chars(name.data(), name.data() + name.size(), value);
  if (ec != std::errc() || end != name.data() + name.size() || value >= count_) return std::nullopt;
  return static_cast<std::uint32_t>(value);
}

}  // namespace apsolve::format_detail

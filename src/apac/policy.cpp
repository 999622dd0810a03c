#include "apsolve/apac/policy.hpp"

#include <filesystem>
#include <stdexcept>

#include <fmt/format.h>
#include <fmt/ranges.h>

namespace apsolve::apac {
namespace {

constexpr const char* kFormat = "apac-policy/1";

torch::Tensor int_tensor(const std::vector<std::int64_t>& v) {
  return torch::tensor(v, torch::kLong);
}

std::vector<std::int64_t> int_vector(const torch::Tensor& t) {
  auto c = t.contiguous().to(torch::kLong);
  return {c.data_ptr<std::int64_t>(), c.data_ptr<std::int64_t>() + c.numel()};
}

std::vector<std::int64_t> persistence_of(const ActionSpace& space) {
  std::vector<std::int64_t> c;
  for (const auto& f : space.factors()) c.push_back(f.persistence);
  return c;
}

}  // namespace

void save_policy(const std::string& path, const Agent& agent, std::uint32_t observation_size,
                 const PolicyInfo& info) {
  torch::serialize::OutputArchive archive;
  archive.write("format", c10::IValue(std::string(kFormat)));
  archive.write("algorithm", c10::IValue(to_string(agent.layout().algorithm)));
  archive.write("std", c10::IValue(to_string(agent.options().std)));
  archive.write("task", c10::IValue(info.task));
  archive.write("hidden", int_tensor(agent.options().hidden));
  archive.write("persistence", int_tensor(persistence_of(agent.space())));
  archive.write("shape", int_tensor({observation_size, agent.space().width()}));
  archive.write("origin", int_tensor({static_cast<std::int64_t>(info.seed),
                                      static_cast<std::int64_t>(info.evaluation),
                                      static_cast<std::int64_t>(info.step)}));
  torch::serialize::OutputArchive actor;
  agent.actor()->save(actor);
  archive.write("actor", actor);
  const std::string tmp = path + ".tmp";
  archive.save_to(tmp);
  std::filesystem::rename(tmp, path);
}

LoadedPolicy load_policy(const std::string& path, const ActionSpace& space,
                         std::uint32_t observation_size) {
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(path);
  } catch (const c10::Error&) {
    throw std::invalid_argument(fmt::format("{}: not a readable policy file", path));
  }
  const auto text = [&](const char* key) {
    c10::IValue v;
    if (!archive.try_read(key, v) || !v.isString())
      throw std::invalid_argument(fmt::format("{}: not an {} file (no '{}')", path, kFormat, key));
    return v.toStringRef();
  };
  const auto ints = [&](const char* key) {
    torch::Tensor t;
    if (!archive.try_read(key, t))
      throw std::invalid_argument(fmt::format("{}: not an {} file (no '{}')", path, kFormat, key));
    return int_vector(t);
  };
  if (text("format") != kFormat)
    throw std::invalid_argument(fmt::format("{}: format '{}', expected {}", path, text("format"), kFormat));
  const auto shape = ints("shape");
  const auto persistence = ints("persistence");
  if (shape.size() != 2 || shape[0] != observation_size || shape[1] != space.width() ||
      persistence != persistence_of(space))
    throw std::invalid_argument(fmt::format(
        "{}: a policy for observations of {} numbers, actions of {}, persistence {}; the task has "
        "{}, {} and {}",
        path, shape.empty() ? 0 : shape[0], shape.size() < 2 ? 0 : shape[1],
        fmt::join(persistence, ","), observation_size, space.width(),
        fmt::join(persistence_of(space), ",")));
  AgentOptions options;
  options.hidden = ints("hidden");
  try {
    options.std = parse_std(text("std"));
    const auto algorithm = parse_algorithm(text("algorithm"));
    LoadedPolicy loaded;
    loaded.agent = std::make_shared<Agent>(space, layout_for(algorithm, space, observation_size), options);
    torch::serialize::InputArchive actor;
    archive.read("actor", actor);
    loaded.agent->actor()->load(actor);
    const auto origin = ints("origin");
    if (origin.size() != 3) throw std::invalid_argument("origin");
    loaded.info = {text("task"), static_cast<std::uint64_t>(origin[0]),
                   static_cast<std::uint64_t>(origin[1]), static_cast<std::uint64_t>(origin[2])};
    return loaded;
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(fmt::format("{}: {}", path, e.what()));
  } catch (const c10::Error& e) {
    throw std::invalid_argument(fmt::format("{}: {}", path, e.what_without_backtrace()));
  }
}

}  // namespace apsolve::apac

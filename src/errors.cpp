#include "apsolve/errors.hpp"

#include <cstdint>

#include <fmt/format.h>

namespace apsolve {

std::string format_bytes(std::uint64_t bytes) {
  if (bytes == UINT64_MAX) return "more than 16 EiB";
  const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  double v = static_cast<double>(bytes);
  int u = 0;
  while (v >= 1024.0 && u < 6) v /= 1024.0, ++u;
  return u == 0 ? fmt::format("{} B", bytes) : fmt::format("{:.2f} {}", v, units[u]);
}

InputError::InputError(std::string file, std::string pointer, std::string problem)
    : std::runtime_error(fmt::format("{}: at {}: {}", file, pointer.empty() ? "/" : pointer,
                                     problem)),
      file_(std::move(file)), pointer_(std::move(pointer)), problem_(std::move(problem)) {}

ResourceError::ResourceError(std::string what, std::uint64_t needed, std::uint64_t allowed)
    : std::runtime_error(fmt::format("{} would need {} but the memory limit is {}", what,
                                     format_bytes(needed), format_bytes(allowed))),
      needed_(needed), allowed_(allowed) {}

std::string pointer_token(const std::string& token) {
  std::string out;
  out.reserve(token.size());
  for (char c : token) {
    if (c == '~') out += "~0";
    else if (c == '/') out += "~1";
    else out += c;
  }
  return out;
}

}  // namespace apsolve

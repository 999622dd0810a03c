#include "apsolve/errors.hpp"

#include <fmt/format.h>

#include "apsolve/limits.hpp"

namespace apsolve {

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

// Error types shared by loaders, solvers and tools. Each maps to one exit status.
#pragma once
#include <cstdint>
#include <stdexcept>
#include <string>

namespace apsolve {

// Bad input: a file that breaks the fa-mdp/1 or ap-solution/1 rules. Exit status 2.
class InputError : public std::runtime_error {
public:
  InputError(std::string file, std::string pointer, std::string problem);
  const std::string& file() const noexcept { return file_; }
  const std::string& pointer() const noexcept { return pointer_; }  // JSON Pointer (RFC 6901)
  const std::string& problem() const noexcept { return problem_; }

private:
  std::string file_, pointer_, problem_;
};

// A size or memory limit that would be exceeded; raised before anything large is allocated.
class ResourceError : public std::runtime_error {
public:
  ResourceError(std::string what, std::uint64_t bytes_needed, std::uint64_t bytes_allowed);
  explicit ResourceError(const std::string& message)  // a limit that is not about bytes
      : std::runtime_error(message), needed_(0), allowed_(0) {}
  std::uint64_t bytes_needed() const noexcept { return needed_; }
  std::uint64_t bytes_allowed() const noexcept { return allowed_; }

private:
  std::uint64_t needed_, allowed_;
};

// A wait or a write abandoned because SIGINT/SIGTERM/SIGHUP set the stop flag; the tools
// exit 128 + the signal. Whatever was being written has been removed.
class Interrupted : public std::runtime_error {
public:
  Interrupted() : std::runtime_error("interrupted") {}
};

// "1.50 GiB"-style rendering of a size, for messages.
std::string format_bytes(std::uint64_t bytes);

// Escapes one reference token for a JSON Pointer ("~" -> "~0", "/" -> "~1").
std::string pointer_token(const std::string& token);

}  // namespace apsolve

// Internal to src/format: a file written through a temporary in the same directory and renamed
// onto its target only by commit() (docs/formats.md, "Atomic writes"). Destroyed uncommitted,
// it removes the temporary, so a failed or interrupted write never leaves a partial target.
#pragma once
#include <cstddef>
#include <cstdint>
#include <filesystem>

namespace apsolve::format_detail {

class AtomicFile {
public:
  explicit AtomicFile(std::filesystem::path target);
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  ~AtomicFile();

  void write(const void* data, std::size_t n);                      // appends
  void write_at(std::uint64_t offset, const void* data, std::size_t n);  // overwrites
  std::uint64_t size() const { return size_; }
  void commit();  // fsync, rename onto the target, sync the directory

private:
  [[noreturn]] void abandon(const char* what, int err);
  std::filesystem::path target_, temp_;
  int fd_ = -1;
  std::uint64_t size_ = 0;
};

}  // namespace apsolve::format_detail

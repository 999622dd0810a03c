#include "atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <stdexcept>

#include <fmt/format.h>

namespace apsolve::format_detail {

namespace fs = std::filesystem;

namespace {
[[noreturn]] void io_failure(const std::string& what, const fs::path& path, int err) {
  throw std::runtime_error(fmt::format("cannot {} {}: {}", what, path.string(), std::strerror(err)));
}
fs::path directory_of(const fs::path& path) {
  return path.has_parent_path() ? path.parent_path() : fs::path(".");
}
}  // namespace

AtomicFile::AtomicFile(fs::path target) : target_(std::move(target)) {
  if (target_.filename().empty())
    throw std::runtime_error("cannot write " + target_.string() + ": not a file name");
  // O_EXCL on a fresh name instead of mkstemp: the file gets 0666 & ~umask like any other.
  static std::atomic<std::uint64_t> counter{0};
  for (int attempt = 0; fd_ < 0; ++attempt) {
    const auto stamp = std::chrono::steady_clock::now().time_since_epoch().count();
    temp_ = directory_of(target_) / fmt::format(".{}.tmp.{}.{}.{}", target_.filename().string(),
                                                ::getpid(), counter.fetch_add(1), stamp & 0xFFFFFF);
    fd_ = ::open(temp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd_ < 0 && (errno != EEXIST || attempt > 100))
      io_failure("create a temporary file for", target_, errno);
  }
}

AtomicFile::~AtomicFile() {
  if (fd_ >= 0) {
    ::close(fd_);
    ::unlink(temp_.c_str());
  }
}

void AtomicFile::abandon(const char* what, int err) {
  ::close(fd_);
  fd_ = -1;
  ::unlink(temp_.c_str());
  io_failure(what, target_, err);
}

void AtomicFile::write_at(std::uint64_t offset, const void* data, std::size_t n) {
  const char* p = static_cast<const char*>(data);
  for (std::size_t done = 0; done < n;) {
    const ssize_t w = ::pwrite(fd_, p + done, n - done, static_cast<off_t>(offset + done));
    if (w < 0 && errno == EINTR) continue;
    if (w < 0) abandon("write", errno);
    done += static_cast<std::size_t>(w);
  }
  if (offset + n > size_) size_ = offset + n;
}

void AtomicFile::write(const void* data, std::size_t n) { write_at(size_, data, n); }

void AtomicFile::commit() {
  if (::fsync(fd_) != 0) abandon("flush", errno);
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(temp_.c_str());
    io_failure("close", target_, err);
  }
  if (::rename(temp_.c_str(), target_.c_str()) != 0) {
    const int err = errno;
    ::unlink(temp_.c_str());
    io_failure("rename the temporary file onto", target_, err);
  }
  // Make the rename itself durable; a failure here no longer endangers the file's contents.
  if (const int dfd = ::open(directory_of(target_).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
      dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

}  // namespace apsolve::format_detail

#include "apsolve/output_file.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <system_error>

#include <fmt/format.h>

#include "apsolve/errors.hpp"

namespace apsolve {

namespace fs = std::filesystem;

namespace {

constexpr std::size_t kChunk = 1 << 20;  // the stop flag is polled between chunks
constexpr int kMaxLinks = 40;            // as the kernel's ELOOP limit

[[noreturn]] void io_error(const std::string& what, const std::string& name, int err) {
  throw std::runtime_error(fmt::format("cannot {} {}: {}", what, name, std::strerror(err)));
}

// "/dev/stdout", "/dev/fd/N", "/proc/self/fd/N", "/proc/<our pid>/fd/N": a descriptor this
// process holds (bash's >(...) hands over /dev/fd/63). -1 when the path is none of these.
int descriptor_path(const std::string& p) {
  if (p == "/dev/stdout") return 1;
  if (p == "/dev/stderr") return 2;
  std::string rest;
  for (const std::string& prefix : {std::string("/dev/fd/"), std::string("/proc/self/fd/"),
                                   fmt::format("/proc/{}/fd/", ::getpid())})
    if (p.starts_with(prefix)) rest = p.substr(prefix.size());
  if (rest.empty() || rest.size() > 9 || rest.find_first_not_of("0123456789") != std::string::npos)
    return -1;
  return std::stoi(rest);
}

struct Resolved {
  fs::path path;     // the final node (symlinks followed)
  int descriptor = -1;
  bool exists = false;
  struct stat st {};
};

Resolved resolve(const fs::path& named) {
  Resolved r;
  r.path = named;
  for (int links = 0;; ++links) {
    if (r.descriptor = descriptor_path(r.path.string()); r.descriptor >= 0) return r;
    if (::lstat(r.path.c_str(), &r.st) != 0) {
      if (errno != ENOENT) io_error("examine", named.string(), errno);
      return r;  // missing: created beside its (possibly dangling) link
    }
    if (!S_ISLNK(r.st.st_mode)) {
      r.exists = true;
      return r;
    }
    if (links == kMaxLinks) io_error("resolve", named.string(), ELOOP);
    std::string buf(4096, '\0');
    const ssize_t n = ::readlink(r.path.c_str(), buf.data(), buf.size());
    if (n < 0) io_error("read the link", named.string(), errno);
    const fs::path to(buf.substr(0, static_cast<std::size_t>(n)));
    r.path = to.is_absolute() ? to : r.path.parent_path() / to;
  }
}

// Removes temporaries of the same target left by a process that no longer exists (SIGKILL,
// power loss); a live writer's temporary is never touched.
void remove_stale(const fs::path& dir, const std::string& prefix) {
  DIR* d = ::opendir(dir.c_str());
  if (!d) return;
  while (const dirent* e = ::readdir(d)) {
    const std::string name = e->d_name;
    if (!name.starts_with(prefix)) continue;
    const std::string rest = name.substr(prefix.size());
    const auto dot = rest.find('.');
    if (dot == 0 || dot == std::string::npos) continue;
    const std::string pid = rest.substr(0, dot);
    if (pid.size() > 9 || pid.find_first_not_of("0123456789") != std::string::npos) continue;
    if (::kill(std::stoi(pid), 0) != 0 && errno == ESRCH) ::unlinkat(::dirfd(d), name.c_str(), 0);
  }
  ::closedir(d);
}

}  // namespace

OutputFile::OutputFile(const fs::path& path, OutputOptions options)
    : name_(path.string()), options_(options) {
  if (name_.empty()) throw std::runtime_error("cannot write an output with an empty file name");
  if (name_ == "-") {
    std::fflush(stdout);  // what was printed before comes first
    fd_ = ::dup(STDOUT_FILENO);
    if (fd_ < 0) io_error("write to", "standard output", errno);
    stdout_ = true;
    return;
  }
  Resolved r = resolve(path);
  target_ = r.path;
  if (r.descriptor >= 0) {
    fd_ = ::fcntl(r.descriptor, F_DUPFD_CLOEXEC, 3);
    if (fd_ < 0) io_error("write to", name_, errno);
    stdout_ = r.descriptor == STDOUT_FILENO;
    return;
  }
  if (r.exists && S_ISDIR(r.st.st_mode)) throw std::runtime_error(fmt::format("cannot write {}: is a directory", name_));
  if (r.exists && S_ISBLK(r.st.st_mode))
    throw std::runtime_error(fmt::format("cannot write {}: is a block device (refused)", name_));
  if (r.exists && !S_ISREG(r.st.st_mode)) {
    // FIFO, character device, socket: in place. Opening a FIFO waits for a reader; a signal
    // ends the wait (the tools' handlers do not restart system calls).
    for (;;) {
      fd_ = ::open(r.path.c_str(), O_WRONLY | O_CLOEXEC | O_NOCTTY);
      if (fd_ >= 0) break;
      if (errno != EINTR) io_error("open", name_, errno);
      check_stop();
    }
    return;
  }
  if (target_.filename().empty()) throw std::runtime_error(fmt::format("cannot write {}: not a file name", name_));
  const fs::path dir = target_.has_parent_path() ? target_.parent_path() : fs::path(".");
  if (r.exists) {
    // Replacing needs what writing in place would: permission on the file itself, and in a
    // sticky directory ownership of the file or the directory.
    if (::faccessat(AT_FDCWD, target_.c_str(), W_OK, AT_EACCESS) != 0) io_error("write", name_, errno);
    struct stat ds {};
    if (::stat(dir.c_str(), &ds) == 0 && (ds.st_mode & S_ISVTX) && ::geteuid() != 0 &&
        r.st.st_uid != ::geteuid() && ds.st_uid != ::geteuid())
      io_error("replace", name_, EPERM);
  }
  // At most 64 bytes of the name, so that a 255-byte name still gets a temporary.
  const std::string base = target_.filename().string();
  const std::string prefix = "." + base.substr(0, 64) + std::string(kTempMarker);
  remove_stale(dir, prefix);
  static std::atomic<unsigned> counter{0};
  for (int attempt = 0; fd_ < 0; ++attempt) {
    temp_ = dir / fmt::format("{}{}.{}", prefix, ::getpid(), counter.fetch_add(1));
    fd_ = ::open(temp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, r.exists ? 0600 : 0666);
    if (fd_ < 0 && (errno != EEXIST || attempt > 100)) {
      const int err = errno;
      temp_.clear();
      io_error("create a temporary file for", name_, err);
    }
  }
  if (r.exists) {
    // The replacement keeps the target's owner (when allowed) and mode.
    if (::fchown(fd_, r.st.st_uid, r.st.st_gid) != 0) { /* not ours to give away: keep ours */ }
    if (::fchmod(fd_, r.st.st_mode & 07777) != 0) fail("set the mode of the temporary for", errno);
  }
}

OutputFile::~OutputFile() {
  if (fd_ >= 0) ::close(fd_);
  if (!committed_ && !temp_.empty()) ::unlink(temp_.c_str());
}

void OutputFile::check_stop() {
  if (options_.stop && options_.stop->load()) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
    if (!temp_.empty()) ::unlink(temp_.c_str());
    temp_.clear();
    throw Interrupted();
  }
}

void OutputFile::fail(const char* what, int err) {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  if (!temp_.empty()) ::unlink(temp_.c_str());
  temp_.clear();
  if (err == EPIPE && stdout_) throw std::system_error(EPIPE, std::generic_category(), "standard output");
  io_error(what, stdout_ && name_ == "-" ? "standard output" : name_, err);
}

void OutputFile::write(std::string_view bytes) {
  while (!bytes.empty()) {
    check_stop();
    const ssize_t n = ::write(fd_, bytes.data(), std::min(bytes.size(), kChunk));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) fail("write", errno);
    if (n == 0) fail("write", EIO);
    bytes.remove_prefix(static_cast<std::size_t>(n));
  }
}

void OutputFile::write_at(std::uint64_t offset, std::string_view bytes) {
  if (temp_.empty()) throw std::logic_error("OutputFile::write_at needs a regular temporary");
  while (!bytes.empty()) {
    check_stop();
    const ssize_t n = ::pwrite(fd_, bytes.data(), std::min(bytes.size(), kChunk),
                               static_cast<off_t>(offset));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) fail("write", errno);
    if (n == 0) fail("write", EIO);
    bytes.remove_prefix(static_cast<std::size_t>(n));
    offset += static_cast<std::uint64_t>(n);
  }
}

void OutputFile::commit() {
  check_stop();
  struct stat st {};
  const bool regular = ::fstat(fd_, &st) == 0 && S_ISREG(st.st_mode);
  if (regular && ::fsync(fd_) != 0 && !(temp_.empty() && (errno == EINVAL || errno == EROFS)))
    fail("flush", errno);
  check_stop();
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) {
    const int err = errno;
    fail("close", err);
  }
  if (temp_.empty()) {
    committed_ = true;
    return;
  }
  if (::rename(temp_.c_str(), target_.c_str()) != 0) fail("rename the temporary file onto", errno);
  committed_ = true;
  // Make the rename itself durable; a failure here no longer endangers the contents.
  const fs::path dir = target_.has_parent_path() ? target_.parent_path() : fs::path(".");
  if (const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC); dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

std::string output_identity(const fs::path& path) {
  struct stat st {};
  const bool found = path == "-" ? ::fstat(STDOUT_FILENO, &st) == 0 : ::stat(path.c_str(), &st) == 0;
  if (found) {
    if (S_ISCHR(st.st_mode)) return "";  // /dev/null, a terminal: two writers do no harm
    return fmt::format("node {}:{}", st.st_dev, st.st_ino);
  }
  std::error_code ec;
  const fs::path full = fs::weakly_canonical(path, ec);
  return "path " + (ec ? fs::absolute(path, ec) : full).string();
}

}  // namespace apsolve

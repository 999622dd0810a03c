// Every file a tool writes goes through OutputFile (docs/reliability.md, "Output files"):
// the named node is resolved first and never replaced by a node of another type.
//   - missing or a regular file: a temporary `.NAME.apsolve-tmp.PID.N` beside it, fsync,
//     rename over it (the target's mode kept); a symlink is followed and its target replaced,
//     the link stays;
//   - FIFO, character device, socket, "-" (stdout), /dev/stdout, /dev/fd/N: written in place;
//   - a directory or a block device: an error naming it.
// Every write, fsync and close is checked; failures throw std::runtime_error naming the file
// (exit 3), a reader gone from stdout throws std::system_error(EPIPE) (the quiet exit).
#pragma once
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace apsolve {

struct OutputOptions {
  // Polled between chunks: once set the temporary is removed and Interrupted is thrown.
  const std::atomic<bool>* stop = nullptr;
};

class OutputFile {
public:
  OutputFile(const std::filesystem::path& path, OutputOptions options = {});
  ~OutputFile();  // uncommitted: the temporary is removed, the target left as it was
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  void write(std::string_view bytes);
  // Only where replaces() (a regular temporary): writes at `offset`, the position unmoved.
  void write_at(std::uint64_t offset, std::string_view bytes);
  void commit();  // flush and close; a replaced target is renamed into place only now

  bool replaces() const { return !temp_.empty(); }  // atomic replacement, not in place
  bool is_stdout() const { return stdout_; }

private:
  void fail(const char* what, int err);  // removes the temporary, throws
  void check_stop();

  std::string name_;               // as the user gave it, for messages
  std::filesystem::path target_;   // the node written (symlinks resolved)
  std::filesystem::path temp_;     // empty when written in place
  OutputOptions options_;
  int fd_ = -1;
  bool stdout_ = false, committed_ = false;
};

// The prefix temporaries carry; docs/reliability.md says how stale ones are recognised.
inline constexpr std::string_view kTempMarker = ".apsolve-tmp.";

// Resolves `path` as OutputFile would and reports the node it names ("-" names stdout);
// two outputs, or an input and an output, clash when these are equal.
std::string output_identity(const std::filesystem::path& path);

}  // namespace apsolve

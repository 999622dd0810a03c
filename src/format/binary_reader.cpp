// Validating reader of the binary container. The header and table are checked against the
// file's real size before anything is allocated; the arrays are then read once, in file
// order, in chunks that are checksummed and checked as they arrive. A content error found in
// an array is held until the array's checksum is known: a damaged file is reported as
// damaged, not as whatever its damage happens to look like. A range of states (BinaryModelFile)
// goes through the same checks on its parts of the arrays, by global index.
#include <fcntl.h>
#include <setjmp.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <vector>

#include <fmt/format.h>

#include "apsolve/big_memory.hpp"
#include "apsolve/errors.hpp"
#include "apsolve/format.hpp"
#include "apsolve/limits.hpp"
#include "apsolve/model_checks.hpp"
#include "binary_container.hpp"
#include "checksum.hpp"

namespace apsolve {

namespace {

using namespace format_detail;

constexpr std::size_t kChunk = 1u << 20;  // what the mapping holds resident at a time

// A mapped file cut short under the reader makes the next touch of a page past its new end
// raise SIGBUS. Every read of the mapping is one copy out of it under this guard: the fault
// jumps back to the copy, which reports failure. The handler is installed once, on the first
// mapped read, and passes a fault outside a guarded copy to the previous disposition (the
// default's core dump, Python's faulthandler, MPI's reporter).
namespace mapped {
// Set only around a copy out of a mapping. volatile, and fenced below: memcpy is known not to
// read it, so the compiler would otherwise drop the store before the copy.
thread_local sigjmp_buf* volatile t_guard = nullptr;
struct sigaction g_previous {};

void on_sigbus(int sig, siginfo_t* info, void* context) {
  if (sigjmp_buf* jump = t_guard) siglongjmp(*jump, 1);
  if (g_previous.sa_flags & SA_SIGINFO) {
    if (g_previous.sa_sigaction) g_previous.sa_sigaction(sig, info, context);
    return;
  }
  if (g_previous.sa_handler != SIG_DFL && g_previous.sa_handler != SIG_IGN) {
    g_previous.sa_handler(sig);
    return;
  }
  // The default: restored, the faulting access runs again and ends the process as before.
  struct sigaction dfl {};
  dfl.sa_handler = SIG_DFL;
  sigemptyset(&dfl.sa_mask);
  ::sigaction(SIGBUS, &dfl, nullptr);
}

void install() {
  static std::once_flag once;
  std::call_once(once, [] {
    struct sigaction sa {};
    sa.sa_sigaction = on_sigbus;
    sa.sa_flags = SA_SIGINFO;
    sigemptyset(&sa.sa_mask);
    ::sigaction(SIGBUS, &sa, &g_previous);
  });
}

// memcpy from a mapping; false when a page of it is gone (SIGBUS).
bool copy(void* dst, const void* src, std::size_t n) {
  sigjmp_buf jump;
  if (sigsetjmp(jump, 1) != 0) {  // 1: the signal mask is restored on the jump back
    t_guard = nullptr;
    return false;
  }
  t_guard = &jump;
  std::atomic_signal_fence(std::memory_order_seq_cst);
  std::memcpy(dst, src, n);
  std::atomic_signal_fence(std::memory_order_seq_cst);
  t_guard = nullptr;
  return true;
}
}  // namespace mapped

// Where the bytes come from: memory, a mapping, or plain reads.
class Source {
public:
  virtual ~Source() = default;
  virtual std::uint64_t size() const = 0;
  // Copies [offset, offset + n); false when the bytes are not there (the file shrank).
  virtual bool read(std::uint64_t offset, void* dst, std::size_t n) = 0;
  // Whether the file is no longer what was opened (size or modification time): any failure
  // is then reported as that, not as whatever the half-changed bytes look like.
  virtual std::string changed() const { return {}; }
};

class MemorySource final : public Source {
public:
  explicit MemorySource(std::string_view bytes) : bytes_(bytes) {}
  std::uint64_t size() const override { return bytes_.size(); }
  bool read(std::uint64_t offset, void* dst, std::size_t n) override {
    if (offset + n > bytes_.size()) return false;
    std::memcpy(dst, bytes_.data() + offset, n);
    return true;
  }

private:
  std::string_view bytes_;
};

class FileSource final : public Source {
public:
  FileSource(const std::filesystem::path& path, bool map) : name_(path.string()) {
    fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd_ < 0) throw InputError(name_, "", fmt::format("cannot open the file: {}", std::strerror(errno)));
    struct stat st {};
    if (::fstat(fd_, &st) != 0 || !S_ISREG(st.st_mode)) {
      ::close(fd_);
      throw InputError(name_, "", S_ISDIR(st.st_mode) ? "is a directory, not a file"
                                                      : "a binary container must be a regular file");
    }
    size_ = static_cast<std::uint64_t>(st.st_size);
    mtime_ = st.st_mtim;
    if (map && size_ > 0) {
      mapped::install();
      void* p = ::mmap(nullptr, size_, PROT_READ, MAP_SHARED, fd_, 0);
      if (p != MAP_FAILED) {  // refused (some file systems): plain reads below
        map_ = static_cast<const char*>(p);
        ::madvise(p, size_, MADV_SEQUENTIAL);
      }
    }
  }
  ~FileSource() override {
    if (map_) ::munmap(const_cast<char*>(map_), size_);
    ::close(fd_);
  }
  std::uint64_t size() const override { return size_; }
  bool read(std::uint64_t offset, void* dst, std::size_t n) override {
    if (offset + n > size_) return false;
    static const std::uint64_t page = static_cast<std::uint64_t>(::sysconf(_SC_PAGESIZE));
    const std::uint64_t lo = offset / page * page, hi = (offset + n) / page * page;
    if (map_) {
      if (!mapped::copy(dst, map_ + offset, n)) return false;
      // The copy is what stays: drop the mapped pages so resident memory is the model alone.
      if (hi > lo) ::madvise(const_cast<char*>(map_) + lo, hi - lo, MADV_DONTNEED);
      drop_cached(lo, hi);
      return true;
    }
    auto* out = static_cast<char*>(dst);
    for (std::size_t done = 0; done < n;) {
      const ssize_t r = ::pread(fd_, out + done, n - done, static_cast<off_t>(offset + done));
      if (r < 0 && errno == EINTR) continue;
      if (r < 0) throw InputError(name_, "", fmt::format("cannot read the file: {}", std::strerror(errno)));
      if (r == 0) return false;
      done += static_cast<std::size_t>(r);
    }
    drop_cached(lo, hi);
    return true;
  }
  std::string changed() const override {
    struct stat st {};
    if (::fstat(fd_, &st) != 0) return {};
    const auto now = static_cast<std::uint64_t>(st.st_size);
    if (now != size_) return fmt::format("the file changed while it was read (it had {} bytes, now {})", size_, now);
    if (st.st_mtim.tv_sec != mtime_.tv_sec || st.st_mtim.tv_nsec != mtime_.tv_nsec)
      return "the file changed while it was read (it was modified)";
    return {};
  }

private:
  // A big file's page cache would fill the memory beside the model it was copied into (a
  // 13 GB file beside a 12 GiB model on 24 GiB), and reclaiming it page by page later leaves
  // the memory too fragmented for the solver's huge pages (bench/results/ladder.md, run 11):
  // drop the pages of [lo, hi) once copied. Small files keep their cache (a re-read is cheap,
  // and dropping freshly written pages would start their writeback).
  void drop_cached(std::uint64_t lo, std::uint64_t hi) const {
    if (size_ >= kDropCacheBytes && hi > lo)
      ::posix_fadvise(fd_, static_cast<off_t>(lo), static_cast<off_t>(hi - lo), POSIX_FADV_DONTNEED);
  }
  static constexpr std::uint64_t kDropCacheBytes = std::uint64_t{256} << 20;

  std::string name_;
  int fd_ = -1;
  std::uint64_t size_ = 0;
  struct timespec mtime_ {};
  const char* map_ = nullptr;
};

template <class T>
T get(const char* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

class BinaryReader {
public:
  BinaryReader(Source& src, std::string file, const LoadOptions& options)
      : src_(src), file_(std::move(file)), options_(options) {}
  Model read();
  // The header, the table and meta: the header model (no arrays) in m_. The memory limit
  // covers the names and, with `whole`, every array (a range counts its own when read).
  void open(bool whole);
  const Model& header() const { return m_; }
  std::uint64_t entries() const { return nnz_; }
  ModelRows read_rows(std::uint32_t first, std::uint32_t count);
  void check_whole_arrays();

private:
  [[noreturn]] void fail(const std::string& pointer, const std::string& problem) const {
    if (std::string changed = src_.changed(); !changed.empty()) throw InputError(file_, "", changed);
    throw InputError(file_, pointer, problem);
  }
  void defer(std::string pointer, std::string problem) {
    if (!deferred_) deferred_.emplace(std::move(pointer), std::move(problem));
  }
  static std::string at(std::uint32_t i, const char* field) {
    return fmt::format("/sections/{}/{}", kSectionSpecs[i].name, field);
  }
  void read_header();
  void check_counts();
  template <class T, class Check>
  void read_array(std::uint32_t i, T* dst, Check&& check);
  template <class T, class Check>
  void read_range(std::uint32_t i, std::uint64_t k0, std::uint64_t k1, T* dst, Check&& check);
  void check_groups(const std::uint64_t* gs, std::uint64_t s0, std::uint64_t s1);
  void check_offsets(std::uint64_t r0, std::uint64_t r1);
  void check_columns(std::uint64_t j0, std::uint64_t j1);
  void check_values(std::uint64_t j0, std::uint64_t j1);
  // reward[r - base] for rows r0..r1-1, initial[s - base] for states s0..s1-1.
  void check_rewards(const double* reward, std::uint64_t base, std::uint64_t r0, std::uint64_t r1);
  void check_initial(const double* initial, std::uint64_t base, std::uint64_t s0, std::uint64_t s1, double* sum);
  void close_row();
  // The mask (section `available`) of rows r0..r1-1 into avail_, and each state's one available row.
  void read_mask(std::uint64_t r0, std::uint64_t r1, bool whole);
  bool available(std::uint64_t r) const { return avail_.empty() || avail_[r - avail_base_]; }
  // The arrays the checks read, by global index: rows rs_base_.., entries entry_base_..
  std::uint64_t rs(std::uint64_t r) const { return rs_[r - rs_base_]; }
  std::uint32_t col(std::uint64_t j) const { return col_[j - entry_base_]; }
  std::string entry(std::uint64_t j) const {
    return fmt::format("/rows/{}/entries/{}", row_, j - rs(row_));
  }

  Source& src_;
  std::string file_;
  LoadOptions options_;
  SectionEntry sec_[kSections];
  std::uint32_t sections_ = kSections;  // of the file's version
  std::vector<bool> avail_;             // rows avail_base_.. ; empty: no mask
  std::uint64_t avail_base_ = 0;
  Model m_;
  std::uint64_t S_ = 0, A_ = 0, pairs_ = 0, nnz_ = 0;
  std::uint64_t names_bytes_ = 0;  // the header's state names, held with every range
  std::optional<std::pair<std::string, std::string>> deferred_;
  const std::uint64_t* rs_ = nullptr;
  const std::uint32_t* col_ = nullptr;
  const double* val_ = nullptr;
  std::uint64_t rs_base_ = 0, entry_base_ = 0;
  std::uint64_t row_ = 0;  // cursor of the column and value checks
  double sum_ = 0.0;
};

void BinaryReader::read_header() {
  const std::uint64_t size = src_.size();
  char h[kHeaderBytes];
  const std::size_t got = static_cast<std::size_t>(std::min<std::uint64_t>(size, kHeaderBytes));
  if (!src_.read(0, h, got)) fail("/header", "cannot read the header");
  if (got < sizeof kMagic || std::memcmp(h, kMagic, sizeof kMagic) != 0) {
    if (got >= sizeof kMagic || (got > 0 && std::memcmp(h, kMagic, got) != 0))
      fail("/header/magic", "not an fa-mdp binary container (wrong magic number; models in JSON, "
                            "CBOR or MessagePack need the ending .json, .cbor or .msgpack)");
  }
  if (got < header_bytes(sections_of(1)))
    fail("/header", fmt::format("the file is truncated: {} bytes, shorter than the {}-byte header",
                                size, header_bytes(sections_of(1))));
  const auto bom = get<std::uint32_t>(h + 8);
  if (bom == __builtin_bswap32(kByteOrderMark))
    fail("/header/byte_order", "the file is big-endian; the container is little-endian");
  if (bom != kByteOrderMark)
    fail("/header/byte_order", fmt::format("byte-order mark 0x{:08x} instead of 0x{:08x}", bom,
                                           kByteOrderMark));
  const auto version = get<std::uint32_t>(h + 12);
  if (version != 1 && version != kVersion)
    fail("/header/version", fmt::format("version {} is not supported (this apsolve reads versions 1 and {})",
                                        version, kVersion));
  sections_ = sections_of(version);
  const std::uint64_t head = header_bytes(sections_), checked = header_checksum_offset(sections_);
  if (got < head)
    fail("/header", fmt::format("the file is truncated: {} bytes, shorter than the {}-byte header of version {}",
                                size, head, version));
  const auto stored = get<std::uint64_t>(h + checked);
  if (const auto computed = xxh64(h, checked); stored != computed)
    fail("/header/checksum", fmt::format("checksum mismatch (stored {:016x}, computed {:016x}): "
                                         "the header is damaged", stored, computed));
  const auto declared = get<std::uint64_t>(h + 16);
  if (declared > size)
    fail("/header/file_size", fmt::format("the file is truncated: the header declares {} bytes, "
                                          "the file has {}", declared, size));
  if (declared < size)
    fail("/header/file_size", fmt::format("the file has {} bytes, {} more than the header declares",
                                          size, size - declared));
  if (const auto n = get<std::uint32_t>(h + 24); n != sections_)
    fail("/header/section_count", fmt::format("{} sections instead of {}", n, sections_));
  std::uint64_t end = head;
  const char* end_name = "the header";
  for (std::uint32_t i = 0; i < sections_; ++i) {
    const char* e = h + kTableOffset + i * kEntryBytes;
    SectionEntry& s = sec_[i];
    s = {get<std::uint32_t>(e), get<std::uint32_t>(e + 4), get<std::uint64_t>(e + 8),
         get<std::uint64_t>(e + 16), get<std::uint64_t>(e + 24)};
    const SectionSpec& spec = kSectionSpecs[i];
    if (s.id != i + 1)
      fail(fmt::format("/sections/{}/id", i),
           fmt::format("section {} must be {} (id {}), got id {}", i, spec.name, i + 1, s.id));
    if (s.element_bytes != spec.element_bytes)
      fail(at(i, "element_bytes"), fmt::format("{} elements have {} bytes, not {}", spec.name,
                                               spec.element_bytes, s.element_bytes));
    if (s.offset % kAlign != 0)
      fail(at(i, "offset"), fmt::format("offset {} is not a multiple of {}", s.offset, kAlign));
    if (s.offset < end)
      fail(at(i, "offset"), fmt::format("the array at byte {} overlaps {}, which ends at byte {}",
                                        s.offset, end_name, end));
    const std::uint64_t bytes = mul_sat(s.count, s.element_bytes);
    if (add_sat(s.offset, bytes) > size)
      fail(at(i, "count"), fmt::format("{} elements of {} bytes at byte {} run past the end of the "
                                       "file ({} bytes)", s.count, s.element_bytes, s.offset, size));
    end = s.offset + bytes;
    end_name = spec.name;
  }
}

void BinaryReader::check_counts() {
  auto need = [&](std::uint32_t i, std::uint64_t want, const std::string& why) {
    if (sec_[i].count != want)
      fail(at(i, "count"), fmt::format("{} entries, but {} need {}", sec_[i].count, why, want));
  };
  need(1, S_ + 1, fmt::format("the model's {} states", S_));
  need(2, pairs_ + 1, fmt::format("its {} (state, action) pairs", pairs_));
  need(4, sec_[3].count, fmt::format("the {} columns", sec_[3].count));
  need(5, pairs_, fmt::format("its {} (state, action) pairs", pairs_));
  need(6, S_, fmt::format("the model's {} states", S_));
  if (sections_ > kAvailable) need(kAvailable, mask_words(pairs_), fmt::format("one bit for each of its {} pairs", pairs_));
}

void BinaryReader::read_mask(std::uint64_t r0, std::uint64_t r1, bool whole) {
  avail_.clear(), avail_base_ = r0;
  if (sections_ <= kAvailable) return;
  const std::uint64_t w0 = r0 / 64, w1 = mask_words(r1);
  std::vector<std::uint64_t> words(w1 - w0);
  auto none = [](std::uint64_t, std::uint64_t) {};
  if (whole) read_array(kAvailable, words.data(), none);
  else read_range(kAvailable, w0, w1, words.data(), none);
  avail_.resize(r1 - r0);
  for (std::uint64_t r = r0; r < r1; ++r) avail_[r - r0] = (words[r / 64 - w0] >> (r % 64)) & 1;
  for (std::uint64_t s = r0 / A_; s < r1 / A_; ++s) {
    bool any = false;
    for (std::uint64_t r = s * A_; r < (s + 1) * A_ && !any; ++r) any = available(r);
    if (!any) fail(fmt::format("/available/{}", s), fmt::format("state {} has no available joint action", s));
  }
}

template <class T, class Check>
void BinaryReader::read_array(std::uint32_t i, T* dst, Check&& check) {
  const SectionEntry& s = sec_[i];
  Xxh64 h;
  auto* out = reinterpret_cast<char*>(dst);
  const std::uint64_t bytes = s.count * sizeof(T);
  for (std::uint64_t off = 0; off < bytes; off += kChunk) {
    const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(kChunk, bytes - off));
    if (!src_.read(s.offset + off, out + off, n))
      fail(fmt::format("/sections/{}", kSectionSpecs[i].name), "the file ended early (it shrank while read)");
    h.update(out + off, n);
    check(off / sizeof(T), (off + n) / sizeof(T));
  }
  if (const std::uint64_t computed = h.digest(); computed != s.checksum)
    fail(at(i, "checksum"), fmt::format("checksum mismatch (stored {:016x}, computed {:016x}): "
                                        "the array is damaged", s.checksum, computed));
  if (deferred_) fail(deferred_->first, deferred_->second);
}

// Elements [k0, k1) of array i, checked as they arrive; no checksum (it covers the whole array).
template <class T, class Check>
void BinaryReader::read_range(std::uint32_t i, std::uint64_t k0, std::uint64_t k1, T* dst, Check&& check) {
  const std::uint64_t per = kChunk / sizeof(T);
  for (std::uint64_t k = k0; k < k1; k += per) {
    const std::uint64_t n = std::min(per, k1 - k);
    if (!src_.read(sec_[i].offset + k * sizeof(T), dst + (k - k0), static_cast<std::size_t>(n * sizeof(T))))
      fail(fmt::format("/sections/{}", kSectionSpecs[i].name), "the file ended early (it shrank while read)");
    check(k, k + n);
  }
  if (deferred_) fail(deferred_->first, deferred_->second);
}

void BinaryReader::check_groups(const std::uint64_t* gs, std::uint64_t s0, std::uint64_t s1) {
  for (std::uint64_t s = s0; s <= s1; ++s)
    if (gs[s - s0] != s * A_)
      fail(fmt::format("/group_start/{}", s),
           fmt::format("offset {}, expected {} x {} = {} (each state has one row per joint action)",
                       gs[s - s0], s, A_, s * A_));
}

// Offsets rs(r0) .. rs(r1); the whole array when r0 = 0 and r1 = pairs_.
void BinaryReader::check_offsets(std::uint64_t r0, std::uint64_t r1) {
  if (r0 == 0 && rs(0) != 0) fail("/row_start/0", fmt::format("the first offset must be 0, got {}", rs(0)));
  for (std::uint64_t r = r0; r < r1; ++r) {
    if (rs(r + 1) < rs(r))
      fail(fmt::format("/row_start/{}", r + 1),
           fmt::format("offsets must not decrease: {} after {}", rs(r + 1), rs(r)));
    if (!available(r)) {
      if (rs(r + 1) != rs(r)) fail(fmt::format("/rows/{}", r), "an unavailable pair's row must list no successor");
      continue;
    }
    if (rs(r + 1) == rs(r)) fail(fmt::format("/rows/{}", r), "the row lists no successor state");
  }
  if (r1 == pairs_ && rs(pairs_) != nnz_)
    fail(fmt::format("/row_start/{}", pairs_),
         fmt::format("the last offset {} must equal the number of entries ({})", rs(pairs_), nnz_));
  // Only a range can get here with an offset past the end: the whole array ends at nnz.
  if (rs(r1) > nnz_)
    fail(fmt::format("/row_start/{}", r1),
         fmt::format("offset {} is past the last entry (the file has {} entries)", rs(r1), nnz_));
}

void BinaryReader::check_columns(std::uint64_t j0, std::uint64_t j1) {
  for (std::uint64_t j = j0; j < j1 && !deferred_; ++j) {
    while (j >= rs(row_ + 1)) ++row_;
    const std::uint32_t c = col(j);
    if (c >= S_)
      defer(entry(j), fmt::format("column {} is out of range: the model has {} states (indices 0 "
                                  "to {})", c, S_, S_ - 1));
    else if (j > rs(row_) && c == col(j - 1))
      defer(entry(j), fmt::format("successor {} appears twice in this row (also entry {})", c,
                                  j - 1 - rs(row_)));
    else if (j > rs(row_) && c < col(j - 1))
      defer(entry(j), fmt::format("successors must be in increasing state order: {} after {}", c,
                                  col(j - 1)));
  }
}

void BinaryReader::close_row() {
  if (!available(row_)) return ++row_, void();  // empty: nothing to sum
  if (std::string problem = probability_sum_problem(sum_, "the probabilities"); !problem.empty())
    defer(fmt::format("/rows/{}", row_), std::move(problem));
  sum_ = 0.0;
  ++row_;
}

void BinaryReader::check_values(std::uint64_t j0, std::uint64_t j1) {
  for (std::uint64_t j = j0; j < j1 && !deferred_; ++j) {
    while (j >= rs(row_ + 1)) close_row();
    const double p = val_[j - entry_base_];
    if (std::string problem = probability_problem(p); !problem.empty()) defer(entry(j), std::move(problem));
    sum_ += p;
  }
}

void BinaryReader::check_rewards(const double* reward, std::uint64_t base, std::uint64_t r0, std::uint64_t r1) {
  for (std::uint64_t r = r0; r < r1 && !deferred_; ++r)
    if (std::string problem = finite_problem(reward[r - base], "a reward"); !problem.empty())
      defer(fmt::format("/rows/{}/reward", r), std::move(problem));
    else if (!available(r) && reward[r - base] != 0.0)
      defer(fmt::format("/rows/{}/reward", r), "an unavailable pair has reward 0");
}

void BinaryReader::check_initial(const double* initial, std::uint64_t base, std::uint64_t s0, std::uint64_t s1, double* sum) {
  for (std::uint64_t s = s0; s < s1 && !deferred_; ++s) {
    const double p = initial[s - base];
    if (std::string problem = probability_problem(p); !problem.empty()) defer(fmt::format("/initial/{}", s), std::move(problem));
    if (sum) *sum += p;
  }
}

void BinaryReader::open(bool whole) {
  read_header();
  // The meta document: the fa-mdp/1 top level without initial and transitions.
  const std::uint64_t limit = memory_limit_or_default(options_.memory_limit);
  check_memory(fmt::format("reading the header document of {}", file_), sec_[0].count, limit);
  std::string meta(sec_[0].count, '\0');
  read_array(0, meta.data(), [](std::uint64_t, std::uint64_t) {});
  const nlohmann::json doc = parse_document(meta, Encoding::json, file_, limit);
  // Other keys are allowed and ignored, as at the text formats' top level; these two would
  // be ignored while the arrays say otherwise.
  for (const char* key : {"initial", "transitions"})
    if (doc.is_object() && doc.contains(key))
      fail(fmt::format("/sections/meta/{}", key),
           fmt::format("\"{}\" does not belong in meta: the container holds it as arrays", key));
  nnz_ = sec_[3].count;
  std::uint64_t arrays = 0;
  if (whole) {
    // Sizes from the table are bounded by the file size already; these are the arrays'.
    for (std::uint32_t i = 1; i < sections_; ++i)
      arrays = add_sat(arrays, mul_sat(sec_[i].count, sec_[i].element_bytes));
  }
  m_ = model_header_from_json(doc, file_, options_, arrays);
  S_ = m_.num_states(), A_ = m_.num_actions(), pairs_ = S_ * A_;
  check_counts();
  for (const std::string& name : m_.states)
    names_bytes_ += sizeof(std::string) + (name.capacity() > 15 ? name.capacity() + 1 : 0);
}

Model BinaryReader::read() {
  open(true);
  TransitionMatrix::Arrays P;
  auto none = [](std::uint64_t, std::uint64_t) {};
  resize_big(P.group_start, S_ + 1, 0);
  read_array(1, P.group_start.data(), none);
  resize_big(P.row_start, pairs_ + 1, 0);
  read_array(2, P.row_start.data(), none);
  check_groups(P.group_start.data(), 0, S_);
  read_mask(0, pairs_, true);
  rs_ = P.row_start.data(), rs_base_ = 0;
  check_offsets(0, pairs_);
  resize_big(P.column, nnz_, 0);
  col_ = P.column.data(), entry_base_ = 0;
  row_ = 0;
  read_array(3, P.column.data(), [&](std::uint64_t a, std::uint64_t b) { check_columns(a, b); });
  resize_big(P.value, nnz_, 0);
  val_ = P.value.data();
  row_ = 0, sum_ = 0.0;
  read_array(4, P.value.data(), [&](std::uint64_t a, std::uint64_t b) {
    check_values(a, b);
    if (b == nnz_ && !deferred_) close_row();  // the last row ends with the array
  });
  m_.transitions = TransitionMatrix::from_checked_arrays(std::move(P));  // checked above, in chunks
  resize_big(m_.reward, pairs_, 0);
  read_array(5, m_.reward.data(), [&](std::uint64_t a, std::uint64_t b) { check_rewards(m_.reward.data(), 0, a, b); });
  resize_big(m_.initial, S_, 0);
  double sum = 0.0;
  read_array(6, m_.initial.data(), [&](std::uint64_t a, std::uint64_t b) { check_initial(m_.initial.data(), 0, a, b, &sum); });
  if (const std::string problem = probability_sum_problem(sum, "the initial probabilities"); !problem.empty())
    fail("/initial", problem);
  m_.available = std::move(avail_);
  return std::move(m_);
}

ModelRows BinaryReader::read_rows(std::uint32_t first, std::uint32_t count) {
  if (std::uint64_t{first} + count > S_)
    throw std::invalid_argument("read_rows: the range exceeds the model's states");
  const std::uint64_t s0 = first, s1 = s0 + count, r0 = s0 * A_, r1 = s1 * A_;
  const std::uint64_t limit = memory_limit_or_default(options_.memory_limit);
  const std::string what = fmt::format("reading {} states from state {} of {}", count, s0, file_);
  // The names, offsets, rewards and initial probabilities first; the entries once their
  // number is known.
  const std::uint64_t fixed = add_sat(names_bytes_, add_sat(mul_sat(r1 - r0, 16), mul_sat(count, 16)));
  check_memory(what, fixed, limit);
  ModelRows out;
  out.first = first, out.count = count;
  TransitionMatrix::Arrays P;
  resize_big(P.group_start, count + 1, 0);
  read_range(1, s0, s1 + 1, P.group_start.data(), [](std::uint64_t, std::uint64_t) {});
  check_groups(P.group_start.data(), s0, s1);
  resize_big(P.row_start, r1 - r0 + 1, 0);
  read_range(2, r0, r1 + 1, P.row_start.data(), [](std::uint64_t, std::uint64_t) {});
  read_mask(r0, r1, false);
  rs_ = P.row_start.data(), rs_base_ = r0;
  check_offsets(r0, r1);
  const std::uint64_t j0 = rs(r0), j1 = rs(r1);
  check_memory(what, add_sat(fixed, mul_sat(j1 - j0, 12)), limit);
  resize_big(P.column, j1 - j0, 0);
  col_ = P.column.data(), entry_base_ = j0;
  row_ = r0;
  read_range(3, j0, j1, P.column.data(), [&](std::uint64_t a, std::uint64_t b) { check_columns(a, b); });
  resize_big(P.value, j1 - j0, 0);
  val_ = P.value.data();
  row_ = r0, sum_ = 0.0;
  read_range(4, j0, j1, P.value.data(), [&](std::uint64_t a, std::uint64_t b) {
    check_values(a, b);
    if (b == j1 && !deferred_) close_row();  // the range's last row ends with it
  });
  resize_big(out.reward, r1 - r0, 0);
  read_range(5, r0, r1, out.reward.data(),
             [&](std::uint64_t a, std::uint64_t b) { check_rewards(out.reward.data(), r0, a, b); });
  resize_big(out.initial, count, 0);
  read_range(6, s0, s1, out.initial.data(),
             [&](std::uint64_t a, std::uint64_t b) { check_initial(out.initial.data(), s0, a, b, nullptr); });
  rs_ = nullptr, col_ = nullptr, val_ = nullptr;
  for (auto& g : P.group_start) g -= r0;
  for (auto& r : P.row_start) r -= j0;
  out.transitions = TransitionMatrix::from_checked_arrays(std::move(P));
  out.available = std::move(avail_);
  avail_.clear();
  return out;
}

// What no range can check: each array's checksum and the initial distribution's sum. The file
// passes through a chunk buffer, nothing is kept.
void BinaryReader::check_whole_arrays() {
  std::vector<char> buf(kChunk);
  double sum = 0.0;
  for (std::uint32_t i = 1; i < sections_; ++i) {
    const SectionEntry& s = sec_[i];
    Xxh64 h;
    const std::uint64_t bytes = s.count * s.element_bytes;
    for (std::uint64_t off = 0; off < bytes; off += kChunk) {
      const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(kChunk, bytes - off));
      if (!src_.read(s.offset + off, buf.data(), n))
        fail(fmt::format("/sections/{}", kSectionSpecs[i].name), "the file ended early (it shrank while read)");
      h.update(buf.data(), n);
      if (i == 6) {
        check_initial(reinterpret_cast<const double*>(buf.data()), off / 8, off / 8, (off + n) / 8, &sum);
      }
    }
    if (const std::uint64_t computed = h.digest(); computed != s.checksum)
      fail(at(i, "checksum"), fmt::format("checksum mismatch (stored {:016x}, computed {:016x}): "
                                          "the array is damaged", s.checksum, computed));
    if (deferred_) fail(deferred_->first, deferred_->second);
  }
  if (const std::string problem = probability_sum_problem(sum, "the initial probabilities"); !problem.empty())
    fail("/initial", problem);
}

}  // namespace

Model binary_model_from_bytes(std::string_view bytes, const std::string& file,
                              const LoadOptions& options) {
  MemorySource src(bytes);
  return BinaryReader(src, file, options).read();
}

Model load_binary_model(const std::filesystem::path& path, const LoadOptions& options) {
  FileSource src(path, options.map_file);
  return BinaryReader(src, path.string(), options).read();
}

struct BinaryModelFile::Impl {
  Impl(std::unique_ptr<Source> source, const std::string& file, const LoadOptions& options)
      : src(std::move(source)), reader(*src, file, options) {}
  std::unique_ptr<Source> src;
  BinaryReader reader;
};

BinaryModelFile::BinaryModelFile(const std::filesystem::path& path, const LoadOptions& options)
    : impl_(std::make_unique<Impl>(std::make_unique<FileSource>(path, options.map_file), path.string(), options)) {
  impl_->reader.open(false);
}
BinaryModelFile::BinaryModelFile(std::string_view bytes, const std::string& file, const LoadOptions& options)
    : impl_(std::make_unique<Impl>(std::make_unique<MemorySource>(bytes), file, options)) {
  impl_->reader.open(false);
}
BinaryModelFile::~BinaryModelFile() = default;
const Model& BinaryModelFile::header() const { return impl_->reader.header(); }
std::uint64_t BinaryModelFile::entries() const { return impl_->reader.entries(); }
ModelRows BinaryModelFile::read_rows(std::uint32_t first, std::uint32_t count) {
  return impl_->reader.read_rows(first, count);
}
void BinaryModelFile::check_whole_arrays() { impl_->reader.check_whole_arrays(); }

}  // namespace apsolve

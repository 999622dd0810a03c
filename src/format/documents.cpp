// Reading and writing whole documents: encoding by file ending, a SAX parse that catches
// what nlohmann's own DOM parser lets through (duplicate keys, unbounded nesting), and
// writes through OutputFile.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <vector>

#include <fmt/format.h>

#include "apsolve/errors.hpp"
#include "apsolve/format.hpp"
#include "apsolve/limits.hpp"

namespace apsolve {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr std::size_t kMaxDepth = 256;  // fa-mdp/1 needs 5; bounds the CBOR reader's recursion

// Builds the DOM like nlohmann's json_sax_dom_parser, but refuses duplicate object keys
// (the default keeps the last one silently, so {"s1": 0.5, "s1": 0.5} would lose mass) and
// remembers where it is, so that every error carries a JSON Pointer. It also counts the
// bytes the tree holds (libstdc++ sizes; a little under the truth, so a refusal is certain)
// and stops before the tree outgrows the memory limit.
class DomBuilder {
public:
  DomBuilder(std::uint64_t held, std::uint64_t limit) : bytes_(held), limit_(limit) {}

  using number_integer_t = json::number_integer_t;
  using number_unsigned_t = json::number_unsigned_t;
  using number_float_t = json::number_float_t;
  using string_t = json::string_t;
  using binary_t = json::binary_t;

  bool null() { return put(json(nullptr)); }
  bool boolean(bool v) { return put(json(v)); }
  bool number_integer(number_integer_t v) { return put(json(v)); }
  bool number_unsigned(number_unsigned_t v) { return put(json(v)); }
  bool number_float(number_float_t v, const string_t&) { return put(json(v)); }
  bool string(string_t& v) { return count(heap_string(v.size())) && put(json(std::move(v))); }
  bool binary(binary_t& v) { return count(32 + v.size()) && put(json::binary(std::move(v))); }
  bool start_object(std::size_t) { return count(48) && open(json::object()); }  // the std::map
  bool start_array(std::size_t) { return count(24) && open(json::array()); }    // the std::vector
  bool end_object() { return close(); }
  bool end_array() { return close(); }

  bool key(string_t& k) {
    // A map node: links and colour (32), the key string (32, more when long), the value (16).
    if (!count(80 + heap_string(k.size()))) return false;
    Frame& f = frames_.back();
    f.key = std::move(k);
    f.has_key = true;
    if (frames_.back().node->contains(f.key))
      return stop(fmt::format("duplicate key \"{}\" (each key may appear once per object)", f.key));
    return true;
  }

  bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception& e) {
    std::string what = e.what();
    // Drop nlohmann's "[json.exception.parse_error.101] " prefix.
    if (const auto close = what.find("] "); what.starts_with("[json.exception.") &&
                                           close != std::string::npos)
      what.erase(0, close + 2);
    return stop(what);
  }

  json& root() { return root_; }
  bool over_limit() const { return over_limit_; }
  std::uint64_t bytes() const { return bytes_; }
  const std::string& pointer() const { return pointer_; }
  const std::string& problem() const { return problem_; }

private:
  struct Frame {
    json* node;
    std::size_t index = 0;  // arrays: element being parsed
    std::string key;        // objects: member being parsed
    bool has_key = false;
  };

  static std::uint64_t heap_string(std::size_t n) { return n > 15 ? n + 1 : 0; }
  bool count(std::uint64_t n) {
    bytes_ = add_sat(bytes_, n);
    if (bytes_ <= limit_) return true;
    over_limit_ = true;
    return stop("the parsed document outgrows the memory limit");
  }

  json* slot() {
    if (frames_.empty()) return &root_;
    Frame& f = frames_.back();
    if (f.node->is_array()) {
      auto& a = f.node->get_ref<json::array_t&>();
      // 16 bytes an element; a vector grown by doubling holds up to twice that.
      if (a.size() == a.capacity()) count(16 * std::max<std::size_t>(1, a.size()));
      f.index = a.size();
      a.emplace_back();
      return &a.back();
    }
    return &f.node->get_ref<json::object_t&>()[f.key];
  }
  void advance() {
    if (!frames_.empty() && frames_.back().node->is_array()) ++frames_.back().index;
  }
  bool put(json v) {
    *slot() = std::move(v);
    advance();
    return !over_limit_;
  }
  bool open(json container) {
    if (frames_.size() >= kMaxDepth)
      return stop(fmt::format("nesting deeper than {} levels", kMaxDepth));
    json* node = slot();
    *node = std::move(container);
    frames_.push_back(Frame{node, 0, {}, false});
    return !over_limit_;
  }
  bool close() {
    frames_.pop_back();
    advance();
    return true;
  }
  bool stop(std::string problem) {
    if (!problem_.empty()) return false;  // the first problem is the one reported
    for (const Frame& f : frames_) {
      if (f.node->is_array()) pointer_ += "/" + std::to_string(f.index);
      else if (f.has_key) pointer_ += "/" + pointer_token(f.key);
    }
    problem_ = std::move(problem);
    return false;
  }

  json root_;
  std::vector<Frame> frames_;
  std::string pointer_, problem_;
  std::uint64_t bytes_, limit_;
  bool over_limit_ = false;
};

std::string display_name(const fs::path& path) {
  return path == "-" ? std::string("<stdin>") : path.string();
}

// Reads the raw input with read(2): a FIFO, stdin or a device that never ends is read only
// while the stop flag is clear and the bytes fit the memory limit; a regular file over the
// limit is refused from its size before anything is read.
std::string read_bytes(const fs::path& path, std::uint64_t limit, const std::atomic<bool>* stop) {
  const std::string name = display_name(path);
  auto interrupted = [&] { return stop && stop->load(); };
  int fd = STDIN_FILENO;
  if (path != "-") {
    // Opening a FIFO waits for a writer; a signal ends the wait (EINTR, no SA_RESTART).
    while ((fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY)) < 0) {
      if (errno != EINTR) throw InputError(name, "", fmt::format("cannot open the file: {}", std::strerror(errno)));
      if (interrupted()) throw Interrupted();
    }
  }
  struct Closer {
    int fd;
    ~Closer() { if (fd != STDIN_FILENO) ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0) throw InputError(name, "", fmt::format("cannot read the file: {}", std::strerror(errno)));
  if (S_ISDIR(st.st_mode)) throw InputError(name, "", "is a directory, not a file");
  const bool regular = S_ISREG(st.st_mode);
  if (regular && static_cast<std::uint64_t>(st.st_size) > limit)
    throw ResourceError(fmt::format("reading {} ({} on disk)", name, format_bytes(st.st_size)),
                        static_cast<std::uint64_t>(st.st_size), limit);
  std::string bytes;
  if (regular) bytes.reserve(static_cast<std::size_t>(st.st_size) + 1);
  constexpr std::size_t kChunk = 1 << 20;
  for (;;) {
    if (interrupted()) throw Interrupted();
    const std::size_t used = bytes.size();
    bytes.resize(used + kChunk);
    const ssize_t n = ::read(fd, bytes.data() + used, kChunk);
    bytes.resize(used + static_cast<std::size_t>(std::max<ssize_t>(n, 0)));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw InputError(name, "", fmt::format("cannot read the file: {}", std::strerror(errno)));
    if (n == 0) break;
    if (bytes.size() > limit)
      throw ResourceError(fmt::format("reading {} (stopped after {}; it does not end)", name,
                                      format_bytes(bytes.size())), bytes.size(), limit);
  }
  return bytes;
}

bool ends_with_nocase(const std::string& s, std::string_view suffix) {
  if (s.size() < suffix.size()) return false;
  for (std::size_t i = 0; i < suffix.size(); ++i) {
    const char c = s[s.size() - suffix.size() + i];
    if (std::tolower(static_cast<unsigned char>(c)) != suffix[i]) return false;
  }
  return true;
}

// JSON text for people and diffs: a container that fits on one line is written on one line,
// others one member per line. A model then reads as one rule per line, about a third of the
// size of dump(2).
constexpr std::size_t kLineWidth = 100;

// The length of j.dump(), or any value over `budget` once it is clear it exceeds it.
std::size_t compact_size(const json& j, std::size_t budget) {
  if (!j.is_structured()) return j.dump().size();
  std::size_t n = 2;
  if (n > budget) return n;
  if (j.is_object()) {
    for (const auto& [key, value] : j.get_ref<const json::object_t&>()) {
      n += json(key).dump().size() + 2;
      if (n > budget) return n;
      n += compact_size(value, budget - n);
      if (n > budget) return n;
    }
  } else {
    for (const json& value : j) {
      n += 1 + compact_size(value, budget - n);
      if (n > budget) return n;
    }
  }
  return n;
}

void write_text(const json& j, std::size_t indent, std::string& out) {
  const std::size_t room = indent < kLineWidth ? kLineWidth - indent : 0;
  if (!j.is_structured() || j.empty() || compact_size(j, room) <= room) {
    out += j.dump();
    return;
  }
  const std::string pad(indent + 2, ' ');
  out += j.is_object() ? "{\n" : "[\n";
  bool first = true;
  auto next = [&] {
    if (!first) out += ",\n";
    first = false;
    out += pad;
  };
  if (j.is_object()) {
    for (const auto& [key, value] : j.get_ref<const json::object_t&>()) {
      next();
      out += json(key).dump() + ": ";
      write_text(value, indent + 2, out);
    }
  } else {
    for (const json& value : j) {
      next();
      write_text(value, indent + 2, out);
    }
  }
  out += "\n" + std::string(indent, ' ') + (j.is_object() ? "}" : "]");
}

const char* encoding_name(Encoding e) {
  switch (e) {
    case Encoding::cbor: return "CBOR";
    case Encoding::msgpack: return "MessagePack";
    case Encoding::json: break;
  }
  return "JSON";
}

}  // namespace

Encoding encoding_for(const fs::path& path) {
  const std::string name = path.filename().string();
  if (ends_with_nocase(name, ".cbor")) return Encoding::cbor;
  if (ends_with_nocase(name, ".msgpack") || ends_with_nocase(name, ".mpk")) return Encoding::msgpack;
  return Encoding::json;
}

json read_document(const fs::path& path, std::uint64_t memory_limit, const std::atomic<bool>* stop) {
  const std::uint64_t limit = memory_limit ? memory_limit : default_memory_limit();
  return parse_document(read_bytes(path, limit, stop), encoding_for(path), display_name(path), limit);
}

json parse_document(const std::string& bytes, Encoding encoding, const std::string& file,
                    std::uint64_t memory_limit) {
  const std::uint64_t limit = memory_limit ? memory_limit : default_memory_limit();
  // The bytes read are held while the tree grows.
  DomBuilder builder(bytes.size(), limit);
  json::input_format_t format = json::input_format_t::json;
  switch (encoding) {
    case Encoding::json: break;
    case Encoding::cbor: format = json::input_format_t::cbor; break;
    case Encoding::msgpack: format = json::input_format_t::msgpack; break;
  }
  if (!json::sax_parse(bytes, &builder, format, true)) {
    if (builder.over_limit())
      throw ResourceError(fmt::format("parsing {} ({} of {}; stopped at {})", file,
                                      format_bytes(bytes.size()), encoding_name(encoding),
                                      builder.pointer().empty() ? "/" : builder.pointer()),
                          builder.bytes(), limit);
    throw InputError(file, builder.pointer(), builder.problem());
  }
  // nlohmann's lexer takes a NUL byte for the end of the text: what follows it was ignored.
  if (const auto nul = bytes.find('\0'); encoding == Encoding::json && nul != std::string::npos)
    throw InputError(file, "", fmt::format("data after the document (a NUL byte at offset {})", nul));
  return std::move(builder.root());
}

void write_document(const json& doc, const fs::path& path, const OutputOptions& options) {
  std::string bytes;
  try {
    switch (encoding_for(path)) {
      case Encoding::json:
        write_text(doc, 0, bytes);
        bytes += '\n';
        break;
      case Encoding::cbor: json::to_cbor(doc, nlohmann::detail::output_adapter<char>(bytes)); break;
      case Encoding::msgpack:
        json::to_msgpack(doc, nlohmann::detail::output_adapter<char>(bytes));
        break;
    }
  } catch (const json::exception& e) {
    throw std::runtime_error(fmt::format("cannot encode {}: {}", path.string(), e.what()));
  }
  write_file_atomic(path, bytes, options);
}

void write_file_atomic(const fs::path& path, const std::string& bytes, const OutputOptions& options) {
  OutputFile out(path, options);
  out.write(bytes);
  out.commit();
}

}  // namespace apsolve

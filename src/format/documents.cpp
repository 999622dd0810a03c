// Reading and writing whole documents: encoding by file ending, a SAX parse that catches
// what nlohmann's own DOM parser lets through (duplicate keys, unbounded nesting), reads that
// a signal interrupts, and writes through OutputFile.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <iostream>
#include <iterator>
#include <optional>
#include <stdexcept>
#include <vector>

#include <fmt/format.h>

#include "apsolve/errors.hpp"
#include "apsolve/format.hpp"
#include "apsolve/limits.hpp"
#include "apsolve/output_file.hpp"
#include "json_check.hpp"

namespace apsolve {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr std::size_t kMaxDepth = 256;  // fa-mdp/1 needs 5; bounds the CBOR reader's recursion

// Where `s` stops being UTF-8 (RFC 3629: no overlong forms, surrogates or code points past
// U+10FFFF), or npos. JSON's lexer checks this itself; CBOR's and MessagePack's readers pass
// any bytes on, which would fail only when a solution is written, or be copied on.
std::size_t invalid_utf8(const std::string& s) {
  const auto* p = reinterpret_cast<const unsigned char*>(s.data());
  const std::size_t n = s.size();
  for (std::size_t i = 0; i < n;) {
    const unsigned c = p[i];
    if (c < 0x80) { ++i; continue; }
    std::size_t len = 0;
    unsigned lo = 0x80, hi = 0xBF;  // the range of the second byte
    if (c >= 0xC2 && c <= 0xDF) len = 2;
    else if (c >= 0xE0 && c <= 0xEF) len = 3, lo = c == 0xE0 ? 0xA0 : 0x80, hi = c == 0xED ? 0x9F : 0xBF;
    else if (c >= 0xF0 && c <= 0xF4) len = 4, lo = c == 0xF0 ? 0x90 : 0x80, hi = c == 0xF4 ? 0x8F : 0xBF;
    else return i;
    if (i + len > n || p[i + 1] < lo || p[i + 1] > hi) return i;
    for (std::size_t k = 2; k < len; ++k)
      if (p[i + k] < 0x80 || p[i + k] > 0xBF) return i;
    i += len;
  }
  return std::string::npos;
}

std::string utf8_problem(const std::string& s, const char* what) {
  const std::size_t at = invalid_utf8(s);
  if (at == std::string::npos) return {};
  return fmt::format("{} is not valid UTF-8 (byte 0x{:02X} at byte {} of it)", what,
                     static_cast<unsigned char>(s[at]), at);
}

// Builds the DOM like nlohmann's json_sax_dom_parser, but refuses duplicate object keys
// (the default keeps the last one silently, so {"s1": 0.5, "s1": 0.5} would lose mass) and
// remembers where it is, so that every error carries a JSON Pointer. It also counts the
// bytes the tree holds (libstdc++ sizes; a little under the truth, so a refusal is certain)
// and stops before the tree outgrows the memory limit. With an ElementStream, each element of
// a streamed container is handed over as soon as it is complete and then dropped (its bytes no
// longer count), until the stream declines one: then it and the rest of that container stay.
// With its `row`, an element of a streamed array that is a list of unsigned integers is
// gathered in one reused buffer, counted as its tree would be, and never built (a "row" frame);
// anything else in it turns the values so far into the tree, and the parse goes on as usual.
class DomBuilder {
public:
  DomBuilder(json& root, std::uint64_t held, std::uint64_t limit,
             const format_detail::ElementStream* stream = nullptr)
      : root_(root), bytes_(held), limit_(limit), stream_(stream) {}

  using number_integer_t = json::number_integer_t;
  using number_unsigned_t = json::number_unsigned_t;
  using number_float_t = json::number_float_t;
  using string_t = json::string_t;
  using binary_t = json::binary_t;

  bool null() { return put(json(nullptr)); }
  bool boolean(bool v) { return put(json(v)); }
  bool number_integer(number_integer_t v) { return put(json(v)); }
  bool number_float(number_float_t v, const string_t&) { return put(json(v)); }
  bool string(string_t& v) {
    if (std::string problem = utf8_problem(v, "the string"); !problem.empty()) return stop(std::move(problem));
    return count(heap_string(v.size())) && put(json(std::move(v)));
  }
  bool number_unsigned(number_unsigned_t v) {
    if (frames_.empty() || !frames_.back().row) return put(json(v));
    seen();
    // As slot() counts a tree's array: 16 bytes an element, with the vector's doubling slack.
    if (row_.size() == row_capacity_) count(16 * std::max<std::size_t>(1, row_.size())), row_capacity_ += std::max<std::size_t>(1, row_.size());
    row_.push_back(v);
    ++frames_.back().index;
    return !over_limit_;
  }
  bool binary(binary_t& v) { return count(32 + v.size()) && put(json::binary(std::move(v))); }
  bool start_object(std::size_t) { return open(json::object(), 48); }  // the std::map
  bool start_array(std::size_t) { return open(json::array(), 24); }    // the std::vector
  bool end_object() { return close(); }
  bool end_array() { return close(); }

  bool key(string_t& k) {
    // A map node: links and colour (32), the key string (32, more when long), the value (16).
    seen();
    if (std::string problem = utf8_problem(k, "a key"); !problem.empty()) return stop(std::move(problem));
    Frame& f = frames_.back();
    if (f.tag) element_start_ = bytes_;
    if (!count(80 + heap_string(k.size()))) return false;
    f.key = std::move(k);
    f.has_key = true;
    if (!f.tag && f.node->contains(f.key))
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

  bool over_limit() const { return over_limit_; }
  std::uint64_t bytes() const { return bytes_; }
  // JSON's lexer keeps the text of the token it is in (whitespace before it included) in two
  // buffers that grow by doubling: up to 4 bytes for each byte read since the last token
  // (CBOR's and MessagePack's readers: one, up to 2). `read` is the reader's count of bytes
  // read; it is noted at each event.
  void watch_input(const std::uint64_t* read) { input_read_ = read; }
  std::uint64_t bytes_since_last_token(std::uint64_t read) const { return read - token_read_; }
  const std::string& pointer() const { return pointer_; }
  const std::string& problem() const { return problem_; }

private:
  struct Frame {
    json* node;
    std::size_t index = 0;  // arrays: element being parsed
    std::string key;        // objects: member being parsed
    bool has_key = false;
    std::optional<std::uint64_t> tag;  // a streamed container's
    bool inside = false;               // within an element of a streamed container
    bool row = false;                  // a list gathered in row_, its node still null
  };
  static bool is_array(const Frame& f) { return f.row || f.node->is_array(); }

  static std::uint64_t heap_string(std::size_t n) { return n > 15 ? n + 1 : 0; }
  bool count(std::uint64_t n) {
    bytes_ = add_sat(bytes_, n);
    if (bytes_ <= limit_) return true;
    over_limit_ = true;
    return stop("the parsed document outgrows the memory limit");
  }

  json* slot() {
    if (frames_.empty()) return &root_;
    if (frames_.back().row) materialize();
    Frame& f = frames_.back();
    if (f.node->is_array()) {
      auto& a = f.node->get_ref<json::array_t&>();
      // 16 bytes an element; a vector grown by doubling holds up to twice that.
      if (a.size() == a.capacity()) count(16 * std::max<std::size_t>(1, a.size()));
      if (f.tag) element_start_ = bytes_;
      a.emplace_back();
      return &a.back();
    }
    return &f.node->get_ref<json::object_t&>()[f.key];
  }
  void advance() {
    if (!frames_.empty() && is_array(frames_.back())) ++frames_.back().index;
  }
  // A row frame becomes the tree it stands for (already counted: the same doubling).
  void materialize() {
    Frame& f = frames_.back();
    *f.node = json::array();
    auto& a = f.node->get_ref<json::array_t&>();
    for (const std::uint64_t v : row_) a.emplace_back(v);
    f.row = false;
  }
  void seen() {
    if (input_read_) token_read_ = *input_read_;
  }
  bool put(json v) {
    seen();
    *slot() = std::move(v);
    hand_over();
    advance();
    return !over_limit_;
  }
  // `bytes`: the container's own, counted once its slot is made (so that an element of a
  // streamed container counts them within the element and drops them with it).
  bool open(json container, std::uint64_t bytes) {
    seen();
    if (frames_.size() >= kMaxDepth)
      return stop(fmt::format("nesting deeper than {} levels", kMaxDepth));
    const bool inside = !frames_.empty() && (frames_.back().tag || frames_.back().inside);
    std::optional<std::uint64_t> tag;
    if (stream_ && !inside) tag = stream_->container(pointer_here(), container.is_array());
    const bool row = stream_ && stream_->row && container.is_array() && !frames_.empty() && frames_.back().tag &&
                     frames_.back().node->is_array();
    json* node = slot();
    if (!count(bytes)) return false;
    if (row) row_.clear(), row_capacity_ = 0;
    else *node = std::move(container);
    frames_.push_back(Frame{node, 0, {}, false, tag, inside, row});
    return !over_limit_;
  }
  bool close() {
    seen();
    const bool row = frames_.back().row;
    frames_.pop_back();
    if (row) hand_over_row();
    else hand_over();
    advance();
    return true;
  }
  // The JSON Pointer of the value being parsed.
  std::string pointer_here() const {
    std::string p;
    for (const Frame& f : frames_) {
      if (is_array(f)) p += "/" + std::to_string(f.index);
      else if (f.has_key) p += "/" + pointer_token(f.key);
    }
    return p;
  }
  bool stop(std::string problem) {
    if (!problem_.empty()) return false;  // the first problem is the one reported
    pointer_ = pointer_here();
    problem_ = std::move(problem);
    return false;
  }

  // Called when a value is complete: an element of a streamed container goes to the stream.
  void hand_over() {
    if (frames_.empty() || !frames_.back().tag) return;
    Frame& f = frames_.back();
    if (f.node->is_array()) {
      auto& a = f.node->get_ref<json::array_t&>();
      if (!stream_->element(root_, *f.tag, a.back(), f.index, f.key)) return f.tag.reset();
      a.pop_back();
    } else {
      auto& o = f.node->get_ref<json::object_t&>();
      const auto it = o.find(f.key);
      if (!stream_->element(root_, *f.tag, it->second, f.index, f.key)) return f.tag.reset();
      o.erase(it);
    }
    bytes_ = element_start_;
  }
  // A row frame closed: its values go to the stream; its slot (null) is dropped.
  void hand_over_row() {
    Frame& f = frames_.back();
    stream_->row(*f.tag, row_, f.index);
    f.node->get_ref<json::array_t&>().pop_back();
    bytes_ = element_start_;
  }

  json& root_;
  std::vector<Frame> frames_;
  std::string pointer_, problem_;
  std::uint64_t bytes_, limit_;
  bool over_limit_ = false;
  const format_detail::ElementStream* stream_;
  std::uint64_t element_start_ = 0;
  const std::uint64_t* input_read_ = nullptr;
  std::uint64_t token_read_ = 0;
  std::vector<std::uint64_t> row_;  // the open row frame's values
  std::size_t row_capacity_ = 0;    // the capacity its tree would have
};

json::input_format_t input_format(Encoding encoding, const std::string& file) {
  switch (encoding) {
    case Encoding::json: break;
    case Encoding::cbor: return json::input_format_t::cbor;
    case Encoding::msgpack: return json::input_format_t::msgpack;
    case Encoding::binary:
      throw InputError(file, "", "the binary container holds a model (load_model), not a document");
  }
  return json::input_format_t::json;
}

const char* encoding_name(Encoding e);

// Parses `input` (bytes or a stream) into `root` through `builder`; errors as documented.
// `input_size`: "2.00 MiB of JSON", "a stream of CBOR" (a FIFO or stdin has no size).
template <class Input>
void parse_into(Input&& input, DomBuilder& builder, Encoding encoding, const std::string& file,
                const std::string& input_size, std::uint64_t limit) {
  if (!json::sax_parse(std::forward<Input>(input), &builder, input_format(encoding, file), true)) {
    if (builder.over_limit())
      throw ResourceError(fmt::format("parsing {} ({}; stopped at {})", file, input_size,
                                      builder.pointer().empty() ? "/" : builder.pointer()),
                          builder.bytes(), limit);
    throw InputError(file, builder.pointer(), builder.problem());
  }
}

std::string display_name(const fs::path& path) {
  return path == "-" ? std::string("<stdin>") : path.string();
}

// Opens the input for reading: "-" is stdin; opening a FIFO waits for a writer, and a signal
// ends that wait (EINTR, no SA_RESTART) when the stop flag is set. Directories are refused.
int open_input(const fs::path& path, const std::string& name, const std::atomic<bool>* stop, struct stat& st) {
  int fd = STDIN_FILENO;
  if (path != "-") {
    while ((fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY)) < 0) {
      if (errno != EINTR) throw InputError(name, "", fmt::format("cannot open the file: {}", std::strerror(errno)));
      if (stop && stop->load()) throw Interrupted();
    }
  }
  if (::fstat(fd, &st) != 0 || S_ISDIR(st.st_mode)) {
    const int err = errno;
    const bool dir = S_ISDIR(st.st_mode);
    if (fd != STDIN_FILENO) ::close(fd);
    if (dir) throw InputError(name, "", "is a directory, not a file");
    throw InputError(name, "", fmt::format("cannot read the file: {}", std::strerror(err)));
  }
  return fd;
}

// read(2) into `buf`, retried on EINTR while the stop flag is clear; 0 at the end.
std::size_t read_chunk(int fd, char* buf, std::size_t n, const std::string& name, const std::atomic<bool>* stop) {
  for (;;) {
    if (stop && stop->load()) throw Interrupted();
    const ssize_t got = ::read(fd, buf, n);
    if (got >= 0) return static_cast<std::size_t>(got);
    if (errno != EINTR) throw InputError(name, "", fmt::format("cannot read the file: {}", std::strerror(errno)));
  }
}

// The streaming loader's input: 1 MiB reads through read_chunk (so FIFOs, stdin and endless
// devices stay interruptible), remembering where the first NUL byte was (nlohmann's lexer
// takes it for the end of the text, so what follows would be ignored silently).
class InputBuffer : public std::streambuf {
public:
  InputBuffer(const fs::path& path, std::string name, const std::atomic<bool>* stop)
      : name_(std::move(name)), stop_(stop), buf_(1u << 20) {
    struct stat st {};
    fd_ = open_input(path, name_, stop, st);
    regular_ = S_ISREG(st.st_mode);
    size_ = regular_ ? static_cast<std::uint64_t>(st.st_size) : 0;
  }
  ~InputBuffer() override {
    if (fd_ != STDIN_FILENO) ::close(fd_);
  }
  std::uint64_t size() const { return size_; }
  bool regular() const { return regular_; }
  const std::uint64_t* bytes_read() const { return &offset_; }
  std::optional<std::uint64_t> first_nul() const { return nul_; }
  // Called before each read with the bytes the parser has consumed so far, all of the
  // previous reads (may throw: the parse stops there).
  std::function<void(std::uint64_t)> on_read;

protected:
  int_type underflow() override {
    if (on_read) on_read(offset_);
    const std::size_t n = read_chunk(fd_, buf_.data(), buf_.size(), name_, stop_);
    if (n == 0) return traits_type::eof();
    if (!nul_)
      if (const void* z = std::memchr(buf_.data(), 0, n)) nul_ = offset_ + std::uint64_t(static_cast<const char*>(z) - buf_.data());
    offset_ += n;
    setg(buf_.data(), buf_.data(), buf_.data() + n);
    return traits_type::to_int_type(buf_[0]);
  }

private:
  std::string name_;
  const std::atomic<bool>* stop_;
  std::vector<char> buf_;
  int fd_ = -1;
  bool regular_ = false;
  std::uint64_t size_ = 0, offset_ = 0;
  std::optional<std::uint64_t> nul_;
};

// Reads the whole raw input (documents that are held whole: solutions, headers): a FIFO,
// stdin or a device that never ends is read only while the stop flag is clear and the bytes
// fit the memory limit; a regular file over the limit is refused from its size first.
std::string read_bytes(const fs::path& path, std::uint64_t limit, const std::atomic<bool>* stop) {
  const std::string name = display_name(path);
  struct stat st {};
  const int fd = open_input(path, name, stop, st);
  struct Closer {
    int fd;
    ~Closer() { if (fd != STDIN_FILENO) ::close(fd); }
  } closer{fd};
  const bool regular = S_ISREG(st.st_mode);
  if (regular && static_cast<std::uint64_t>(st.st_size) > limit)
    throw ResourceError(fmt::format("reading {} ({} on disk)", name, format_bytes(st.st_size)),
                        static_cast<std::uint64_t>(st.st_size), limit);
  std::string bytes;
  if (regular) bytes.reserve(static_cast<std::size_t>(st.st_size) + 1);
  constexpr std::size_t kChunk = 1 << 20;
  for (;;) {
    const std::size_t used = bytes.size();
    bytes.resize(used + kChunk);
    const std::size_t n = read_chunk(fd, bytes.data() + used, kChunk, name, stop);
    bytes.resize(used + n);
    if (n == 0) break;
    if (bytes.size() > limit)
      throw ResourceError(fmt::format("reading {} (stopped after {}; it does not end)", name,
                                      format_bytes(bytes.size())), bytes.size(), limit);
  }
  return bytes;
}

void refuse_data_after_nul(const std::string& file, std::optional<std::uint64_t> nul) {
  if (nul) throw InputError(file, "", fmt::format("data after the document (a NUL byte at offset {})", *nul));
}

bool ends_with_nocase(const std::string& s, std::string_view suffix) {
  if (s.size() < suffix.size()) return false;
  for (std::size_t i = 0; i < suffix.size(); ++i) {
    const char c = s[s.size() - suffix.size() + i];
    if (std::tolower(static_cast<unsigned char>(c)) != suffix[i]) return false;
  }
  return true;
}

const char* encoding_name(Encoding e) {
  switch (e) {
    case Encoding::cbor: return "CBOR";
    case Encoding::msgpack: return "MessagePack";
    case Encoding::binary: return "the binary container";
    case Encoding::json: break;
  }
  return "JSON";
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

}  // namespace

void format_detail::write_text(const json& j, std::size_t indent, std::string& out) {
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

Encoding encoding_for(const fs::path& path) {
  const std::string name = path.filename().string();
  if (ends_with_nocase(name, ".cbor")) return Encoding::cbor;
  if (ends_with_nocase(name, ".msgpack") || ends_with_nocase(name, ".mpk")) return Encoding::msgpack;
  if (ends_with_nocase(name, ".fab")) return Encoding::binary;
  return Encoding::json;
}

json read_document(const fs::path& path, std::uint64_t memory_limit, const std::atomic<bool>* stop) {
  const std::uint64_t limit = memory_limit_or_default(memory_limit);
  return parse_document(read_bytes(path, limit, stop), encoding_for(path), display_name(path), limit);
}

json parse_document(const std::string& bytes, Encoding encoding, const std::string& file,
                    std::uint64_t memory_limit) {
  const std::uint64_t limit = memory_limit_or_default(memory_limit);
  json root;
  // The bytes read are held while the tree grows.
  DomBuilder builder(root, bytes.size(), limit);
  parse_into(bytes, builder, encoding, file,
             fmt::format("{} of {}", format_bytes(bytes.size()), encoding_name(encoding)), limit);
  if (encoding == Encoding::json) {
    const auto nul = bytes.find('\0');
    refuse_data_after_nul(file, nul == std::string::npos ? std::nullopt : std::optional<std::uint64_t>(nul));
  }
  return root;
}

namespace format_detail {

void stream_document(const fs::path& path, std::uint64_t memory_limit, json& root,
                     const ElementStream& stream, const std::atomic<bool>* stop) {
  const std::uint64_t limit = memory_limit_or_default(memory_limit);
  const std::string file = display_name(path);
  DomBuilder builder(root, 0, limit, &stream);
  InputBuffer buffer(path, file, stop);
  // Otherwise no refusal from the file's size: the streamed elements are handed over and
  // dropped as they arrive, so a model's text may be larger than the limit its arrays fit in.
  if (stream.refuse_over_limit && buffer.regular() && buffer.size() > limit)
    throw ResourceError(fmt::format("reading {} ({} on disk)", file, format_bytes(buffer.size())), buffer.size(), limit);
  const Encoding encoding = path == "-" ? Encoding::json : encoding_for(path);
  const std::string input_size = buffer.regular()
      ? fmt::format("{} of {}", format_bytes(buffer.size()), encoding_name(encoding))
      : fmt::format("a stream of {}", encoding_name(encoding));
  // Whitespace or one endless string grows only the lexer's token buffers: counted here.
  builder.watch_input(buffer.bytes_read());
  const std::uint64_t per_byte = encoding == Encoding::json ? 4 : 2;
  buffer.on_read = [&](std::uint64_t read) {
    const std::uint64_t pending = builder.bytes_since_last_token(read);
    if (add_sat(builder.bytes(), mul_sat(pending, per_byte)) > limit)
      throw ResourceError(fmt::format("parsing {} ({}; stopped after {} read, {} of them in one token "
                                      "or between two)", file, input_size, format_bytes(read),
                                      format_bytes(pending)),
                          add_sat(builder.bytes(), mul_sat(pending, per_byte)), limit);
  };
  std::istream in(&buffer);
  try {
    parse_into(in, builder, encoding, file, input_size, limit);
  } catch (const InputError& e) {
    // The lexer took a NUL byte for the end of the text (an endless /dev/zero, a sparse tail).
    if (encoding != Encoding::json || !buffer.first_nul()) throw;
    throw InputError(file, e.pointer(), fmt::format("{} (the text ends at a NUL byte at offset {})",
                                                    e.problem(), *buffer.first_nul()));
  }
  if (encoding == Encoding::json) refuse_data_after_nul(file, buffer.first_nul());
}

}  // namespace format_detail

void write_document(const json& doc, const fs::path& path, const OutputOptions& options) {
  std::string bytes;
  try {
    switch (encoding_for(path)) {
      case Encoding::json:
        format_detail::write_text(doc, 0, bytes);
        bytes += '\n';
        break;
      case Encoding::cbor: json::to_cbor(doc, nlohmann::detail::output_adapter<char>(bytes)); break;
      case Encoding::msgpack:
        json::to_msgpack(doc, nlohmann::detail::output_adapter<char>(bytes));
        break;
      case Encoding::binary:
        throw std::runtime_error(fmt::format(
            "cannot write {}: the binary container (.fab) holds models only", path.string()));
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

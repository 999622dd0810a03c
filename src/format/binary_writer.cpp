// Writers of the binary container: from a Model (header and sections front to back, so that a
// FIFO can take it) and from a ModelSink (each section streamed to its place, header last).
#include <algorithm>
#include <array>
#include <memory>
#include <bit>
#include <cstring>
#include <stdexcept>
#include <vector>

#include <fmt/format.h>

#include "apsolve/format.hpp"
#include "apsolve/output_file.hpp"
#include "binary_container.hpp"
#include "checksum.hpp"

namespace apsolve {

static_assert(std::endian::native == std::endian::little,
              "the binary container stores the arrays as they sit in memory, little-endian");

namespace {

using namespace format_detail;
using nlohmann::json;

// Everything but the arrays, as the top level of an fa-mdp/1 document. Counts replace name
// lists that are the default "0".."n-1" (an empty list in a sink's header is one).
std::string meta_of(const Model& m, std::uint64_t states) {
  json doc = json::object();
  doc["format"] = "fa-mdp/1";
  if (!m.name.empty()) doc["name"] = m.name;
  if (!m.description.empty()) doc["description"] = m.description;
  if (m.has_discount) doc["discount"] = m.discount;
  if (!m.labels.empty()) {  // state indices: meta stays small beside long state names
    json labels = json::object();
    for (const Label& l : m.labels) labels[l.name] = l.states;
    doc["labels"] = std::move(labels);
  }
  auto is_counted = [](const std::vector<std::string>& names) {
    for (std::size_t i = 0; i < names.size(); ++i)
      if (names[i] != std::to_string(i)) return false;
    return true;
  };
  if (is_counted(m.states)) doc["states"] = states;
  else doc["states"] = m.states;
  json factors = json::array();
  for (const Factor& f : m.factors) {
    json values = is_counted(f.values) ? json(f.values.size()) : json(f.values);
    factors.push_back({{"name", f.name}, {"values", std::move(values)}, {"persistence", f.persistence}});
  }
  doc["factors"] = std::move(factors);
  return doc.dump();
}

using Table = std::array<SectionEntry, kSections>;

// Offsets from the element counts (meta's in bytes) of the first `n` sections (sections_of
// the version), each section aligned; checksums unset. Returns the file's length.
std::uint64_t lay_out(const std::array<std::uint64_t, kSections>& counts, std::uint32_t n, Table& table) {
  std::uint64_t pos = align_up(header_bytes(n));
  for (std::uint32_t i = 0; i < n; ++i) {
    pos = align_up(pos);
    table[i] = {i + 1, kSectionSpecs[i].element_bytes, pos, counts[i], 0};
    pos += counts[i] * kSectionSpecs[i].element_bytes;
  }
  return pos;
}

template <class T>
void put(std::vector<char>& header, std::uint64_t offset, T v) {
  std::memcpy(header.data() + offset, &v, sizeof v);
}

// The header block (padded to the first section's alignment) with the table and its checksum.
std::vector<char> header_block(const Table& table, std::uint32_t n, std::uint64_t file_bytes) {
  std::vector<char> header(align_up(header_bytes(n)), 0);
  std::memcpy(header.data(), kMagic, sizeof kMagic);
  put(header, 8, kByteOrderMark);
  put(header, 12, n == sections_of(1) ? 1u : kVersion);
  put(header, 16, file_bytes);
  put(header, 24, n);
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::uint64_t at = kTableOffset + i * kEntryBytes;
    put(header, at, table[i].id);
    put(header, at + 4, table[i].element_bytes);
    put(header, at + 8, table[i].offset);
    put(header, at + 16, table[i].count);
    put(header, at + 24, table[i].checksum);
  }
  put(header, header_checksum_offset(n), xxh64(header.data(), header_checksum_offset(n)));
  return header;
}

// Sinks take the container front to back, so a FIFO or stdout can take it too.
struct StringSink {
  std::string bytes;
  void write(const void* p, std::size_t n) { bytes.append(static_cast<const char*>(p), n); }
};

struct FileSink {
  OutputFile& file;
  void write(const void* p, std::size_t n) {
    // In slices, so that the stop flag is polled during a large section.
    constexpr std::size_t kSlice = 64u << 20;
    const char* c = static_cast<const char*>(p);
    for (std::size_t done = 0; done < n; done += kSlice)
      file.write(std::string_view(c + done, std::min(kSlice, n - done)));
  }
};

// The mask as the `available` section stores it.
std::vector<std::uint64_t> mask_section(const std::vector<bool>& available) {
  std::vector<std::uint64_t> words(mask_words(available.size()), 0);
  for (std::uint64_t r = 0; r < available.size(); ++r)
    if (available[r]) words[r / 64] |= std::uint64_t{1} << (r % 64);
  return words;
}

template <class Sink>
void write_container(const Model& m, Sink& out) {
  const std::uint32_t n = sections_of(version_of(m.has_mask()));
  const std::vector<std::uint64_t> mask = mask_section(m.available);
  const std::string meta = meta_of(m, m.num_states());
  const TransitionMatrix& P = m.transitions;
  const std::pair<const void*, std::uint64_t> data[kSections] = {
      {meta.data(), meta.size()},
      {P.group_start().data(), P.group_start().size()},
      {P.row_start().data(), P.row_start().size()},
      {P.column().data(), P.column().size()},
      {P.value().data(), P.value().size()},
      {m.reward.data(), m.reward.size()},
      {m.initial.data(), m.initial.size()},
      {mask.data(), mask.size()}};
  static const char zeros[kAlign] = {};
  // Offsets and checksums first (the arrays are in memory), then one front-to-back write.
  std::array<std::uint64_t, kSections> counts{};
  for (std::uint32_t i = 0; i < n; ++i) counts[i] = data[i].second;
  Table table;
  const std::uint64_t file_bytes = lay_out(counts, n, table);
  for (std::uint32_t i = 0; i < n; ++i)
    table[i].checksum = xxh64(data[i].first, data[i].second * kSectionSpecs[i].element_bytes);
  const std::vector<char> header = header_block(table, n, file_bytes);
  out.write(header.data(), header.size());
  std::uint64_t written = header.size();
  for (std::uint32_t i = 0; i < n; ++i) {
    if (const std::uint64_t pad = table[i].offset - written) out.write(zeros, pad);
    const std::uint64_t bytes = data[i].second * kSectionSpecs[i].element_bytes;
    out.write(data[i].first, bytes);
    written = table[i].offset + bytes;
  }
}

// One section written where the layout put it, through a buffer, checksummed as it goes.
class SectionStream {
public:
  void start(OutputFile& file, std::uint64_t offset) { file_ = &file, at_ = offset; }
  template <class T>
  void put(const T* p, std::size_t n) {
    const char* c = reinterpret_cast<const char*>(p);
    hash_.update(c, n * sizeof(T));
    buffer_.append(c, n * sizeof(T));
    count_ += n;
    if (buffer_.size() >= kBuffer) flush();
  }
  void flush() {
    file_->write_at(at_, buffer_);
    at_ += buffer_.size();
    buffer_.clear();
  }
  std::uint64_t count() const { return count_; }
  std::uint64_t digest() const { return hash_.digest(); }

private:
  static constexpr std::size_t kBuffer = 1u << 20;
  OutputFile* file_ = nullptr;
  std::uint64_t at_ = 0, count_ = 0;
  std::string buffer_;
  Xxh64 hash_;
};

// The container written as the rows come, memory O(one buffer per section): the layout is
// fixed by the announced sizes, each array streams to its own offset, and the header (with
// the checksums) is written last. Outputs that cannot seek (FIFO, stdout) get the model
// collected in memory and written front to back at finish().
class BinaryWriter final : public ModelSink {
public:
  BinaryWriter(const std::filesystem::path& path, const OutputOptions& options)
      : file_(path, options) {}

  void begin(const Model& header, const ModelSize& size) override {
    size_ = size;
    if (!file_.replaces()) return buffered_.begin(header, size);
    const std::string meta = meta_of(header, size.states);
    sections_ = sections_of(version_of(size.masked));
    const std::array<std::uint64_t, kSections> counts{
        meta.size(), size.states + 1, size.pairs + 1, size.nnz, size.nnz, size.pairs, size.states,
        size.masked ? mask_words(size.pairs) : 0};
    if (header.initial.size() != size.states)
      throw std::logic_error("binary writer: the header's initial distribution has the wrong length");
    file_bytes_ = lay_out(counts, sections_, table_);
    table_[0].checksum = xxh64(meta.data(), meta.size());
    file_.write_at(table_[0].offset, meta);
    table_[6].checksum = xxh64(header.initial.data(), header.initial.size() * 8);
    file_.write_at(table_[6].offset, {reinterpret_cast<const char*>(header.initial.data()),
                                      header.initial.size() * 8});
    for (std::uint32_t i = 1; i < 6; ++i) streams_[i - 1].start(file_, table_[i].offset);
    if (size.masked) streams_[5].start(file_, table_[kAvailable].offset);
    const std::uint64_t zero = 0;
    group_start().put(&zero, 1);
    row_start().put(&zero, 1);
  }

  void add_row(std::span<const std::uint32_t> column, std::span<const double> value,
               double reward) override {
    if (!file_.replaces()) return buffered_.add_row(column, value, reward);
    if (column.size() != value.size() || rows_ == size_.pairs ||
        column.size() > size_.nnz - entries_)
      throw std::logic_error("binary writer: more rows or entries than announced");
    if (column.empty() && !size_.masked)
      throw std::logic_error("binary writer: an unavailable pair in a model announced without a mask");
    if (size_.masked) {  // the row's bit, a word every 64 rows
      if (!column.empty()) word_ |= std::uint64_t{1} << (rows_ % 64);
      if (rows_ % 64 == 63) streams_[5].put(&word_, 1), word_ = 0;
    }
    this->column().put(column.data(), column.size());
    this->value().put(value.data(), value.size());
    entries_ += column.size();
    ++rows_;
    row_start().put(&entries_, 1);
    streams_[4].put(&reward, 1);
  }

  void end_state() override {
    if (!file_.replaces()) return buffered_.end_state();
    if (++states_ > size_.states) throw std::logic_error("binary writer: more states than announced");
    group_start().put(&rows_, 1);
  }

  void finish() override {
    if (!file_.replaces()) {
      buffered_.finish();
      FileSink sink{file_};
      write_container(buffered_.take(), sink);
      return file_.commit();
    }
    if (states_ != size_.states || rows_ != size_.pairs || entries_ != size_.nnz)
      throw std::logic_error("binary writer: fewer states, rows or entries than announced");
    if (size_.masked && rows_ % 64 != 0) streams_[5].put(&word_, 1);
    for (std::uint32_t i = 1; i < sections_; ++i) {
      if (i == 6) continue;  // initial: written at begin()
      SectionStream& stream = streams_[i == kAvailable ? 5 : i - 1];
      stream.flush();
      table_[i].checksum = stream.digest();
    }
    const std::vector<char> header = header_block(table_, sections_, file_bytes_);
    file_.write_at(0, {header.data(), header.size()});
    file_.commit();
  }

private:
  SectionStream& group_start() { return streams_[0]; }
  SectionStream& row_start() { return streams_[1]; }
  SectionStream& column() { return streams_[2]; }
  SectionStream& value() { return streams_[3]; }

  OutputFile file_;
  ModelBuilder buffered_;
  ModelSize size_;
  Table table_{};
  std::uint64_t file_bytes_ = 0, states_ = 0, rows_ = 0, entries_ = 0, word_ = 0;
  std::uint32_t sections_ = kSections;
  SectionStream streams_[6];  // group_start, row_start, column, value, reward, available
};

}  // namespace

std::string binary_model_bytes(const Model& model) {
  StringSink sink;
  write_container(model, sink);
  return std::move(sink.bytes);
}

std::unique_ptr<ModelSink> binary_model_writer(const std::filesystem::path& path,
                                               const OutputOptions& options) {
  return std::make_unique<BinaryWriter>(path, options);
}

void write_binary_model(const Model& model, const std::filesystem::path& path, const OutputOptions& options) {
  OutputFile file(path, options);
  FileSink sink{file};
  write_container(model, sink);
  file.commit();
}

}  // namespace apsolve

// Writer of the binary container: a placeholder header, the sections in order (each aligned,
// checksummed as it is written), then the header with the table and its checksums.
#include <bit>
#include <cstring>
#include <stdexcept>
#include <vector>

#include <fmt/format.h>

#include "apsolve/format.hpp"
#include "atomic_file.hpp"
#include "binary_container.hpp"
#include "checksum.hpp"

namespace apsolve {

static_assert(std::endian::native == std::endian::little,
              "the binary container stores the arrays as they sit in memory, little-endian");

namespace {

using namespace format_detail;
using nlohmann::json;

// Everything but the arrays, as the top level of an fa-mdp/1 document. Counts replace name
// lists that are the default "0".."n-1".
std::string meta_of(const Model& m) {
  json doc = json::object();
  doc["format"] = "fa-mdp/1";
  if (!m.name.empty()) doc["name"] = m.name;
  if (!m.description.empty()) doc["description"] = m.description;
  doc["discount"] = m.discount;
  auto is_counted = [](const std::vector<std::string>& names) {
    for (std::size_t i = 0; i < names.size(); ++i)
      if (names[i] != std::to_string(i)) return false;
    return true;
  };
  if (is_counted(m.states)) doc["states"] = m.num_states();
  else doc["states"] = m.states;
  json factors = json::array();
  for (const Factor& f : m.factors) {
    json values = is_counted(f.values) ? json(f.values.size()) : json(f.values);
    factors.push_back({{"name", f.name}, {"values", std::move(values)}, {"persistence", f.persistence}});
  }
  doc["factors"] = std::move(factors);
  return doc.dump();
}

struct StringSink {
  std::string bytes;
  void write(const void* p, std::size_t n) { bytes.append(static_cast<const char*>(p), n); }
  void write_at(std::uint64_t off, const void* p, std::size_t n) { std::memcpy(bytes.data() + off, p, n); }
  std::uint64_t size() const { return bytes.size(); }
};

struct FileSink {
  AtomicFile& file;
  void write(const void* p, std::size_t n) { file.write(p, n); }
  void write_at(std::uint64_t off, const void* p, std::size_t n) { file.write_at(off, p, n); }
  std::uint64_t size() const { return file.size(); }
};

template <class T>
void put(std::vector<char>& header, std::uint64_t offset, T v) {
  std::memcpy(header.data() + offset, &v, sizeof v);
}

template <class Sink>
void write_container(const Model& m, Sink& out) {
  const std::string meta = meta_of(m);
  const TransitionMatrix& P = m.transitions;
  const std::pair<const void*, std::uint64_t> data[kSections] = {
      {meta.data(), meta.size()},
      {P.group_start.data(), P.group_start.size()},
      {P.row_start.data(), P.row_start.size()},
      {P.column.data(), P.column.size()},
      {P.value.data(), P.value.size()},
      {m.reward.data(), m.reward.size()},
      {m.initial.data(), m.initial.size()}};
  static const char zeros[kAlign] = {};
  std::vector<char> header(align_up(kHeaderBytes), 0);
  out.write(header.data(), header.size());  // a placeholder until the checksums are known
  std::uint64_t pos = 0;
  SectionEntry entries[kSections];
  for (std::uint32_t i = 0; i < kSections; ++i) {
    pos = out.size();
    if (const std::uint64_t pad = align_up(pos) - pos) out.write(zeros, pad);
    const std::uint64_t bytes = data[i].second * kSectionSpecs[i].element_bytes;
    entries[i] = {i + 1, kSectionSpecs[i].element_bytes, out.size(), data[i].second,
                  xxh64(data[i].first, bytes)};
    out.write(data[i].first, bytes);
  }
  std::memcpy(header.data(), kMagic, sizeof kMagic);
  put(header, 8, kByteOrderMark);
  put(header, 12, kVersion);
  put(header, 16, out.size());
  put(header, 24, kSections);
  for (std::uint32_t i = 0; i < kSections; ++i) {
    const std::uint64_t at = kTableOffset + i * kEntryBytes;
    put(header, at, entries[i].id);
    put(header, at + 4, entries[i].element_bytes);
    put(header, at + 8, entries[i].offset);
    put(header, at + 16, entries[i].count);
    put(header, at + 24, entries[i].checksum);
  }
  put(header, kHeaderChecksumOffset, xxh64(header.data(), kHeaderChecksumOffset));
  out.write_at(0, header.data(), header.size());
}

}  // namespace

std::string binary_model_bytes(const Model& model) {
  StringSink sink;
  write_container(model, sink);
  return std::move(sink.bytes);
}

void write_binary_model(const Model& model, const std::filesystem::path& path) {
  if (path == "-")
    throw std::runtime_error("cannot write the binary container to standard output; name a .fab file");
  AtomicFile file(path);
  FileSink sink{file};
  write_container(model, sink);
  file.commit();
}

}  // namespace apsolve

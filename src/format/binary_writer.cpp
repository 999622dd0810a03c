// Writer of the binary container: a placeholder header, the sections in order (each aligned,
// checksummed as it is written), then the header with the table and its checksums.
#include <algorithm>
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
  // Offsets and checksums first (the arrays are in memory), then one front-to-back write.
  std::vector<char> header(align_up(kHeaderBytes), 0);
  SectionEntry entries[kSections];
  std::uint64_t pos = header.size();
  for (std::uint32_t i = 0; i < kSections; ++i) {
    pos = align_up(pos);
    const std::uint64_t bytes = data[i].second * kSectionSpecs[i].element_bytes;
    entries[i] = {i + 1, kSectionSpecs[i].element_bytes, pos, data[i].second, xxh64(data[i].first, bytes)};
    pos += bytes;
  }
  std::memcpy(header.data(), kMagic, sizeof kMagic);
  put(header, 8, kByteOrderMark);
  put(header, 12, kVersion);
  put(header, 16, pos);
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
  out.write(header.data(), header.size());
  std::uint64_t written = header.size();
  for (std::uint32_t i = 0; i < kSections; ++i) {
    if (const std::uint64_t pad = entries[i].offset - written) out.write(zeros, pad);
    const std::uint64_t bytes = data[i].second * kSectionSpecs[i].element_bytes;
    out.write(data[i].first, bytes);
    written = entries[i].offset + bytes;
  }
}

}  // namespace

std::string binary_model_bytes(const Model& model) {
  StringSink sink;
  write_container(model, sink);
  return std::move(sink.bytes);
}

void write_binary_model(const Model& model, const std::filesystem::path& path, const OutputOptions& options) {
  OutputFile file(path, options);
  FileSink sink{file};
  write_container(model, sink);
  file.commit();
}

}  // namespace apsolve

// CBOR (RFC 8949) and MessagePack heads as nlohmann 3.11's binary_writer writes them: CBOR's
// major type with the count inline up to 23, else in 1, 2, 4 or 8 bytes; MessagePack's fix
// forms (positive fixint below 128, fixstr up to 31 bytes, fixarray and fixmap up to 15
// items), else the 8, 16, 32 or 64-bit form (arrays and maps have no 8-bit one).
#include "binary_encoding.hpp"

#include <stdexcept>

namespace apsolve::format_detail {

namespace {

void big_endian(std::uint64_t v, int bytes, std::string& out) {
  for (int i = bytes - 1; i >= 0; --i) out += static_cast<char>((v >> (8 * i)) & 0xff);
}

// CBOR: major type (0 unsigned, 3 text, 4 array, 5 map) in the top three bits.
void cbor_head(unsigned major, std::uint64_t n, std::string& out) {
  const unsigned base = major << 5;
  if (n <= 23) return void(out += static_cast<char>(base + n));
  const int bytes = n <= 0xff ? 1 : n <= 0xffff ? 2 : n <= 0xffffffffu ? 4 : 8;
  out += static_cast<char>(base + (bytes == 1 ? 24 : bytes == 2 ? 25 : bytes == 4 ? 26 : 27));
  big_endian(n, bytes, out);
}

// MessagePack's sized forms: `marker` is the narrowest (`bytes` wide: 1 or 2), each wider
// one (2, 4, 8 bytes) the next marker; `wide` says whether there is an 8-byte one.
void msgpack_head(unsigned marker, int bytes, bool wide, std::uint64_t n, std::string& out, const char* what) {
  while (bytes < 8 && n > (std::uint64_t{1} << (8 * bytes)) - 1) bytes *= 2, ++marker;
  if (bytes == 8 && !wide) throw std::runtime_error(std::string("MessagePack holds at most 2^32-1 ") + what);
  out += static_cast<char>(marker);
  big_endian(n, bytes, out);
}

}  // namespace

void container_head(Encoding e, bool map, std::uint64_t n, std::string& out) {
  if (e == Encoding::cbor) return cbor_head(map ? 5 : 4, n, out);
  if (n <= 15) return void(out += static_cast<char>((map ? 0x80 : 0x90) + n));
  msgpack_head(map ? 0xde : 0xdc, 2, false, n, out, "items in an array or map");
}

void encode_unsigned(Encoding e, std::uint64_t v, std::string& out) {
  if (e == Encoding::cbor) return cbor_head(0, v, out);
  if (v < 128) return void(out += static_cast<char>(v));
  msgpack_head(0xcc, 1, true, v, out, "");
}

void encode_string(Encoding e, std::string_view s, std::string& out) {
  if (e == Encoding::cbor) cbor_head(3, s.size(), out);
  else if (s.size() <= 31) out += static_cast<char>(0xa0 + s.size());
  else msgpack_head(0xd9, 1, false, s.size(), out, "bytes in a string");
  out += s;
}

void encode(Encoding e, const nlohmann::json& j, std::string& out) {
  if (e == Encoding::cbor) nlohmann::json::to_cbor(j, nlohmann::detail::output_adapter<char>(out));
  else nlohmann::json::to_msgpack(j, nlohmann::detail::output_adapter<char>(out));
}

}  // namespace apsolve::format_detail

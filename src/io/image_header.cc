#include "io/image_header.h"

#include <fmt/core.h>

#include <array>
#include <fstream>
#include <string>

#include "core/error.h"

namespace jointdq {
namespace {

// Reads n bytes at the stream's position into buf; false when the stream ends first.
bool Read(std::istream& in, std::uint8_t* buf, std::streamsize n) {
  in.read(reinterpret_cast<char*>(buf), n);
  return in.gcount() == n;
}

std::uint32_t Be16(const std::uint8_t* p) { return (std::uint32_t{p[0]} << 8) | p[1]; }
std::uint32_t Be32(const std::uint8_t* p) { return (Be16(p) << 16) | Be16(p + 2); }
std::uint32_t Le16(const std::uint8_t* p) { return (std::uint32_t{p[1]} << 8) | p[0]; }
std::uint32_t Le32(const std::uint8_t* p) { return (Le16(p + 2) << 16) | Le16(p); }
std::uint32_t Le24(const std::uint8_t* p) { return (std::uint32_t{p[2]} << 16) | Le16(p); }

std::optional<ImageHeaderSize> Png(std::istream& in) {
  std::array<std::uint8_t, 16> b{};  // after the 8-byte signature: IHDR length, type, w, h
  if (!Read(in, b.data(), 16) || std::string(b.begin() + 4, b.begin() + 8) != "IHDR") {
    return std::nullopt;
  }
  return ImageHeaderSize{Be32(&b[8]), Be32(&b[12])};
}

std::optional<ImageHeaderSize> Jpeg(std::istream& in) {
  // Markers after SOI: each FF xx, then (except standalone ones) a 16-bit length; the frame
  // header (SOF0-SOF15 but DHT C4, JPG C8, DAC CC) holds precision, height, width.
  for (int markers = 0; markers < 4096; ++markers) {
    std::array<std::uint8_t, 2> m{};
    if (!Read(in, m.data(), 2) || m[0] != 0xFF) return std::nullopt;
    while (m[1] == 0xFF) {  // fill bytes
      if (!Read(in, &m[1], 1)) return std::nullopt;
    }
    const std::uint8_t type = m[1];
    if (type == 0xD8 || type == 0x01 || (type >= 0xD0 && type <= 0xD7)) continue;
    if (type == 0xD9 || type == 0xDA) return std::nullopt;  // end, or scan data before a frame
    std::array<std::uint8_t, 2> len{};
    if (!Read(in, len.data(), 2) || Be16(len.data()) < 2) return std::nullopt;
    const std::uint32_t length = Be16(len.data());
    if (type >= 0xC0 && type <= 0xCF && type != 0xC4 && type != 0xC8 && type != 0xCC) {
      std::array<std::uint8_t, 5> f{};
      if (length < 7 || !Read(in, f.data(), 5)) return std::nullopt;
      return ImageHeaderSize{Be16(&f[3]), Be16(&f[1])};
    }
    in.seekg(length - 2, std::ios::cur);
    if (!in) return std::nullopt;
  }
  return std::nullopt;
}

std::optional<ImageHeaderSize> Bmp(std::istream& in) {
  std::array<std::uint8_t, 24> b{};  // after "BM": up to the width and height at 18 and 22
  if (!Read(in, b.data(), 24)) return std::nullopt;
  const auto w = static_cast<std::int32_t>(Le32(&b[16]));
  const auto h = static_cast<std::int32_t>(Le32(&b[20]));  // negative: stored top-down
  return ImageHeaderSize{w < 0 ? -std::int64_t{w} : w, h < 0 ? -std::int64_t{h} : h};
}

std::optional<ImageHeaderSize> Webp(std::istream& in) {
  std::array<std::uint8_t, 26> b{};  // after "RIFF": size, "WEBP", chunk type and size, payload
  if (!Read(in, b.data(), 26) || std::string(b.begin() + 4, b.begin() + 8) != "WEBP") {
    return std::nullopt;
  }
  const std::string chunk(b.begin() + 8, b.begin() + 12);
  const std::uint8_t* p = &b[16];  // the chunk's payload
  if (chunk == "VP8X") {
    return ImageHeaderSize{std::int64_t{Le24(p + 4)} + 1, std::int64_t{Le24(p + 7)} + 1};
  }
  if (chunk == "VP8L") {
    if (p[0] != 0x2F) return std::nullopt;
    const std::uint32_t bits = Le32(p + 1);
    return ImageHeaderSize{(bits & 0x3FFF) + 1, ((bits >> 14) & 0x3FFF) + 1};
  }
  if (chunk == "VP8 ") {  // frame tag (3 bytes), start code 9D 01 2A, 14-bit width and height
    if (p[3] != 0x9D || p[4] != 0x01 || p[5] != 0x2A) return std::nullopt;
    return ImageHeaderSize{Le16(p + 6) & 0x3FFF, Le16(p + 8) & 0x3FFF};
  }
  return std::nullopt;
}

std::optional<ImageHeaderSize> Tiff(std::istream& in, bool little) {
  auto u16 = [&](const std::uint8_t* p) { return little ? Le16(p) : Be16(p); };
  auto u32 = [&](const std::uint8_t* p) { return little ? Le32(p) : Be32(p); };
  std::array<std::uint8_t, 6> h{};  // after the byte order: 42, first IFD offset
  if (!Read(in, h.data(), 6) || u16(h.data()) != 42) return std::nullopt;
  in.seekg(u32(&h[2]), std::ios::beg);
  std::array<std::uint8_t, 2> n{};
  if (!in || !Read(in, n.data(), 2)) return std::nullopt;
  std::optional<std::int64_t> width, height;
  for (std::uint32_t i = 0; i < u16(n.data()) && i < 4096; ++i) {
    std::array<std::uint8_t, 12> e{};
    if (!Read(in, e.data(), 12)) return std::nullopt;
    const std::uint32_t tag = u16(&e[0]), type = u16(&e[2]);
    if (tag != 256 && tag != 257) continue;
    const std::int64_t v = type == 3 ? u16(&e[8]) : type == 4 ? u32(&e[8]) : -1;
    if (v < 0) return std::nullopt;
    (tag == 256 ? width : height) = v;
  }
  if (!width || !height) return std::nullopt;
  return ImageHeaderSize{*width, *height};
}

}  // namespace

std::optional<ImageHeaderSize> ReadImageHeaderSize(std::istream& in) {
  std::array<std::uint8_t, 8> sig{};
  if (!Read(in, sig.data(), 2)) return std::nullopt;
  if (sig[0] == 0xFF && sig[1] == 0xD8) return Jpeg(in);
  if (sig[0] == 'B' && sig[1] == 'M') return Bmp(in);
  if ((sig[0] == 'I' && sig[1] == 'I') || (sig[0] == 'M' && sig[1] == 'M')) {
    return Tiff(in, sig[0] == 'I');
  }
  if (!Read(in, &sig[2], 2)) return std::nullopt;
  if (std::string(sig.begin(), sig.begin() + 4) == "RIFF") return Webp(in);
  if (!Read(in, &sig[4], 4)) return std::nullopt;
  if (sig == std::array<std::uint8_t, 8>{0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'}) {
    return Png(in);
  }
  return std::nullopt;
}

void CheckImageSize(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return;  // missing or unreadable: the caller's decoder names the problem
  const std::optional<ImageHeaderSize> size = ReadImageHeaderSize(in);
  if (!size) return;
  if (size->width == 0 || size->height == 0) {
    throw FileError(
        path, fmt::format("its header states a {} x {} pixel picture", size->width, size->height));
  }
  // (A side alone over the limit is refused before the product, which could overflow.)
  if (size->width > kMaxImagePixels || size->height > kMaxImagePixels ||
      size->width * size->height > kMaxImagePixels) {
    throw FileError(path, fmt::format("is {} x {} pixels ({:.0f} megapixels), over the limit of "
                                      "{} megapixels jointdq reads",
                                      size->width, size->height,
                                      static_cast<double>(size->width) *
                                          static_cast<double>(size->height) / 1e6,
                                      kMaxImagePixels / 1'000'000));
  }
}

}  // namespace jointdq

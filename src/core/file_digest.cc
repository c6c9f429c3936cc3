#include "core/file_digest.h"

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <vector>

namespace jointdq {
namespace {

// SplitMix64's finaliser: every input bit reaches every output bit.
std::uint64_t Mix(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

}  // namespace

std::optional<std::string> FileDigest(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  constexpr size_t kBlock = 1 << 20;
  std::vector<char> buf(kBlock + 8);
  // Four lanes over consecutive words, so the multiplications overlap; the word's position
  // enters each lane's hash, so reordered words give another digest.
  std::uint64_t lane[4] = {0x243f6a8885a308d3ULL, 0x13198a2e03707344ULL, 0xa4093822299f31d0ULL,
                           0x082efa98ec4e6c89ULL};
  std::uint64_t index = 0, length = 0;
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(kBlock));
    const size_t n = static_cast<size_t>(in.gcount());
    if (n == 0) break;
    length += n;
    // Zero-pad the tail to whole words (the length, hashed at the end, tells the padding apart).
    const size_t words = (n + 7) / 8;
    std::memset(buf.data() + n, 0, words * 8 - n);
    for (size_t w = 0; w < words; ++w, ++index) {
      std::uint64_t v;
      std::memcpy(&v, buf.data() + 8 * w, 8);
      std::uint64_t& h = lane[index & 3];
      h = Mix(h ^ v ^ (index * 0x9e3779b97f4a7c15ULL));
    }
  }
  if (in.bad()) return std::nullopt;
  std::uint64_t h = Mix(length);
  for (std::uint64_t l : lane) h = Mix(h ^ l);
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  return std::string(hex);
}

}  // namespace jointdq

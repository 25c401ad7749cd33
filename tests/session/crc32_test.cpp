#include "session/crc32.h"

#include <gtest/gtest.h>

#include <random>
#include <string>
#include <vector>

namespace scanpaint::session {
namespace {

// Bit-at-a-time CRC-32 straight from the polynomial: the independent truth for the sliced tables.
std::uint32_t reference_crc32(const std::string& bytes) {
  std::uint32_t crc = 0xFFFFFFFFu;
  for (unsigned char b : bytes) {
    crc ^= b;
    for (int k = 0; k < 8; ++k) crc = (crc & 1u) ? 0xEDB88320u ^ (crc >> 1) : crc >> 1;
  }
  return ~crc;
}

TEST(Crc32, KnownCheckValues) {
  // The catalogued check value of CRC-32/ISO-HDLC (zlib, PNG).
  EXPECT_EQ(crc32("123456789", 9), 0xCBF43926u);
  EXPECT_EQ(crc32("", 0), 0u);
  EXPECT_EQ(crc32("The quick brown fox jumps over the lazy dog", 43), 0x414FA339u);
}

TEST(Crc32, MatchesBitwiseReferenceAtEveryLengthAndAlignment) {
  std::mt19937 rng(7);
  std::string data(300, '\0');
  for (char& c : data) c = static_cast<char>(rng());
  for (std::size_t start = 0; start < 9; ++start)
    for (std::size_t length = 0; start + length <= data.size(); length += 1 + length / 8) {
      const std::string piece = data.substr(start, length);
      ASSERT_EQ(crc32(piece.data(), piece.size()), reference_crc32(piece)) << start << " " << length;
    }
}

TEST(Crc32, ContinuesAcrossPieces) {
  const std::string a = "journal record ", b = "split anywhere";
  EXPECT_EQ(crc32(b.data(), b.size(), crc32(a.data(), a.size())), reference_crc32(a + b));
}

}  // namespace
}  // namespace scanpaint::session

#include "io/volume_file.h"

#include <gtest/gtest.h>

#include <random>
#include <string>
#include <vector>

#include "core/errors.h"
#include "expect_io_error.h"
#include "support/temp_dir.h"

namespace scanpaint::io {
namespace {

RgbaVolume random_volume(int nx, int ny, int nz, std::uint32_t seed) {
  std::mt19937 rng(seed);
  RgbaVolume v;
  v.nx = nx;
  v.ny = ny;
  v.nz = nz;
  v.voxels.resize(static_cast<std::size_t>(nx) * ny * nz);
  for (Rgba8& c : v.voxels)
    c = {static_cast<std::uint8_t>(rng()), static_cast<std::uint8_t>(rng()), static_cast<std::uint8_t>(rng()),
         static_cast<std::uint8_t>(rng())};
  return v;
}

std::vector<char> char_bytes(const std::string& s) { return {s.begin(), s.end()}; }

RgbaVolume volume_parse(const std::string& s) { return parse_volume(char_bytes(s), "v.vol"); }

TEST(VolumeFile, WritesTheDocumentedLayout) {
  const RgbaVolume v = random_volume(3, 4, 5, 1);
  const std::vector<char> bytes = encode_volume(v);
  const std::string header = "SCANPAINT_VOLUME 1 3 4 5 rgba8\n";
  ASSERT_EQ(bytes.size(), header.size() + 4 * 60);
  EXPECT_EQ(std::string(bytes.begin(), bytes.begin() + static_cast<long>(header.size())), header);
  // Voxel (x, y, z) at 4·(x + nx·(y + ny·z)) after the header, R G B A.
  for (int z = 0; z < 5; ++z)
    for (int y = 0; y < 4; ++y)
      for (int x = 0; x < 3; ++x) {
        const std::size_t at = header.size() + 4 * static_cast<std::size_t>(x + 3 * (y + 4 * z));
        const Rgba8 c = v.at(x, y, z);
        ASSERT_EQ(static_cast<std::uint8_t>(bytes[at]), c.r);
        ASSERT_EQ(static_cast<std::uint8_t>(bytes[at + 1]), c.g);
        ASSERT_EQ(static_cast<std::uint8_t>(bytes[at + 2]), c.b);
        ASSERT_EQ(static_cast<std::uint8_t>(bytes[at + 3]), c.a);
      }
}

TEST(VolumeFile, RoundTripsThroughMemoryAndDisk) {
  const RgbaVolume v = random_volume(7, 1, 3, 2);
  const RgbaVolume back = parse_volume(encode_volume(v), "m.vol");
  EXPECT_EQ(back.nx, 7);
  EXPECT_EQ(back.ny, 1);
  EXPECT_EQ(back.nz, 3);
  EXPECT_EQ(back.voxels, v.voxels);
  test::TempDir dir;
  write_volume_file(v, dir / "a.vol");
  const RgbaVolume disk = read_volume_file(dir / "a.vol");
  EXPECT_EQ(disk.voxels, v.voxels);
  EXPECT_EQ(disk.nx * disk.ny * disk.nz, 21);
}

TEST(VolumeFile, ReadsAHandWrittenFile) {
  std::string s = "SCANPAINT_VOLUME 1 2 1 1 rgba8\n";
  s += std::string("\x01\x02\x03\x04\xff\x00\x80\x10", 8);
  const RgbaVolume v = volume_parse(s);
  EXPECT_EQ(v.at(0, 0, 0), (Rgba8{1, 2, 3, 4}));
  EXPECT_EQ(v.at(1, 0, 0), (Rgba8{255, 0, 128, 16}));
}

TEST(VolumeFile, BadHeadersAreLocated) {
  const std::string voxel(4, '\0');
  EXPECT_IO_ERROR(volume_parse(""), "v.vol", "byte 0", "not a volume file");
  EXPECT_IO_ERROR(volume_parse("P6\n1 1\n255\n"), "v.vol", "byte 0", "not a volume file");
  EXPECT_IO_ERROR(volume_parse("SCANPAINT_VOLUMEX 1 1 1 1 rgba8\n" + voxel), "byte 0", "not a volume file");
  EXPECT_IO_ERROR(volume_parse("SCANPAINT_VOLUME 2 1 1 1 rgba8\n" + voxel), "byte 17", "version must be 1");
  EXPECT_IO_ERROR(volume_parse("SCANPAINT_VOLUME 1 1 0 1 rgba8\n"), "byte 21", "ny = 0");
  EXPECT_IO_ERROR(volume_parse("SCANPAINT_VOLUME 1 1 1 70000 rgba8\n"), "byte 23", "nz = 70000", "outside 1..65535");
  EXPECT_IO_ERROR(volume_parse("SCANPAINT_VOLUME 1 4x 1 1 rgba8\n" + voxel), "byte 19", "nx must be a decimal integer");
  EXPECT_IO_ERROR(volume_parse("SCANPAINT_VOLUME 1 -1 1 1 rgba8\n"), "byte 19", "nx must be a decimal integer");
  EXPECT_IO_ERROR(volume_parse("SCANPAINT_VOLUME 1 99999999999999999999 1 1 rgba8\n"), "nx must be a decimal integer");
  EXPECT_IO_ERROR(volume_parse("SCANPAINT_VOLUME 1 1 1 1 rgb8\n" + voxel), "byte 25", "sample type must be rgba8");
  EXPECT_IO_ERROR(volume_parse("SCANPAINT_VOLUME 1 1 1 rgba8\n" + voxel), "six fields");
  EXPECT_IO_ERROR(volume_parse("SCANPAINT_VOLUME 1  1 1 1 rgba8\n" + voxel), "six fields");
  EXPECT_IO_ERROR(volume_parse("SCANPAINT_VOLUME 1 1 1 1 rgba8 extra\n" + voxel), "six fields");
  // No newline within the first 128 bytes: garbage, not a header (and the search stops there).
  EXPECT_IO_ERROR(volume_parse("SCANPAINT_VOLUME 1 1 1 1 rgba8"), "byte 30", "no end");
  EXPECT_IO_ERROR(volume_parse("SCANPAINT_VOLUME " + std::string(200, '1')), "byte 128", "no end");
}

TEST(VolumeFile, TruncatedAndOverlongPayloads) {
  const RgbaVolume v = random_volume(2, 3, 4, 3);
  std::vector<char> bytes = encode_volume(v);
  const std::size_t header = bytes.size() - 96;
  std::vector<char> short_bytes(bytes.begin(), bytes.end() - 1);
  EXPECT_IO_ERROR(parse_volume(short_bytes, "t.vol"), "t.vol", "truncated", "need 96 bytes, the file has 95",
                  "byte " + std::to_string(bytes.size() - 1));
  bytes.push_back('x');
  bytes.push_back('y');
  EXPECT_IO_ERROR(parse_volume(bytes, "t.vol"), "2 bytes after the voxels", "byte " + std::to_string(header + 96));
}

TEST(VolumeFile, AbsurdSizesAreRefusedBeforeAllocating) {
  // 65535³ voxels would be a petabyte: refused from the header alone, whatever follows.
  EXPECT_IO_ERROR(volume_parse("SCANPAINT_VOLUME 1 65535 65535 65535 rgba8\n"), "larger than");
  // Within the limit but far more than the file holds: truncated, with no allocation of the promised size.
  EXPECT_IO_ERROR(volume_parse("SCANPAINT_VOLUME 1 4096 4096 16 rgba8\n" + std::string(64, '\0')), "truncated",
                  "need 1073741824 bytes, the file has 64");
}

TEST(VolumeFile, MissingFileAndBadVolumes) {
  test::TempDir dir;
  EXPECT_IO_ERROR(read_volume_file(dir / "none.vol"), "none.vol", "cannot open");
  RgbaVolume v = random_volume(2, 2, 2, 4);
  v.voxels.pop_back();
  EXPECT_THROW(encode_volume(v), InvalidInput);
  v = random_volume(1, 1, 1, 4);
  v.nx = 0;
  EXPECT_THROW(encode_volume(v), InvalidInput);
  EXPECT_THROW(write_volume_file(v, dir / "bad.vol"), InvalidInput);
  EXPECT_FALSE(std::filesystem::exists(dir / "bad.vol"));
}

}  // namespace
}  // namespace scanpaint::io

#include "io/volume_file.h"

#include <charconv>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "core/errors.h"
#include "io/byte_sink.h"
#include "io/mapped_file.h"

namespace scanpaint::io {
namespace {

static_assert(sizeof(Rgba8) == 4, "voxels are copied as packed RGBA8");

constexpr std::string_view kVolumeMagic = "SCANPAINT_VOLUME";
// A header longer than this is garbage, not a volume: stop looking for its newline.
constexpr std::size_t kMaxHeaderBytes = 128;

[[noreturn]] void fail(const std::filesystem::path& name, std::size_t byte, const std::string& message) {
  throw IoError(name, message, FileLocation{std::nullopt, byte});
}

struct Token {
  std::string_view text;
  std::size_t byte;
};

// The header line (without its '\n') split at single spaces; an empty token marks a doubled space.
std::vector<Token> split(std::string_view line) {
  std::vector<Token> tokens;
  std::size_t pos = 0;
  while (true) {
    const std::size_t stop = line.find(' ', pos);
    tokens.push_back({line.substr(pos, stop == std::string_view::npos ? std::string_view::npos : stop - pos), pos});
    if (stop == std::string_view::npos) return tokens;
    pos = stop + 1;
  }
}

int side(std::string_view text, const std::filesystem::path& name, std::size_t byte, const char* axis) {
  int value = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || ec != std::errc() || ptr != text.data() + text.size() || text[0] == '+' || text[0] == '-')
    fail(name, byte,
         std::string("volume size ") + axis + " must be a decimal integer, got \"" + std::string(text) + "\"");
  if (value < 1 || value > kMaxVolumeSide)
    fail(name, byte,
         std::string("volume size ") + axis + " = " + std::to_string(value) + " is outside 1.." +
             std::to_string(kMaxVolumeSide));
  return value;
}

void check_sizes(const RgbaVolume& v) {
  for (const int n : {v.nx, v.ny, v.nz})
    if (n < 1 || n > kMaxVolumeSide)
      throw InvalidInput("volume size " + std::to_string(v.nx) + "x" + std::to_string(v.ny) + "x" +
                         std::to_string(v.nz) + " is outside 1.." + std::to_string(kMaxVolumeSide) + " per side");
  const std::uint64_t count = std::uint64_t(v.nx) * std::uint64_t(v.ny) * std::uint64_t(v.nz);
  if (count > kMaxVolumeVoxels)
    throw InvalidInput("volume of " + std::to_string(count) + " voxels is larger than " +
                       std::to_string(kMaxVolumeVoxels));
  if (v.voxels.size() != count)
    throw InvalidInput("volume holds " + std::to_string(v.voxels.size()) + " voxels, its size says " +
                       std::to_string(count));
}

}  // namespace

RgbaVolume parse_volume(std::span<const char> bytes, const std::filesystem::path& name) {
  const std::string_view all(bytes.data(), bytes.size());
  const std::size_t newline = all.substr(0, kMaxHeaderBytes).find('\n');
  if (all.substr(0, kVolumeMagic.size()) != kVolumeMagic || (all.size() > kVolumeMagic.size() && all[kVolumeMagic.size()] != ' '))
    fail(name, 0, "not a volume file: it must start with \"SCANPAINT_VOLUME 1 <nx> <ny> <nz> rgba8\"");
  if (newline == std::string_view::npos)
    fail(name, std::min(all.size(), kMaxHeaderBytes), "volume header line has no end (truncated or garbled)");
  const std::string_view header = all.substr(0, newline + 1);
  const std::vector<Token> tokens = split(header.substr(0, newline));
  if (tokens.size() != 6)
    fail(name, 0,
         "volume header must be \"SCANPAINT_VOLUME 1 <nx> <ny> <nz> rgba8\" (six fields, single spaces), got " +
             std::to_string(tokens.size()) + " fields");
  if (tokens[1].text != "1")
    fail(name, tokens[1].byte, "volume version must be 1, got \"" + std::string(tokens[1].text) + "\"");
  RgbaVolume volume;
  volume.nx = side(tokens[2].text, name, tokens[2].byte, "nx");
  volume.ny = side(tokens[3].text, name, tokens[3].byte, "ny");
  volume.nz = side(tokens[4].text, name, tokens[4].byte, "nz");
  if (tokens[5].text != "rgba8")
    fail(name, tokens[5].byte, "volume sample type must be rgba8, got \"" + std::string(tokens[5].text) + "\"");
  const std::uint64_t count = std::uint64_t(volume.nx) * std::uint64_t(volume.ny) * std::uint64_t(volume.nz);
  if (count > kMaxVolumeVoxels)
    fail(name, 0, "volume of " + std::to_string(count) + " voxels is larger than " + std::to_string(kMaxVolumeVoxels));
  const std::uint64_t payload = all.size() - header.size();
  if (payload < 4 * count)
    fail(name, all.size(),
         "volume truncated: " + std::to_string(volume.nx) + "x" + std::to_string(volume.ny) + "x" +
             std::to_string(volume.nz) + " voxels need " + std::to_string(4 * count) + " bytes, the file has " +
             std::to_string(payload));
  if (payload > 4 * count)
    fail(name, header.size() + 4 * count,
         std::to_string(payload - 4 * count) + " bytes after the voxels (sizes wrong or file garbled)");
  volume.voxels.resize(count);
  std::memcpy(volume.voxels.data(), all.data() + header.size(), 4 * count);
  return volume;
}

RgbaVolume read_volume_file(const std::filesystem::path& path) {
  const MappedFile file(path);
  return parse_volume(file.bytes(), path);
}

std::vector<char> encode_volume(const RgbaVolume& volume) {
  check_sizes(volume);
  const std::string header = std::string(kVolumeMagic) + " 1 " + std::to_string(volume.nx) + " " + std::to_string(volume.ny) +
                             " " + std::to_string(volume.nz) + " rgba8\n";
  const char* voxels = reinterpret_cast<const char*>(volume.voxels.data());
  std::vector<char> bytes;
  bytes.reserve(header.size() + 4 * volume.voxels.size());
  bytes.insert(bytes.end(), header.begin(), header.end());
  bytes.insert(bytes.end(), voxels, voxels + 4 * volume.voxels.size());
  return bytes;
}

void write_volume_file(const RgbaVolume& volume, const std::filesystem::path& path) {
  const std::vector<char> bytes = encode_volume(volume);
  AtomicFile file(path);
  file.write(bytes.data(), bytes.size());
  file.commit();
}

}  // namespace scanpaint::io

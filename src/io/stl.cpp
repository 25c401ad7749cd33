// STL: read in ASCII and binary, written in binary (for monochrome printing). STL stores every triangle with
// its own three corners, so on reading the corners are welded by exact position (in order of first
// appearance) to give an indexed mesh. Facet normals are ignored on reading; they are often wrong and the mesh
// recomputes its own.

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "core/errors.h"
#include "core/memory.h"
#include "io/formats.h"
#include "io/text_io.h"

namespace scanpaint::io {
namespace {

static_assert(std::endian::native == std::endian::little, "binary STL is little-endian; add byte swapping");

constexpr std::size_t kStlHeaderBytes = 80;
constexpr std::size_t kPreambleBytes = kStlHeaderBytes + 4;
constexpr std::size_t kTriangleRecordBytes = 50;

// Open addressing on the position's bits; -0 and +0 weld (they compare equal), NaN never reaches it.
class VertexWelder {
 public:
  explicit VertexWelder(Mesh& mesh, std::size_t expected_vertices) : mesh_(mesh) {
    rehash(std::bit_ceil(std::max<std::size_t>(64, expected_vertices * 2)));
  }

  std::uint32_t index_of(const Vec3f& p) {
    std::size_t slot = hash(p) & mask_;
    for (;;) {
      const std::uint32_t index = slots_[slot];
      if (index == kEmpty) break;
      if (mesh_.positions[index] == p) return index;
      slot = (slot + 1) & mask_;
    }
    const auto index = static_cast<std::uint32_t>(mesh_.positions.size());
    mesh_.positions.push_back(p);
    slots_[slot] = index;
    if (mesh_.positions.size() * 2 > slots_.size()) rehash(slots_.size() * 2);
    return index;
  }

 private:
  static constexpr std::uint32_t kEmpty = UINT32_MAX;

  static std::size_t hash(const Vec3f& p) {
    // Adding +0 turns -0 into +0 so that equal positions hash equally.
    std::uint64_t h = std::bit_cast<std::uint32_t>(p.x() + 0.0f);
    h = h * 0x9E3779B97F4A7C15ull ^ std::bit_cast<std::uint32_t>(p.y() + 0.0f);
    h = h * 0xC2B2AE3D27D4EB4Full ^ std::bit_cast<std::uint32_t>(p.z() + 0.0f);
    h *= 0x165667B19E3779F9ull;
    return static_cast<std::size_t>(h ^ (h >> 29));
  }

  void rehash(std::size_t capacity) {
    std::vector<std::uint32_t> fresh;
    fresh.reserve(capacity);
    advise_huge_pages(fresh.data(), capacity * sizeof(std::uint32_t));
    fresh.assign(capacity, kEmpty);
    slots_.swap(fresh);
    mask_ = capacity - 1;
    for (std::uint32_t i = 0; i < mesh_.positions.size(); ++i) {
      std::size_t slot = hash(mesh_.positions[i]) & mask_;
      while (slots_[slot] != kEmpty) slot = (slot + 1) & mask_;
      slots_[slot] = i;
    }
  }

  Mesh& mesh_;
  std::vector<std::uint32_t> slots_;
  std::size_t mask_ = 0;
};

bool starts_with_solid(std::span<const char> bytes) {
  std::size_t i = 0;
  while (i < bytes.size() && text_io::is_space(bytes[i])) ++i;
  return bytes.size() - i >= 5 && std::memcmp(bytes.data() + i, "solid", 5) == 0;
}

// Binary float data almost always contains control bytes (zeros at least); text never does.
bool is_text(std::span<const char> bytes) {
  for (char c : bytes) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 && !text_io::is_space(c)) return false;
  }
  return true;
}

Mesh read_binary_stl(std::span<const char> bytes, std::uint32_t triangle_count, const std::filesystem::path& name,
                     const ReadOptions& options) {
  Mesh mesh;
  mesh.triangles.reserve(triangle_count);
  // A closed mesh has about half as many vertices as triangles.
  mesh.positions.reserve(triangle_count / 2 + 3);
  advise_huge_pages(mesh.triangles.data(), mesh.triangles.capacity() * sizeof(Triangle));
  advise_huge_pages(mesh.positions.data(), mesh.positions.capacity() * sizeof(Vec3f));
  VertexWelder welder(mesh, triangle_count / 2 + 3);
  constexpr std::uint32_t kReportEvery = 1u << 18;
  for (std::uint32_t t = 0; t < triangle_count; ++t) {
    if (t % kReportEvery == 0) report(options.progress, "reading STL", static_cast<double>(t) / triangle_count);
    const std::size_t record = kPreambleBytes + std::size_t{t} * kTriangleRecordBytes;
    float corners[9];
    std::memcpy(corners, bytes.data() + record + 12, sizeof corners);  // after the facet normal
    Triangle triangle;
    for (int c = 0; c < 3; ++c) {
      for (int k = 0; k < 3; ++k) {
        if (!std::isfinite(corners[3 * c + k])) {
          const std::size_t offset = record + 12 + sizeof(float) * static_cast<std::size_t>(3 * c + k);
          throw IoError(name, "non-finite coordinate in triangle " + std::to_string(t), {{}, offset});
        }
      }
      triangle[c] = welder.index_of(Vec3f(corners[3 * c], corners[3 * c + 1], corners[3 * c + 2]));
    }
    mesh.triangles.push_back(triangle);
  }
  report(options.progress, "reading STL", 1.0);
  return mesh;
}

bool keyword_is(std::string_view token, std::string_view keyword) {
  if (token.size() != keyword.size()) return false;
  for (std::size_t i = 0; i < token.size(); ++i) {
    const char lower = (token[i] >= 'A' && token[i] <= 'Z') ? static_cast<char>(token[i] - 'A' + 'a') : token[i];
    if (lower != keyword[i]) return false;
  }
  return true;
}

class AsciiStlReader {
 public:
  AsciiStlReader(std::span<const char> bytes, const std::filesystem::path& name, const ReadOptions& options)
      // STL has no comments; '\n' as the comment character never matches anything else.
      : scan_(bytes, name, '\n'), options_(options), welder_(mesh_, bytes.size() / 512 + 3) {}

  Mesh read() {
    while (scan_.skip_to_content()) {
      scan_.report_progress(options_.progress, "reading STL");
      const std::string_view token = scan_.token();
      if (keyword_is(token, "solid") || keyword_is(token, "endsolid")) {
        scan_.next_line();  // the rest of the line is the solid's name
      } else if (keyword_is(token, "facet")) {
        read_facet();
      } else {
        scan_.fail("expected 'facet' or 'endsolid', found " + text_io::quote(token));
      }
    }
    report(options_.progress, "reading STL", 1.0);
    return std::move(mesh_);
  }

 private:
  std::string_view next(std::string_view what) {
    if (!scan_.skip_to_content()) {
      scan_.fail("unexpected end of file in the facet that starts at line " + std::to_string(facet_line_) +
                 ", expected " + std::string(what));
    }
    return scan_.token();
  }

  void expect(std::string_view keyword) {
    const std::string quoted = text_io::quote(keyword);
    const std::string_view token = next(quoted);
    if (!keyword_is(token, keyword)) scan_.fail("expected " + quoted + ", found " + text_io::quote(token));
  }

  void read_facet() {
    facet_line_ = scan_.line();
    expect("normal");
    // Normals are not used, and some writers put "nan" in them for degenerate facets.
    for (int k = 0; k < 3; ++k) next("the facet normal");
    expect("outer");
    expect("loop");
    corners_.clear();
    for (;;) {
      const std::string_view token = next("'vertex' or 'endloop'");
      if (keyword_is(token, "endloop")) break;
      if (!keyword_is(token, "vertex")) {
        scan_.fail("expected 'vertex' or 'endloop', found " + text_io::quote(token));
      }
      float xyz[3];
      for (float& value : xyz) value = scan_.parse_coordinate(next("a vertex coordinate"));
      corners_.push_back(welder_.index_of(Vec3f(xyz[0], xyz[1], xyz[2])));
    }
    if (corners_.size() < 3) {
      scan_.fail("a facet needs at least 3 vertices, found " + std::to_string(corners_.size()));
    }
    expect("endfacet");
    for (std::size_t i = 1; i + 1 < corners_.size(); ++i) {
      mesh_.triangles.push_back({corners_[0], corners_[i], corners_[i + 1]});
    }
  }

  text_io::Scanner scan_;
  const ReadOptions& options_;
  Mesh mesh_;
  VertexWelder welder_;
  std::vector<std::uint32_t> corners_;
  std::uint64_t facet_line_ = 0;
};

}  // namespace

Mesh read_stl(std::span<const char> bytes, const std::filesystem::path& name, const ReadOptions& options) {
  const bool solid = starts_with_solid(bytes);
  if (bytes.size() >= kPreambleBytes) {
    std::uint32_t triangle_count = 0;
    std::memcpy(&triangle_count, bytes.data() + kStlHeaderBytes, sizeof triangle_count);
    const std::uint64_t expected = kPreambleBytes + std::uint64_t{triangle_count} * kTriangleRecordBytes;
    // Binary files may also begin with "solid", so the size decides; a text file whose size happens to
    // match is still text.
    if (expected == bytes.size() && !(solid && is_text(bytes))) {
      return read_binary_stl(bytes, triangle_count, name, options);
    }
    if (!solid || !is_text(bytes.first(kPreambleBytes))) {
      const std::string problem = expected > bytes.size() ? "truncated binary STL: " : "binary STL: ";
      throw IoError(name,
                    problem + "the header declares " + std::to_string(triangle_count) + " triangles (" +
                        std::to_string(expected) + " bytes) but the file has " + std::to_string(bytes.size()) +
                        " bytes",
                    {{}, kStlHeaderBytes});
    }
  } else if (!solid) {
    throw IoError(name,
                  "truncated binary STL: " + std::to_string(bytes.size()) + " bytes, shorter than the " +
                      std::to_string(kPreambleBytes) + "-byte header",
                  {{}, bytes.size()});
  }
  return AsciiStlReader(bytes, name, options).read();
}

}  // namespace scanpaint::io

namespace scanpaint::io {

void write_stl(const Mesh& mesh, ByteSink& sink, const WriteOptions& options) {
  mesh.validate();
  if (mesh.face_count() > UINT32_MAX) throw InvalidInput("binary STL holds at most 4,294,967,295 triangles");
  // The header must not begin with "solid", or readers that trust it would take the file for ASCII.
  char header[kStlHeaderBytes] = {};
  const std::string_view banner = "binary STL written by scanpaint";
  std::memcpy(header, banner.data(), banner.size());
  sink.write(header, sizeof header);
  const auto count = static_cast<std::uint32_t>(mesh.face_count());
  sink.write(&count, sizeof count);
  constexpr std::size_t kBatch = 4096;
  std::vector<char> batch;
  batch.reserve(kBatch * kTriangleRecordBytes);
  const auto put_vector = [&batch](const Vec3f& v) {
    const float xyz[3] = {v.x(), v.y(), v.z()};
    const char* bytes = reinterpret_cast<const char*>(xyz);
    batch.insert(batch.end(), bytes, bytes + sizeof xyz);
  };
  for (std::size_t f = 0; f < mesh.face_count(); ++f) {
    if (f % (std::size_t{1} << 20) == 0) report(options.progress, "writing STL", static_cast<double>(f) / count);
    const Triangle& t = mesh.triangles[f];
    // The file's own coordinates (for a shifted mesh, rounded to float: STL has nothing finer).
    const Vec3d a = file_position(mesh, t[0]), b = file_position(mesh, t[1]), c = file_position(mesh, t[2]);
    const Vec3d n = (b - a).cross(c - a);
    const double length = n.norm();
    put_vector(length > 0 && std::isfinite(length) ? Vec3f((n / length).cast<float>()) : Vec3f::Zero());
    put_vector(a.cast<float>());
    put_vector(b.cast<float>());
    put_vector(c.cast<float>());
    batch.push_back(0);  // attribute byte count
    batch.push_back(0);
    if (batch.size() >= kBatch * kTriangleRecordBytes) {
      sink.write(batch.data(), batch.size());
      batch.clear();
    }
  }
  sink.write(batch.data(), batch.size());
  report(options.progress, "writing STL", 1.0);
}

}  // namespace scanpaint::io

// Wavefront OBJ: only `v` (with the common `v x y z r g b` colour extension) and `f` carry data for us;
// every other statement (vn, vt, g, o, s, usemtl, mtllib, l, p, ...) is skipped. Vertices are kept exactly
// as the `v` lines give them: faces use only the position index of each `v/vt/vn` corner, so nothing is
// split or reordered by normal or texture indices.

#include <array>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "core/errors.h"
#include "core/memory.h"
#include "io/formats.h"
#include "io/text_io.h"

namespace scanpaint {
namespace {

struct ObjLineCounts {
  std::size_t vertices = 0;
  std::size_t faces = 0;
};

// One memchr pass (much faster than parsing) so the arrays are allocated once at their final size: a
// 1 GB file then needs about its mesh's size in memory, not twice that from vector doubling.
ObjLineCounts count_statements(std::span<const char> bytes) {
  ObjLineCounts counts;
  const char* p = bytes.data();
  const char* const end = p + bytes.size();
  while (p != end) {
    while (p != end && text_io::is_blank(*p)) ++p;
    if (end - p >= 2 && text_io::is_blank(p[1])) {
      if (*p == 'v') ++counts.vertices;
      if (*p == 'f') ++counts.faces;
    }
    const void* newline = std::memchr(p, '\n', static_cast<std::size_t>(end - p));
    p = newline ? static_cast<const char*>(newline) + 1 : end;
  }
  return counts;
}

class ObjReader {
 public:
  ObjReader(std::span<const char> bytes, const std::filesystem::path& name, const ReadOptions& options)
      : scan_(bytes, name, '#', /*line_continuations=*/true), options_(options) {
    const ObjLineCounts counts = count_statements(bytes);
    mesh_.positions.reserve(counts.vertices);
    mesh_.triangles.reserve(counts.faces);
    advise_huge_pages(mesh_.positions.data(), mesh_.positions.capacity() * sizeof(Vec3f));
    advise_huge_pages(mesh_.triangles.data(), mesh_.triangles.capacity() * sizeof(Triangle));
    expected_vertices_ = counts.vertices;
  }

  Mesh read() {
    while (scan_.skip_to_content()) {
      scan_.report_progress(options_.progress, "reading OBJ");
      const std::string_view keyword = scan_.token();
      if (keyword == "v") {
        read_vertex();
      } else if (keyword == "f") {
        read_face();
      }
      scan_.next_line();
    }
    if (max_index_line_ != 0 && max_index_ >= mesh_.positions.size()) {
      scan_.fail_at_line(max_index_line_, "face index " + std::to_string(max_index_ + 1) + " out of range (" +
                                              std::to_string(mesh_.positions.size()) + " vertices)");
    }
    report(options_.progress, "reading OBJ", 1.0);
    return std::move(mesh_);
  }

 private:
  void read_vertex() {
    std::array<float, 6> values{};
    std::size_t count = 0;
    for (std::string_view t = scan_.token(); !t.empty(); t = scan_.token()) {
      if (count == values.size()) {
        scan_.fail("a 'v' line has more than 6 numbers (expected x y z [w] or x y z r g b)");
      }
      // x y z [w] [r g b]: a fourth number alone is the rational weight, which polygons do not use.
      values[count++] = scan_.parse_coordinate(t);
    }
    if (count < 3) scan_.fail("a 'v' line needs x y z, found " + std::to_string(count) + " numbers");
    if (count != 3 && count != 4 && count != 6) {
      scan_.fail("a 'v' line has " + std::to_string(count) + " numbers (expected x y z [w] or x y z r g b)");
    }
    mesh_.positions.emplace_back(values[0], values[1], values[2]);
    if (count == 6) {
      Rgba8 color;
      std::uint8_t* channels[3] = {&color.r, &color.g, &color.b};
      for (int c = 0; c < 3; ++c) {
        if (!text_io::unit_float_to_byte(values[3 + c], *channels[c])) {
          scan_.fail("vertex colour component " + std::to_string(values[3 + c]) + " is outside [0, 1]");
        }
      }
      if (mesh_.colors.empty()) {
        mesh_.colors.reserve(expected_vertices_);
        advise_huge_pages(mesh_.colors.data(), mesh_.colors.capacity() * sizeof(Rgba8));
        mesh_.colors.resize(mesh_.positions.size() - 1, kDefaultColor);
      }
      mesh_.colors.push_back(color);
    } else if (!mesh_.colors.empty()) {
      mesh_.colors.push_back(kDefaultColor);
    }
  }

  // One corner: `v`, `v/vt`, `v//vn` or `v/vt/vn`; only v is used, the others must still be integers.
  std::uint32_t corner_index(std::string_view corner) {
    const std::size_t slash = corner.find('/');
    const std::string_view position = corner.substr(0, slash);
    std::int64_t index = 0;
    if (!text_io::parse_integer(position, index)) scan_.fail("malformed face index " + text_io::quote(corner));
    if (slash != std::string_view::npos) check_attribute_indices(corner, corner.substr(slash + 1));
    if (index == 0) scan_.fail("face index 0 (OBJ indices start at 1)");
    const std::size_t defined = mesh_.positions.size();
    if (index < 0) {
      // Relative: -1 is the most recently defined vertex.
      if (static_cast<std::uint64_t>(-(index + 1)) >= defined) {
        scan_.fail("relative face index " + std::to_string(index) + " out of range (" + std::to_string(defined) +
                   " vertices defined so far)");
      }
      return static_cast<std::uint32_t>(static_cast<std::int64_t>(defined) + index);
    }
    // Positive indices may refer to vertices defined further down; checked once all are read.
    if (index > std::int64_t{UINT32_MAX}) {
      scan_.fail("face index " + std::to_string(index) + " out of range");
    }
    const auto zero_based = static_cast<std::uint32_t>(index - 1);
    if (max_index_line_ == 0 || zero_based > max_index_) {
      max_index_ = zero_based;
      max_index_line_ = scan_.line();
    }
    return zero_based;
  }

  void check_attribute_indices(std::string_view corner, std::string_view rest) {
    const std::size_t slash = rest.find('/');
    const std::string_view texture = rest.substr(0, slash);
    std::int64_t ignored = 0;
    if (!texture.empty() && !text_io::parse_integer(texture, ignored)) {
      scan_.fail("malformed face index " + text_io::quote(corner));
    }
    if (slash == std::string_view::npos) return;
    const std::string_view normal = rest.substr(slash + 1);
    if (normal.empty() || !text_io::parse_integer(normal, ignored)) {
      scan_.fail("malformed face index " + text_io::quote(corner));
    }
  }

  void read_face() {
    corners_.clear();
    for (std::string_view t = scan_.token(); !t.empty(); t = scan_.token()) corners_.push_back(corner_index(t));
    if (corners_.size() < 3) {
      scan_.fail("a face needs at least 3 vertices, found " + std::to_string(corners_.size()));
    }
    // Fan triangulation keeps the polygon's winding.
    for (std::size_t i = 1; i + 1 < corners_.size(); ++i) {
      mesh_.triangles.push_back({corners_[0], corners_[i], corners_[i + 1]});
    }
  }

  text_io::Scanner scan_;
  const ReadOptions& options_;
  Mesh mesh_;
  std::size_t expected_vertices_ = 0;
  std::vector<std::uint32_t> corners_;
  std::uint32_t max_index_ = 0;
  std::uint64_t max_index_line_ = 0;  // 0: no positive index seen yet
};

}  // namespace

Mesh read_obj(std::span<const char> bytes, const std::filesystem::path& name, const ReadOptions& options) {
  return ObjReader(bytes, name, options).read();
}

void write_obj(const Mesh& mesh, ByteSink& sink, const WriteOptions& options) {
  mesh.validate();
  auto writer = std::make_unique<text_io::TextWriter>(sink);
  writer->text("# scanpaint: ");
  writer->integer(mesh.vertex_count());
  writer->text(" vertices, ");
  writer->integer(mesh.face_count());
  writer->text(" faces\n");
  const std::size_t total = mesh.vertex_count() + mesh.face_count();
  constexpr std::size_t kReportEvery = std::size_t{1} << 20;
  for (std::size_t i = 0; i < mesh.vertex_count(); ++i) {
    if (i % kReportEvery == 0) report(options.progress, "writing OBJ", static_cast<double>(i) / total);
    writer->text("v ");
    text_io::write_position(*writer, mesh, i);
    if (mesh.has_colors()) {
      const Rgba8 c = mesh.colors[i];
      writer->character(' ');
      writer->unit_fraction(c.r);
      writer->character(' ');
      writer->unit_fraction(c.g);
      writer->character(' ');
      writer->unit_fraction(c.b);
    }
    writer->character('\n');
  }
  for (std::size_t f = 0; f < mesh.face_count(); ++f) {
    if (f % kReportEvery == 0) {
      report(options.progress, "writing OBJ", static_cast<double>(mesh.vertex_count() + f) / total);
    }
    const Triangle& t = mesh.triangles[f];
    writer->text("f ");
    writer->integer(std::uint64_t{t[0]} + 1);
    writer->character(' ');
    writer->integer(std::uint64_t{t[1]} + 1);
    writer->character(' ');
    writer->integer(std::uint64_t{t[2]} + 1);
    writer->character('\n');
  }
  writer->flush();
  report(options.progress, "writing OBJ", 1.0);
}

}  // namespace scanpaint

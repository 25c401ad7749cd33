// Geomview OFF and its variants [ST][C][N]OFF: a header with vertex, face and edge counts, one vertex per
// line (x y z [nx ny nz] [r g b [a]] [s t]) and one face per line (n i0 ... in-1 [face colour]).
// Vertex and face records are read a line at a time so that the optional colour is recognised by its
// number of components, as every OFF writer in practice lays them out. '#' starts a comment anywhere,
// even right after a number ("0#red", as in CGAL's sample files). A file whose data follows the counts on
// the header line (OFF written on one line) is read as a stream of tokens instead: a vertex is then
// exactly its numbers (COFF: r g b a, four components, as Geomview defines it) and a face has no colour.

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/errors.h"
#include "core/memory_budget.h"
#include "core/memory.h"
#include "io/formats.h"
#include "io/text_io.h"

namespace scanpaint::io {
namespace {

struct OffVariant {
  bool colors = false;
  bool normals = false;
  bool texture_coordinates = false;
};

// The keyword is [ST][C][N]OFF; returns false if the token is not an OFF keyword at all (the keyword is
// optional, so the token may be the vertex count).
bool parse_keyword(std::string_view token, OffVariant& variant, const text_io::Scanner& scan) {
  if (token.size() < 3 || token.substr(token.size() - 3) != "OFF") return false;
  std::string_view prefix = token.substr(0, token.size() - 3);
  if (prefix.starts_with("ST")) {
    variant.texture_coordinates = true;
    prefix.remove_prefix(2);
  }
  if (prefix.starts_with("C")) {
    variant.colors = true;
    prefix.remove_prefix(1);
  }
  if (prefix.starts_with("N")) {
    variant.normals = true;
    prefix.remove_prefix(1);
  }
  if (!prefix.empty()) {
    scan.fail("unsupported OFF variant " + text_io::quote(token) + " (4OFF and nOFF are not supported)");
  }
  return true;
}

std::uint64_t parse_count(std::string_view token, std::string_view what, const text_io::Scanner& scan) {
  std::uint64_t value = 0;
  if (!text_io::parse_integer(token, value)) scan.fail("malformed " + std::string(what) + " " + text_io::quote(token));
  return value;
}

bool looks_like_float(std::string_view token) { return token.find_first_of(".eEnNiI") != std::string_view::npos; }

class OffReader {
 public:
  OffReader(std::span<const char> bytes, const std::filesystem::path& name, const ReadOptions& options)
      : scan_(bytes, name, '#', /*line_continuations=*/false, /*comment_ends_tokens=*/true), options_(options) {}

  Mesh read() {
    read_header();
    if (stream_) return read_stream();
    for (std::uint64_t i = 0; i < vertex_count_; ++i) {
      if (!scan_.skip_to_content()) {
        scan_.fail("unexpected end of file after " + std::to_string(i) + " of " + std::to_string(vertex_count_) +
                   " vertices");
      }
      read_vertex(i);
      scan_.next_line();
      scan_.report_progress(options_.progress, "reading OFF");
    }
    for (std::uint64_t f = 0; f < face_count_; ++f) {
      if (!scan_.skip_to_content()) {
        scan_.fail("unexpected end of file after " + std::to_string(f) + " of " + std::to_string(face_count_) +
                   " faces");
      }
      read_face();
      scan_.next_line();
      scan_.report_progress(options_.progress, "reading OFF");
    }
    report(options_.progress, "reading OFF", 1.0);
    return std::move(mesh_);
  }

 private:
  std::string_view header_token(std::string_view what) {
    if (!scan_.skip_to_content()) scan_.fail("unexpected end of file in the header, expected " + std::string(what));
    return scan_.token();
  }

  void read_header() {
    std::string_view token = header_token("OFF or the vertex count");
    if (parse_keyword(token, variant_, scan_)) {
      if (const std::string_view next = scan_.token(); next == "BINARY") {
        scan_.fail("binary OFF is not supported");
      } else if (!next.empty()) {
        token = next;  // counts on the keyword's line
      } else {
        token = header_token("the vertex count");
      }
    }
    vertex_count_ = parse_count(token, "vertex count", scan_);
    face_count_ = parse_count(header_token("the face count"), "face count", scan_);
    // The edge count is required by the format but unused; some writers leave it out.
    if (const std::string_view edges = scan_.token(); !edges.empty()) parse_count(edges, "edge count", scan_);
    // Data after the counts on the same line: the records are not laid out one a line.
    stream_ = !scan_.at_line_end();
    header_line_ = scan_.line();
    if (!stream_) scan_.next_line();
    check_counts_fit();
    if (options_.check_memory) {
      const std::uint64_t per_vertex = sizeof(Vec3f) + (variant_.normals ? sizeof(Vec3f) : 0) + sizeof(Rgba8);
      check_bytes_fit(vertex_count_ * per_vertex + face_count_ * sizeof(Triangle),
                      scan_.name().string(),
                      "the " + std::to_string(vertex_count_) + " vertices and " + std::to_string(face_count_) +
                          " faces its header announces",
                      options_.available_memory_bytes);
    }
    mesh_.positions.reserve(vertex_count_);
    mesh_.triangles.reserve(face_count_);
    advise_huge_pages(mesh_.positions.data(), mesh_.positions.capacity() * sizeof(Vec3f));
    advise_huge_pages(mesh_.triangles.data(), mesh_.triangles.capacity() * sizeof(Triangle));
    if (variant_.normals) mesh_.normals.reserve(vertex_count_);
  }

  // Refuse absurd counts before allocating: the shortest vertex line is "0 0 0\n" (2 bytes a number), the
  // shortest face "3 0 1 2\n".
  void check_counts_fit() const {
    const std::uint64_t available = scan_.remaining() + 1;  // the last line may lack its newline
    const std::uint64_t vertex_bytes = 2 * (3 + (variant_.normals ? 3 : 0) + (variant_.texture_coordinates ? 2 : 0));
    constexpr std::uint64_t kFaceBytes = 8;
    const bool fits = vertex_count_ <= available / vertex_bytes && face_count_ <= available / kFaceBytes &&
                      vertex_count_ * vertex_bytes + face_count_ * kFaceBytes <= available;
    if (!fits) {
      scan_.fail_at_line(header_line_, "header declares " + std::to_string(vertex_count_) + " vertices and " +
                                               std::to_string(face_count_) + " faces, more than the " +
                                               std::to_string(scan_.remaining()) + " bytes that follow can hold");
    }
    if (vertex_count_ > UINT32_MAX) {
      scan_.fail_at_line(header_line_, "more than 2^32 vertices are not supported");
    }
  }

  // The next token wherever it is, across line ends and comments.
  std::string_view stream_token(std::string_view what) {
    if (scan_.at_line_end() && !scan_.skip_to_content()) {
      scan_.fail("unexpected end of file, expected " + std::string(what));
    }
    return scan_.token();
  }

  Mesh read_stream() {
    for (std::uint64_t i = 0; i < vertex_count_; ++i) {
      const auto coordinate = [&](const char* what) { return scan_.parse_coordinate(stream_token(what)); };
      const float x = coordinate("x");
      const float y = coordinate("y");
      const float z = coordinate("z");
      mesh_.positions.emplace_back(x, y, z);
      if (variant_.normals) {
        const float nx = coordinate("nx");
        const float ny = coordinate("ny");
        const float nz = coordinate("nz");
        const Vec3f n(nx, ny, nz);
        mesh_.normals.push_back(n.norm() > 0 ? Vec3f(n.normalized()) : Vec3f::Zero());
      }
      if (variant_.colors) {
        std::array<std::string_view, 4> rgba;
        for (std::string_view& component : rgba) component = stream_token("a colour component");
        if (mesh_.colors.empty()) mesh_.colors.reserve(vertex_count_);
        mesh_.colors.push_back(parse_color(rgba));
      }
      if (variant_.texture_coordinates) {
        coordinate("s");
        coordinate("t");
      }
      scan_.report_progress(options_.progress, "reading OFF");
    }
    for (std::uint64_t f = 0; f < face_count_; ++f) {
      const std::string_view count_token = stream_token("a face vertex count");
      const std::uint64_t count = parse_count(count_token, "face vertex count", scan_);
      if (count < 3) scan_.fail("a face needs at least 3 vertices, found " + std::to_string(count));
      corners_.clear();
      for (std::uint64_t i = 0; i < count; ++i) corners_.push_back(face_index(stream_token("a face index")));
      fan_triangulate();
      scan_.report_progress(options_.progress, "reading OFF");
    }
    if (scan_.skip_to_content()) {
      scan_.fail("unexpected text after the last face (" + std::to_string(face_count_) + " declared)");
    }
    report(options_.progress, "reading OFF", 1.0);
    return std::move(mesh_);
  }

  std::uint32_t face_index(std::string_view token) const {
    std::uint64_t index = 0;
    if (!text_io::parse_integer(token, index)) scan_.fail("malformed face index " + text_io::quote(token));
    if (index >= vertex_count_) {
      scan_.fail("face index " + std::to_string(index) + " out of range (" + std::to_string(vertex_count_) +
                 " vertices)");
    }
    return static_cast<std::uint32_t>(index);
  }

  void fan_triangulate() {
    for (std::size_t i = 1; i + 1 < corners_.size(); ++i) {
      mesh_.triangles.push_back({corners_[0], corners_[i], corners_[i + 1]});
    }
  }

  void read_vertex(std::uint64_t index) {
    const float x = scan_.require_coordinate("x");
    const float y = scan_.require_coordinate("y");
    const float z = scan_.require_coordinate("z");
    mesh_.positions.emplace_back(x, y, z);
    if (variant_.normals) {
      const float nx = scan_.require_coordinate("nx");
      const float ny = scan_.require_coordinate("ny");
      const float nz = scan_.require_coordinate("nz");
      const Vec3f n(nx, ny, nz);
      mesh_.normals.push_back(n.norm() > 0 ? Vec3f(n.normalized()) : Vec3f::Zero());
    }
    std::array<std::string_view, 6> rest;
    std::size_t count = 0;
    for (std::string_view t = scan_.token(); !t.empty(); t = scan_.token()) {
      if (count == rest.size()) scan_.fail("too many numbers on a vertex line");
      rest[count++] = t;
    }
    if (variant_.texture_coordinates) {
      if (count < 2) scan_.fail("missing texture coordinates s t");
      count -= 2;
    }
    if (count == 0) {
      if (!mesh_.colors.empty()) mesh_.colors.push_back(kDefaultColor);
      return;
    }
    if (count != 3 && count != 4) {
      scan_.fail("a vertex colour needs 3 or 4 components, found " + std::to_string(count));
    }
    if (mesh_.colors.empty()) {
      mesh_.colors.reserve(vertex_count_);
      advise_huge_pages(mesh_.colors.data(), mesh_.colors.capacity() * sizeof(Rgba8));
      mesh_.colors.resize(index, kDefaultColor);
    }
    mesh_.colors.push_back(parse_color(std::span(rest.data(), count)));
  }

  // Integers are 0..255; a component written as a float (a '.' or an exponent) makes the colour 0..1.
  Rgba8 parse_color(std::span<const std::string_view> components) const {
    bool floats = false;
    for (std::string_view c : components) floats = floats || looks_like_float(c);
    std::array<std::uint8_t, 4> bytes = {255, 255, 255, 255};
    for (std::size_t i = 0; i < components.size(); ++i) {
      if (floats) {
        float value = 0;
        if (text_io::parse_float(components[i], value) != text_io::NumberStatus::ok) {
          scan_.fail("malformed colour component " + text_io::quote(components[i]));
        }
        if (!text_io::unit_float_to_byte(value, bytes[i])) {
          scan_.fail("colour component " + text_io::quote(components[i]) + " is outside [0, 1]");
        }
      } else {
        int value = 0;
        if (!text_io::parse_integer(components[i], value)) {
          scan_.fail("malformed colour component " + text_io::quote(components[i]));
        }
        if (value < 0 || value > 255) {
          scan_.fail("colour component " + text_io::quote(components[i]) + " is outside 0..255");
        }
        bytes[i] = static_cast<std::uint8_t>(value);
      }
    }
    return {bytes[0], bytes[1], bytes[2], bytes[3]};
  }

  void read_face() {
    const std::string_view count_token = scan_.token();
    const std::uint64_t count = parse_count(count_token, "face vertex count", scan_);
    if (count < 3) scan_.fail("a face needs at least 3 vertices, found " + std::to_string(count));
    corners_.clear();
    for (std::uint64_t i = 0; i < count; ++i) {
      const std::string_view token = scan_.token();
      if (token.empty()) {
        scan_.fail("face declares " + std::to_string(count) + " vertices but the line has " + std::to_string(i));
      }
      corners_.push_back(face_index(token));
    }
    // Anything after the indices is the optional face colour, which the mesh does not keep.
    fan_triangulate();
  }

  text_io::Scanner scan_;
  const ReadOptions& options_;
  OffVariant variant_;
  std::uint64_t vertex_count_ = 0;
  std::uint64_t face_count_ = 0;
  std::uint64_t header_line_ = 0;
  bool stream_ = false;
  Mesh mesh_;
  std::vector<std::uint32_t> corners_;
};

}  // namespace

Mesh read_off(std::span<const char> bytes, const std::filesystem::path& name, const ReadOptions& options) {
  return OffReader(bytes, name, options).read();
}

void write_off(const Mesh& mesh, ByteSink& sink, const WriteOptions& options) {
  mesh.validate();
  auto writer = std::make_unique<text_io::TextWriter>(sink);
  writer->text(mesh.has_colors() ? "COFF\n" : "OFF\n");
  writer->integer(mesh.vertex_count());
  writer->character(' ');
  writer->integer(mesh.face_count());
  writer->text(" 0\n");
  const std::size_t total = mesh.vertex_count() + mesh.face_count();
  constexpr std::size_t kReportEvery = std::size_t{1} << 20;
  for (std::size_t i = 0; i < mesh.vertex_count(); ++i) {
    if (i % kReportEvery == 0) report(options.progress, "writing OFF", static_cast<double>(i) / total);
    text_io::write_position(*writer, mesh, i);
    if (mesh.has_colors()) {
      const Rgba8 c = mesh.colors[i];
      for (std::uint8_t channel : {c.r, c.g, c.b, c.a}) {
        writer->character(' ');
        writer->integer(unsigned{channel});
      }
    }
    writer->character('\n');
  }
  for (std::size_t f = 0; f < mesh.face_count(); ++f) {
    if (f % kReportEvery == 0) {
      report(options.progress, "writing OFF", static_cast<double>(mesh.vertex_count() + f) / total);
    }
    const Triangle& t = mesh.triangles[f];
    writer->text("3 ");
    writer->integer(t[0]);
    writer->character(' ');
    writer->integer(t[1]);
    writer->character(' ');
    writer->integer(t[2]);
    writer->character('\n');
  }
  writer->flush();
  report(options.progress, "writing OFF", 1.0);
}

}  // namespace scanpaint::io

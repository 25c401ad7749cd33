// Wavefront OBJ: `v` (with the common `v x y z r g b` colour extension), `f`, and for textured meshes `vt`,
// `mtllib` and `usemtl` carry data for us; every other statement (vn, g, o, s, l, p, ...) is skipped.
// Vertices are kept exactly as the `v` lines give them: faces use the position index of each `v/vt/vn`
// corner for the vertex and the vt index for Mesh::uv_triangles, so nothing is split or reordered by
// normal or texture indices (a seam is a vertex whose corners name different vt).
//
// Textures: each MTL file `mtllib` names is read (relative to ReadOptions::external_files) for its
// `newmtl`, `Kd` and `map_Kd` statements (map_Kd's options, such as `-s 1 1 1` or `-clamp on`, are skipped;
// the rest of the line is the image's name, spaces allowed). Every distinct map_Kd image that faces use
// becomes one texture, in order of first use, with Mesh::face_textures when there are several. A missing
// MTL file or image is a warning naming it and the mesh still loads with its UVs: when no image of the file
// could be read there are no textures; otherwise a missing one (or a material without map_Kd, or faces
// before any usemtl) becomes a 1x1 texture of the material's Kd colour (white without one). When some faces
// have vt and others not, the others get texture coordinate (0, 0).

#include <algorithm>
#include <array>
#include <limits>
#include <optional>
#include <set>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "core/errors.h"
#include "core/memory.h"
#include "io/formats.h"
#include "io/text_io.h"
#include "io/texture_files.h"

namespace scanpaint::io {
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

struct ObjMaterial {
  std::string name;
  Rgba8 diffuse = kDefaultColor;
  std::string map;  // map_Kd image name, empty for none
};

// map_Kd [options] file: the options take fixed numbers of arguments (-o/-s/-t take one to three numbers).
std::string map_file_name(std::string_view rest) {
  const auto next_word = [&rest]() {
    while (!rest.empty() && text_io::is_blank(rest.front())) rest.remove_prefix(1);
    std::size_t end = 0;
    while (end < rest.size() && !text_io::is_blank(rest[end])) ++end;
    return rest.substr(0, end);
  };
  const auto drop_word = [&rest](std::string_view word) { rest.remove_prefix(word.size()); };
  const auto is_number = [](std::string_view w) {
    float ignored = 0;
    return !w.empty() && text_io::parse_float(w, ignored) == text_io::NumberStatus::ok;
  };
  for (;;) {
    const std::string_view word = next_word();
    if (word.size() < 2 || word[0] != '-' || is_number(word)) break;
    drop_word(word);
    int arguments = 1;
    if (word == "-o" || word == "-s" || word == "-t") {
      arguments = 3;
    } else if (word == "-mm") {
      arguments = 2;
    }
    for (int a = 0; a < arguments; ++a) {
      const std::string_view argument = next_word();
      if (argument.empty() || (a > 0 && !is_number(argument))) break;
      drop_word(argument);
    }
  }
  while (!rest.empty() && text_io::is_blank(rest.front())) rest.remove_prefix(1);
  while (!rest.empty() && text_io::is_space(rest.back())) rest.remove_suffix(1);
  return std::string(rest);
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
      } else if (keyword == "vt") {
        read_texture_coordinate();
      } else if (keyword == "mtllib") {
        read_mtllib();
      } else if (keyword == "usemtl") {
        read_usemtl();
      }
      scan_.next_line();
    }
    if (max_index_line_ != 0 && max_index_ >= mesh_.positions.size()) {
      scan_.fail_at_line(max_index_line_, "face index " + std::to_string(max_index_ + 1) + " out of range (" +
                                              std::to_string(mesh_.positions.size()) + " vertices)");
    }
    if (file_uvs_.empty() && (max_uv_line_ != 0 || dangling_uv_line_ != 0)) {
      texture_io::warn(options_, scan_.name().string() + " line " +
                                     std::to_string(max_uv_line_ != 0 ? max_uv_line_ : dangling_uv_line_) +
                                     ": faces name texture coordinates but the file has no vt lines; ignored");
      has_face_uvs_ = false;
      mesh_.uv_triangles.clear();
      max_uv_line_ = 0;
    } else if (dangling_uv_line_ != 0) {
      scan_.fail_at_line(dangling_uv_line_, "relative texture coordinate index before any vt line");
    }
    if (max_uv_line_ != 0 && max_uv_ >= file_uvs_.size()) {
      scan_.fail_at_line(max_uv_line_, "texture coordinate index " + std::to_string(max_uv_ + 1) +
                                           " out of range (" + std::to_string(file_uvs_.size()) + " vt lines)");
    }
    finish_uvs();
    if (face_material_.size() < mesh_.triangles.size() && !face_material_.empty())
      face_material_.resize(mesh_.triangles.size(), -1);
    finish_textures();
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

  void read_texture_coordinate() {
    std::array<float, 3> values{};
    std::size_t count = 0;
    for (std::string_view t = scan_.token(); !t.empty(); t = scan_.token()) {
      if (count == values.size()) scan_.fail("a 'vt' line has more than 3 numbers (expected u [v [w]])");
      values[count++] = scan_.parse_coordinate(t);
    }
    if (count == 0) scan_.fail("a 'vt' line needs u [v [w]], found no numbers");
    file_uvs_.emplace_back(values[0], values[1]);
  }

  // The rest of the current line, trimmed (file names may hold spaces).
  std::string_view rest_of_line() {
    scan_.skip_blanks();
    const char* start = scan_.position();
    const char* end = start;
    const char* const limit = start + scan_.remaining();
    while (end != limit && *end != '\n') ++end;
    std::string_view rest(start, static_cast<std::size_t>(end - start));
    while (!rest.empty() && text_io::is_space(rest.back())) rest.remove_suffix(1);
    return rest;
  }

  void read_mtllib() {
    // Several MTL names may follow on one line; names with spaces are taken whole when the line names one
    // file that exists (the common case) and split on blanks otherwise.
    const std::string line(rest_of_line());
    if (line.empty()) scan_.fail("'mtllib' needs a file name");
    std::vector<std::string> names;
    if (options_.external_files && std::filesystem::exists(*options_.external_files / line)) {
      names.push_back(line);
    } else {
      for (std::string_view t = scan_.token(); !t.empty(); t = scan_.token()) names.emplace_back(t);
    }
    for (const std::string& mtl : names) read_mtl(mtl);
  }

  void read_mtl(const std::string& mtl_name) {
    const std::optional<std::vector<char>> bytes =
        texture_io::read_external_file(mtl_name, options_, scan_.name(), "material library (mtllib)");
    if (!bytes) return;
    const std::filesystem::path mtl_path = options_.external_files ? *options_.external_files / mtl_name
                                                                    : std::filesystem::path(mtl_name);
    text_io::Scanner mtl(std::span<const char>(bytes->data(), bytes->size()), mtl_path, '#', true);
    ObjMaterial* current = nullptr;
    while (mtl.skip_to_content()) {
      const std::string_view keyword = mtl.token();
      if (keyword == "newmtl") {
        const std::string name(mtl.require_token("a material name after 'newmtl'"));
        materials_.push_back({name, kDefaultColor, {}});
        current = &materials_.back();
      } else if (keyword == "Kd" && current != nullptr) {
        std::uint8_t* channels[3] = {&current->diffuse.r, &current->diffuse.g, &current->diffuse.b};
        for (int c = 0; c < 3; ++c) {
          const float value = mtl.require_coordinate("three numbers after 'Kd'");
          if (!text_io::unit_float_to_byte(value, *channels[c])) {
            *channels[c] = static_cast<std::uint8_t>(value > 1.0f ? 255 : 0);
          }
        }
      } else if (keyword == "map_Kd" && current != nullptr) {
        mtl.skip_blanks();
        const char* start = mtl.position();
        const char* end = start;
        const char* const limit = start + mtl.remaining();
        while (end != limit && *end != '\n') ++end;
        current->map = map_file_name(std::string_view(start, static_cast<std::size_t>(end - start)));
        if (current->map.empty()) mtl.fail("'map_Kd' needs an image file name");
      }
      mtl.next_line();
    }
  }

  void read_usemtl() {
    const std::string name(rest_of_line());
    current_material_ = -1;
    // The last definition of a name wins, as in most readers.
    for (std::size_t m = materials_.size(); m-- > 0;) {
      if (materials_[m].name == name) {
        current_material_ = static_cast<int>(m);
        break;
      }
    }
    if (current_material_ < 0 && !warned_materials_.contains(name)) {
      warned_materials_.insert(name);
      texture_io::warn(options_, scan_.name().string() + " line " + std::to_string(scan_.line()) +
                                     ": material '" + name + "' is not defined by any mtllib");
    }
  }

  // The textures of the faces read: one per distinct image (or flat colour, for a material whose image is
  // missing) in order of first use.
  void finish_textures() {
    if (face_material_.empty()) return;
    const bool any_map = std::any_of(materials_.begin(), materials_.end(), [](const ObjMaterial& m) {
      return !m.map.empty();
    });
    if (!any_map || !has_face_uvs_) return;
    std::vector<int> texture_of_material(materials_.size() + 1, -1);  // [0]: no material
    std::vector<std::string> keys;  // per texture: the image name, or "\n<material>" for a flat colour
    std::vector<std::optional<Texture>> loaded;
    std::vector<Rgba8> fallback;
    std::vector<std::uint16_t> face_textures(mesh_.triangles.size());
    bool any_loaded = false;
    for (std::size_t f = 0; f < face_material_.size(); ++f) {
      const int m = face_material_[f];
      int& slot = texture_of_material[static_cast<std::size_t>(m + 1)];
      if (slot < 0) {
        const ObjMaterial* material = m >= 0 ? &materials_[static_cast<std::size_t>(m)] : nullptr;
        const std::string key = material != nullptr && !material->map.empty()
                                    ? material->map
                                    : "\n" + (material != nullptr ? material->name : std::string());
        const auto found = std::find(keys.begin(), keys.end(), key);
        if (found != keys.end()) {
          slot = static_cast<int>(found - keys.begin());
        } else {
          if (keys.size() == std::numeric_limits<std::uint16_t>::max())
            scan_.fail("more than 65535 textures");
          slot = static_cast<int>(keys.size());
          keys.push_back(key);
          fallback.push_back(material != nullptr ? material->diffuse : kDefaultColor);
          if (material != nullptr && !material->map.empty()) {
            loaded.push_back(texture_io::load_texture(material->map, options_, scan_.name()));
            any_loaded |= loaded.back().has_value();
          } else {
            loaded.emplace_back();
          }
        }
      }
      face_textures[f] = static_cast<std::uint16_t>(slot);
    }
    if (!any_loaded) return;
    for (std::size_t t = 0; t < keys.size(); ++t) {
      if (loaded[t]) {
        mesh_.textures.push_back(std::move(*loaded[t]));
      } else {
        mesh_.textures.push_back(texture_io::flat_color_texture(keys[t].starts_with('\n') ? std::string() : keys[t],
                                                                 fallback[t]));
      }
    }
    if (mesh_.textures.size() > 1) mesh_.face_textures = std::move(face_textures);
  }

  // One corner: `v`, `v/vt`, `v//vn` or `v/vt/vn`; v and vt are used, vn must still be an integer.
  std::uint32_t corner_index(std::string_view corner) {
    const std::size_t slash = corner.find('/');
    const std::string_view position = corner.substr(0, slash);
    std::int64_t index = 0;
    if (!text_io::parse_integer(position, index)) scan_.fail("malformed face index " + text_io::quote(corner));
    corner_uv_ = kNoUv;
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
    std::int64_t uv = 0;
    if (!texture.empty()) {
      if (!text_io::parse_integer(texture, uv)) scan_.fail("malformed face index " + text_io::quote(corner));
      corner_uv_ = uv_index(uv);
    }
    std::int64_t ignored = 0;
    if (slash == std::string_view::npos) return;
    const std::string_view normal = rest.substr(slash + 1);
    if (normal.empty() || !text_io::parse_integer(normal, ignored)) {
      scan_.fail("malformed face index " + text_io::quote(corner));
    }
  }

  std::uint32_t uv_index(std::int64_t index) {
    if (index == 0) scan_.fail("texture coordinate index 0 (OBJ indices start at 1)");
    const std::size_t defined = file_uvs_.size();
    if (index < 0) {
      if (defined == 0) {
        // Checked at the end: a file without any vt line has its vt indices ignored (older readers did).
        if (dangling_uv_line_ == 0) dangling_uv_line_ = scan_.line();
        return kNoUv;
      }
      if (static_cast<std::uint64_t>(-(index + 1)) >= defined) {
        scan_.fail("relative texture coordinate index " + std::to_string(index) + " out of range (" +
                   std::to_string(defined) + " vt lines so far)");
      }
      return static_cast<std::uint32_t>(static_cast<std::int64_t>(defined) + index);
    }
    if (index >= std::int64_t{UINT32_MAX}) scan_.fail("texture coordinate index " + std::to_string(index) + " out of range");
    const auto zero_based = static_cast<std::uint32_t>(index - 1);
    if (max_uv_line_ == 0 || zero_based > max_uv_) {
      max_uv_ = zero_based;
      max_uv_line_ = scan_.line();
    }
    return zero_based;
  }

  void read_face() {
    corners_.clear();
    corner_uvs_.clear();
    for (std::string_view t = scan_.token(); !t.empty(); t = scan_.token()) {
      corners_.push_back(corner_index(t));
      corner_uvs_.push_back(corner_uv_);
    }
    if (corners_.size() < 3) {
      scan_.fail("a face needs at least 3 vertices, found " + std::to_string(corners_.size()));
    }
    const bool with_uvs = std::all_of(corner_uvs_.begin(), corner_uvs_.end(), [](std::uint32_t t) { return t != kNoUv; });
    if (with_uvs && !has_face_uvs_) {
      // The faces before the first with vt get (0, 0), kept as the last texture coordinate (below).
      has_face_uvs_ = true;
      mesh_.uv_triangles.assign(mesh_.triangles.size(), Triangle{kNoUv, kNoUv, kNoUv});
    }
    // Fan triangulation keeps the polygon's winding.
    for (std::size_t i = 1; i + 1 < corners_.size(); ++i) {
      mesh_.triangles.push_back({corners_[0], corners_[i], corners_[i + 1]});
      if (has_face_uvs_) {
        mesh_.uv_triangles.push_back(with_uvs ? Triangle{corner_uvs_[0], corner_uvs_[i], corner_uvs_[i + 1]}
                                              : Triangle{kNoUv, kNoUv, kNoUv});
      }
      if (!materials_.empty()) {
        face_material_.resize(mesh_.triangles.size() - 1, -1);  // faces before the first mtllib: none
        face_material_.push_back(current_material_);
      }
    }
  }

  void finish_uvs() {
    if (!has_face_uvs_) return;
    mesh_.uvs = std::move(file_uvs_);
    bool missing = false;
    for (const Triangle& t : mesh_.uv_triangles) missing |= t[0] == kNoUv;
    if (missing) {
      const auto none = static_cast<std::uint32_t>(mesh_.uvs.size());
      mesh_.uvs.emplace_back(0.0f, 0.0f);
      for (Triangle& t : mesh_.uv_triangles)
        if (t[0] == kNoUv) t = {none, none, none};
    }
  }

  text_io::Scanner scan_;
  const ReadOptions& options_;
  Mesh mesh_;
  std::size_t expected_vertices_ = 0;
  std::vector<std::uint32_t> corners_;
  std::uint32_t max_index_ = 0;
  std::uint64_t max_index_line_ = 0;  // 0: no positive index seen yet
  static constexpr std::uint32_t kNoUv = std::numeric_limits<std::uint32_t>::max();
  std::vector<Vec2f> file_uvs_;
  std::vector<std::uint32_t> corner_uvs_;
  std::uint32_t corner_uv_ = kNoUv;
  bool has_face_uvs_ = false;
  std::uint32_t max_uv_ = 0;
  std::uint64_t max_uv_line_ = 0;
  std::uint64_t dangling_uv_line_ = 0;  // first relative vt index seen before any vt line
  std::vector<ObjMaterial> materials_;  // a deque would do; indices are kept, never pointers across pushes
  int current_material_ = -1;
  std::vector<int> face_material_;  // per triangle once any usemtl or mtllib was seen; -1: none
  std::set<std::string> warned_materials_;
};

}  // namespace

Mesh read_obj(std::span<const char> bytes, const std::filesystem::path& name, const ReadOptions& options) {
  return ObjReader(bytes, name, options).read();
}

std::string obj_material_file_name(const std::filesystem::path& name) { return name.stem().string() + ".mtl"; }

std::string write_obj_materials(const Mesh& mesh, const std::filesystem::path& name) {
  std::string mtl = "# scanpaint: " + std::to_string(mesh.textures.size()) + " textures\n";
  for (std::size_t t = 0; t < mesh.textures.size(); ++t) {
    mtl += "newmtl texture" + std::to_string(t) + "\nKd 1 1 1\nmap_Kd " +
           texture_io::texture_file_name(name, t, mesh.textures.size()) + "\n";
  }
  return mtl;
}

void write_obj(const Mesh& mesh, ByteSink& sink, const WriteOptions& options, const std::filesystem::path& name) {
  mesh.validate();
  auto writer = std::make_unique<text_io::TextWriter>(sink);
  writer->text("# scanpaint: ");
  writer->integer(mesh.vertex_count());
  writer->text(" vertices, ");
  writer->integer(mesh.face_count());
  writer->text(" faces\n");
  const bool uvs = mesh.has_uvs();
  const bool materials = uvs && mesh.has_textures();
  if (materials) {
    writer->text("mtllib ");
    writer->text(obj_material_file_name(name));
    writer->character('\n');
  }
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
  if (uvs) {
    for (const Vec2f& uv : mesh.uvs) {
      writer->text("vt ");
      writer->number(uv.x());
      writer->character(' ');
      writer->number(uv.y());
      writer->character('\n');
    }
  }
  std::size_t current_texture = std::numeric_limits<std::size_t>::max();
  for (std::size_t f = 0; f < mesh.face_count(); ++f) {
    if (f % kReportEvery == 0) {
      report(options.progress, "writing OBJ", static_cast<double>(mesh.vertex_count() + f) / total);
    }
    if (materials && mesh.face_texture(f) != current_texture) {
      current_texture = mesh.face_texture(f);
      writer->text("usemtl texture");
      writer->integer(current_texture);
      writer->character('\n');
    }
    const Triangle& t = mesh.triangles[f];
    writer->character('f');
    for (std::size_t k = 0; k < 3; ++k) {
      writer->character(' ');
      writer->integer(std::uint64_t{t[k]} + 1);
      if (uvs) {
        writer->character('/');
        writer->integer(std::uint64_t{mesh.uv_triangles[f][k]} + 1);
      }
    }
    writer->character('\n');
  }
  writer->flush();
  report(options.progress, "writing OBJ", 1.0);
}

}  // namespace scanpaint::io

// Formats for colour 3D printing: 3MF (the 3D Manufacturing Format: an OPC ZIP package with an XML model,
// colours through the Materials and Properties extension's colour group) and VRML 2 (an IndexedFaceSet with
// per-vertex colour, what full-colour powder printers take). Both are written only; STL (monochrome) is in
// stl.cpp.

#include <cmath>
#include <string>
#include <vector>

#include "core/errors.h"
#include "io/formats.h"
#include "io/text_io.h"
#include "io/zip_writer.h"

namespace scanpaint::io {
namespace {

constexpr std::size_t kPrintReportEvery = std::size_t{1} << 18;

// 3MF units are named in the model; a mesh of unknown units is taken to be in millimetres, the 3MF default.
std::string_view threemf_unit(LengthUnit unit) {
  switch (unit) {
    case LengthUnit::m: return "meter";
    case LengthUnit::cm: return "centimeter";
    case LengthUnit::in: return "inch";
    case LengthUnit::mm:
    case LengthUnit::unknown: return "millimeter";
  }
  return "millimeter";
}

void put_hex_byte(text_io::TextWriter& writer, std::uint8_t byte) {
  constexpr char kDigits[] = "0123456789ABCDEF";
  writer.character(kDigits[byte >> 4]);
  writer.character(kDigits[byte & 15]);
}

void put_color(text_io::TextWriter& writer, Rgba8 c) {
  writer.text("<m:color color=\"#");
  put_hex_byte(writer, c.r);
  put_hex_byte(writer, c.g);
  put_hex_byte(writer, c.b);
  put_hex_byte(writer, c.a);
  writer.text("\"/>\n");
}

// The mean of the corners' colours, each channel rounded to nearest.
Rgba8 triangle_color(const Mesh& mesh, const Triangle& t) {
  const auto mean = [&](auto channel) {
    const int sum = channel(mesh.colors[t[0]]) + channel(mesh.colors[t[1]]) + channel(mesh.colors[t[2]]);
    return static_cast<std::uint8_t>((sum + 1) / 3);
  };
  return {mean([](Rgba8 c) { return int{c.r}; }), mean([](Rgba8 c) { return int{c.g}; }),
          mean([](Rgba8 c) { return int{c.b}; }), mean([](Rgba8 c) { return int{c.a}; })};
}

bool has_repeated_corner(const Triangle& t) { return t[0] == t[1] || t[1] == t[2] || t[0] == t[2]; }

void write_3mf_model(const Mesh& mesh, ByteSink& sink, const WriteOptions& options) {
  auto writer = std::make_unique<text_io::TextWriter>(sink);
  const bool colors = mesh.has_colors();
  const bool per_triangle = colors && options.print_triangle_colors;
  writer->text("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<model unit=\"");
  writer->text(threemf_unit(mesh.units));
  writer->text("\" xml:lang=\"en-US\" xmlns=\"http://schemas.microsoft.com/3dmanufacturing/core/2015/02\"");
  if (colors) writer->text(" xmlns:m=\"http://schemas.microsoft.com/3dmanufacturing/material/2015/02\"");
  writer->text(">\n<metadata name=\"Application\">scanpaint</metadata>\n<resources>\n");
  const std::size_t total = mesh.vertex_count() * (colors && !per_triangle ? 2 : 1) + mesh.face_count();
  std::size_t done = 0;
  const auto progress = [&] {
    if (++done % kPrintReportEvery == 0) report(options.progress, "writing 3MF", static_cast<double>(done) / total);
  };
  if (colors) {
    writer->text("<m:colorgroup id=\"1\">\n");
    if (per_triangle) {
      for (const Triangle& t : mesh.triangles) {
        if (!has_repeated_corner(t)) put_color(*writer, triangle_color(mesh, t));
      }
    } else {
      for (const Rgba8& c : mesh.colors) {
        put_color(*writer, c);
        progress();
      }
    }
    writer->text("</m:colorgroup>\n<object id=\"2\" type=\"model\" pid=\"1\" pindex=\"0\">\n");
  } else {
    writer->text("<object id=\"2\" type=\"model\">\n");
  }
  writer->text("<mesh>\n<vertices>\n");
  for (std::size_t i = 0; i < mesh.vertex_count(); ++i) {
    const auto put = [&](const auto& p) {
      writer->text("<vertex x=\"");
      writer->number(p.x());
      writer->text("\" y=\"");
      writer->number(p.y());
      writer->text("\" z=\"");
      writer->number(p.z());
      writer->text("\"/>\n");
    };
    if (mesh.global_shift == Vec3d::Zero()) {
      put(mesh.positions[i]);
    } else {
      put(file_position(mesh, i));
    }
    progress();
  }
  writer->text("</vertices>\n<triangles>\n");
  std::uint32_t color_index = 0;
  for (const Triangle& t : mesh.triangles) {
    progress();
    // 3MF forbids a triangle that repeats a vertex; such a triangle has no area to print.
    if (has_repeated_corner(t)) continue;
    const char* const corner[3] = {"<triangle v1=\"", "\" v2=\"", "\" v3=\""};
    for (int k = 0; k < 3; ++k) {
      writer->text(corner[k]);
      writer->integer(t[static_cast<std::size_t>(k)]);
    }
    if (per_triangle) {
      writer->text("\" pid=\"1\" p1=\"");
      writer->integer(color_index++);
    } else if (colors) {
      // pid is the object's already, but lib3mf (1.8) reads p1..p3 only from a triangle that names it.
      const char* const property[3] = {"\" pid=\"1\" p1=\"", "\" p2=\"", "\" p3=\""};
      for (int k = 0; k < 3; ++k) {
        writer->text(property[k]);
        writer->integer(t[static_cast<std::size_t>(k)]);
      }
    }
    writer->text("\"/>\n");
  }
  writer->text("</triangles>\n</mesh>\n</object>\n</resources>\n<build>\n<item objectid=\"2\"/>\n</build>\n</model>\n");
  writer->flush();
}

}  // namespace

void write_3mf(const Mesh& mesh, ByteSink& sink, const WriteOptions& options, const std::filesystem::path& name) {
  mesh.validate();
  std::size_t printable = 0;
  for (const Triangle& t : mesh.triangles) printable += has_repeated_corner(t) ? 0 : 1;
  if (printable == 0) throw IoError(name, "3MF needs at least one triangle with three distinct vertices");
  ZipWriter zip(sink, name);
  zip.begin_entry("[Content_Types].xml")
      .write("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
             "<Types xmlns=\"http://schemas.openxmlformats.org/package/2006/content-types\">\n"
             "<Default Extension=\"rels\" ContentType=\"application/vnd.openxmlformats-package.relationships+xml\"/>\n"
             "<Default Extension=\"model\" ContentType=\"application/vnd.ms-package.3dmanufacturing-3dmodel+xml\"/>\n"
             "</Types>\n");
  zip.end_entry();
  zip.begin_entry("_rels/.rels")
      .write("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
             "<Relationships xmlns=\"http://schemas.openxmlformats.org/package/2006/relationships\">\n"
             "<Relationship Target=\"/3D/3dmodel.model\" Id=\"rel0\" "
             "Type=\"http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel\"/>\n"
             "</Relationships>\n");
  zip.end_entry();
  write_3mf_model(mesh, zip.begin_entry("3D/3dmodel.model"), options);
  zip.end_entry();
  zip.finish();
  report(options.progress, "writing 3MF", 1.0);
}

void write_vrml(const Mesh& mesh, ByteSink& sink, const WriteOptions& options) {
  mesh.validate();
  auto writer = std::make_unique<text_io::TextWriter>(sink);
  writer->text("#VRML V2.0 utf8\n# written by scanpaint");
  if (mesh.units != LengthUnit::unknown) {
    writer->text("; coordinates in ");
    writer->text(to_string(mesh.units));
  }
  writer->text("\nShape {\n  appearance Appearance { material Material { diffuseColor 0.8 0.8 0.8 } }\n"
               "  geometry IndexedFaceSet {\n    solid FALSE\n    ccw TRUE\n    coord Coordinate { point [\n");
  const std::size_t total = mesh.vertex_count() * 3 + mesh.face_count();
  std::size_t done = 0;
  const auto progress = [&] {
    if (++done % kPrintReportEvery == 0) report(options.progress, "writing VRML", static_cast<double>(done) / total);
  };
  for (std::size_t i = 0; i < mesh.vertex_count(); ++i) {
    text_io::write_position(*writer, mesh, i);
    writer->text(",\n");
    progress();
  }
  writer->text("    ] }\n");
  if (mesh.has_colors()) {
    // VRML colours have no alpha: it is dropped.
    writer->text("    colorPerVertex TRUE\n    color Color { color [\n");
    for (const Rgba8& c : mesh.colors) {
      writer->unit_fraction(c.r);
      writer->character(' ');
      writer->unit_fraction(c.g);
      writer->character(' ');
      writer->unit_fraction(c.b);
      writer->text(",\n");
      progress();
    }
    writer->text("    ] }\n");
  }
  if (options.normals && mesh.has_normals()) {
    writer->text("    normalPerVertex TRUE\n    normal Normal { vector [\n");
    for (const Vec3f& n : mesh.normals) {
      writer->number(n.x());
      writer->character(' ');
      writer->number(n.y());
      writer->character(' ');
      writer->number(n.z());
      writer->text(",\n");
      progress();
    }
    writer->text("    ] }\n");
  }
  writer->text("    coordIndex [\n");
  for (const Triangle& t : mesh.triangles) {
    writer->integer(t[0]);
    writer->character(' ');
    writer->integer(t[1]);
    writer->character(' ');
    writer->integer(t[2]);
    writer->text(" -1,\n");
    progress();
  }
  writer->text("    ]\n  }\n}\n");
  writer->flush();
  report(options.progress, "writing VRML", 1.0);
}

}  // namespace scanpaint::io

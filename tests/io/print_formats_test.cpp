// The colour-printing formats: 3MF read back through lib3mf (a second implementation: the 3MF consortium's
// own library, from Debian), VRML 2 parsed here by hand, binary STL read back by the STL reader and checked
// byte by byte.

#include <gtest/gtest.h>

#include <Model/COM/NMR_DLLInterfaces.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/errors.h"
#include "io/formats.h"
#include "io/mesh_io.h"
#include "support/temp_dir.h"
#include "support/test_meshes.h"

// lib3mf's reader leaves a small libzip allocation behind when it closes a package (lib3mf 1.8.1's, not
// ours: LeakSanitizer traces it into libzip.so.4 under lib3mf_reader_readfromfileutf8).
extern "C" const char* __lsan_default_suppressions() { return "leak:libzip.so.4\n"; }

namespace scanpaint::io {
namespace {

std::string file_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

// What lib3mf makes of a 3MF file: its unit, vertices, triangles and, per triangle corner, the colour.
struct Lib3mfModel {
  DWORD unit = 99;
  std::vector<NMR::MODELMESHVERTEX> vertices;
  std::vector<NMR::MODELMESHTRIANGLE> triangles;
  std::vector<NMR::MODELMESH_TRIANGLECOLOR_SRGB> colors;
  std::vector<NMR::eModelPropertyType> property_types;
  int mesh_objects = 0;
};

// Releases a lib3mf handle when the test leaves its scope.
struct Handle {
  NMR::PLib3MFBase* ptr = nullptr;
  ~Handle() {
    if (ptr) NMR::lib3mf_release(ptr);
  }
};

Lib3mfModel read_with_lib3mf(const std::filesystem::path& path) {
  Lib3mfModel out;
  Handle model, reader, objects;
  EXPECT_EQ(NMR::lib3mf_createmodel(&model.ptr), LIB3MF_OK);
  EXPECT_EQ(NMR::lib3mf_model_queryreader(model.ptr, "3mf", &reader.ptr), LIB3MF_OK);
  const HRESULT read = NMR::lib3mf_reader_readfromfileutf8(reader.ptr, path.c_str());
  if (read != LIB3MF_OK) {
    DWORD code = 0;
    LPCSTR message = nullptr;
    NMR::lib3mf_getlasterror(reader.ptr, &code, &message);
    ADD_FAILURE() << "lib3mf cannot read " << path << ": error " << code << " " << (message ? message : "");
    return out;
  }
  DWORD warnings = 0;
  NMR::lib3mf_reader_getwarningcount(reader.ptr, &warnings);
  EXPECT_EQ(warnings, 0u) << "lib3mf warned about " << path;
  NMR::lib3mf_model_getunit(model.ptr, &out.unit);
  EXPECT_EQ(NMR::lib3mf_model_getmeshobjects(model.ptr, &objects.ptr), LIB3MF_OK);
  BOOL more = false;
  while (NMR::lib3mf_resourceiterator_movenext(objects.ptr, &more) == LIB3MF_OK && more) {
    ++out.mesh_objects;
    Handle mesh, properties;
    NMR::lib3mf_resourceiterator_getcurrent(objects.ptr, &mesh.ptr);
    DWORD nv = 0, nt = 0;
    NMR::lib3mf_meshobject_getvertexcount(mesh.ptr, &nv);
    NMR::lib3mf_meshobject_gettrianglecount(mesh.ptr, &nt);
    out.vertices.resize(nv);
    out.triangles.resize(nt);
    out.colors.resize(nt);
    out.property_types.resize(nt);
    if (nv > 0) NMR::lib3mf_meshobject_getvertices(mesh.ptr, out.vertices.data(), nv, nullptr);
    if (nt > 0) NMR::lib3mf_meshobject_gettriangleindices(mesh.ptr, out.triangles.data(), nt, nullptr);
    EXPECT_EQ(NMR::lib3mf_meshobject_createpropertyhandler(mesh.ptr, &properties.ptr), LIB3MF_OK);
    for (DWORD t = 0; t < nt; ++t) {
      NMR::lib3mf_propertyhandler_getpropertytype(properties.ptr, t, &out.property_types[t]);
      if (out.property_types[t] == NMR::MODELPROPERTYTYPE_COLOR)
        NMR::lib3mf_propertyhandler_getcolor(properties.ptr, t, &out.colors[t]);
    }
  }
  return out;
}

Mesh colored_sphere() {
  Mesh mesh = test::icosphere(2);
  test::randomize_colors(mesh, 7);
  // Alpha too: 3MF colours carry it.
  for (std::size_t i = 0; i < mesh.vertex_count(); ++i) mesh.colors[i].a = static_cast<std::uint8_t>(i * 37 % 256);
  mesh.units = LengthUnit::mm;
  return mesh;
}

bool same_color(const NMR::MODELMESHCOLOR_SRGB& a, Rgba8 b) {
  return a.m_Red == b.r && a.m_Green == b.g && a.m_Blue == b.b && a.m_Alpha == b.a;
}

TEST(ThreeMf, Lib3mfReadsGeometryUnitAndPerVertexColours) {
  test::TempDir dir;
  const Mesh mesh = colored_sphere();
  write_mesh(mesh, dir / "sphere.3mf");
  const Lib3mfModel model = read_with_lib3mf(dir / "sphere.3mf");
  EXPECT_EQ(model.mesh_objects, 1);
  EXPECT_EQ(model.unit, NMR::MODELUNIT_MILLIMETER);
  ASSERT_EQ(model.vertices.size(), mesh.vertex_count());
  ASSERT_EQ(model.triangles.size(), mesh.face_count());
  for (std::size_t i = 0; i < mesh.vertex_count(); ++i) {
    for (int k = 0; k < 3; ++k) ASSERT_EQ(model.vertices[i].m_fPosition[k], mesh.positions[i][k]) << i;
  }
  for (std::size_t t = 0; t < mesh.face_count(); ++t) {
    ASSERT_EQ(model.property_types[t], NMR::MODELPROPERTYTYPE_COLOR) << t;
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t v = mesh.triangles[t][static_cast<std::size_t>(k)];
      ASSERT_EQ(model.triangles[t].m_nIndices[k], v);
      const auto& got = model.colors[t].m_Colors[k];
      ASSERT_TRUE(same_color(got, mesh.colors[v])) << "triangle " << t << " corner " << k << ": lib3mf " << int{got.m_Red} << " " << int{got.m_Green} << " " << int{got.m_Blue} << " " << int{got.m_Alpha} << ", written " << int{mesh.colors[v].r} << " " << int{mesh.colors[v].g} << " " << int{mesh.colors[v].b} << " " << int{mesh.colors[v].a};
    }
  }
}

TEST(ThreeMf, PerTriangleColoursAreTheRoundedMeanOfTheCorners) {
  test::TempDir dir;
  const Mesh mesh = colored_sphere();
  MemorySink sink;
  WriteOptions options;
  options.print_triangle_colors = true;
  write_mesh_to_sink(mesh, MeshFormat::threemf, sink, options);
  std::ofstream(dir / "flat.3mf", std::ios::binary).write(sink.bytes().data(), static_cast<std::streamsize>(sink.bytes().size()));
  const Lib3mfModel model = read_with_lib3mf(dir / "flat.3mf");
  ASSERT_EQ(model.triangles.size(), mesh.face_count());
  for (std::size_t t = 0; t < mesh.face_count(); ++t) {
    const Triangle& tri = mesh.triangles[t];
    const auto mean = [&](std::uint8_t Rgba8::*channel) {
      const double sum = mesh.colors[tri[0]].*channel + mesh.colors[tri[1]].*channel + mesh.colors[tri[2]].*channel;
      return static_cast<std::uint8_t>(std::floor(sum / 3.0 + 0.5));
    };
    const Rgba8 expected{mean(&Rgba8::r), mean(&Rgba8::g), mean(&Rgba8::b), mean(&Rgba8::a)};
    for (int k = 0; k < 3; ++k) ASSERT_TRUE(same_color(model.colors[t].m_Colors[k], expected)) << t;
  }
}

TEST(ThreeMf, UnitsUncolouredMeshesAndDegenerateTriangles) {
  test::TempDir dir;
  Mesh mesh = test::tetrahedron();
  mesh.units = LengthUnit::in;
  mesh.triangles.push_back({1, 1, 2});  // repeats a vertex: 3MF forbids it, it has no area
  write_mesh(mesh, dir / "tet.3mf");
  const Lib3mfModel model = read_with_lib3mf(dir / "tet.3mf");
  EXPECT_EQ(model.unit, NMR::MODELUNIT_INCH);
  ASSERT_EQ(model.triangles.size(), mesh.face_count() - 1);
  for (std::size_t t = 0; t + 1 < mesh.face_count(); ++t) {
    EXPECT_NE(model.property_types[t], NMR::MODELPROPERTYTYPE_COLOR);
    for (int k = 0; k < 3; ++k) EXPECT_EQ(model.triangles[t].m_nIndices[k], mesh.triangles[t][static_cast<std::size_t>(k)]);
  }
  // Nothing printable: refused, and no file is left.
  Mesh nothing = test::tetrahedron();
  nothing.triangles = {{0, 0, 1}, {2, 3, 3}};
  EXPECT_THROW(write_mesh(nothing, dir / "nothing.3mf"), IoError);
  EXPECT_FALSE(std::filesystem::exists(dir / "nothing.3mf"));
}

TEST(ThreeMf, OutputIsTheSameForTheSameMesh) {
  const Mesh mesh = colored_sphere();
  MemorySink a, b;
  write_mesh_to_sink(mesh, MeshFormat::threemf, a);
  write_mesh_to_sink(mesh, MeshFormat::threemf, b);
  EXPECT_EQ(a.bytes(), b.bytes());
  // A ZIP archive ends with its end-of-central-directory record naming three entries.
  const std::vector<char>& bytes = a.bytes();
  ASSERT_GE(bytes.size(), 22u);
  const char* end = bytes.data() + bytes.size() - 22;
  EXPECT_EQ(std::memcmp(end, "PK\x05\x06", 4), 0);
  EXPECT_EQ(static_cast<unsigned char>(end[10]), 3u);
}

// The lists of a VRML IndexedFaceSet field, as the numbers between "<field> [" and "]".
std::vector<double> vrml_list(const std::string& text, const std::string& field) {
  const std::size_t at = text.find(field + " [");
  if (at == std::string::npos) return {};
  const std::size_t begin = at + field.size() + 2, end = text.find(']', begin);
  std::string inner = text.substr(begin, end - begin);
  for (char& c : inner) c = c == ',' ? ' ' : c;
  std::istringstream in(inner);
  std::vector<double> values;
  for (double v; in >> v;) values.push_back(v);
  return values;
}

TEST(Vrml, IndexedFaceSetHoldsPositionsColoursAndFaces) {
  test::TempDir dir;
  Mesh mesh = colored_sphere();
  compute_vertex_normals(mesh);
  write_mesh(mesh, dir / "sphere.wrl");
  const std::string text = file_bytes(dir / "sphere.wrl");
  ASSERT_EQ(text.rfind("#VRML V2.0 utf8\n", 0), 0u);
  EXPECT_NE(text.find("colorPerVertex TRUE"), std::string::npos);
  const std::vector<double> points = vrml_list(text, "point");
  const std::vector<double> colors = vrml_list(text, "color");
  const std::vector<double> normals = vrml_list(text, "vector");
  const std::vector<double> faces = vrml_list(text, "coordIndex");
  ASSERT_EQ(points.size(), 3 * mesh.vertex_count());
  ASSERT_EQ(colors.size(), 3 * mesh.vertex_count());
  ASSERT_EQ(normals.size(), 3 * mesh.vertex_count());
  ASSERT_EQ(faces.size(), 4 * mesh.face_count());
  for (std::size_t i = 0; i < mesh.vertex_count(); ++i) {
    for (int k = 0; k < 3; ++k) {
      ASSERT_EQ(static_cast<float>(points[3 * i + static_cast<std::size_t>(k)]), mesh.positions[i][k]);
      ASSERT_EQ(static_cast<float>(normals[3 * i + static_cast<std::size_t>(k)]), mesh.normals[i][k]);
    }
    const Rgba8 c = mesh.colors[i];
    ASSERT_EQ(std::lround(colors[3 * i] * 255), c.r);
    ASSERT_EQ(std::lround(colors[3 * i + 1] * 255), c.g);
    ASSERT_EQ(std::lround(colors[3 * i + 2] * 255), c.b);
  }
  for (std::size_t t = 0; t < mesh.face_count(); ++t) {
    for (int k = 0; k < 3; ++k) ASSERT_EQ(faces[4 * t + static_cast<std::size_t>(k)], mesh.triangles[t][static_cast<std::size_t>(k)]);
    ASSERT_EQ(faces[4 * t + 3], -1.0);
  }
}

TEST(Vrml, UncolouredMeshHasNoColourNode) {
  MemorySink sink;
  WriteOptions options;
  options.normals = false;
  write_mesh_to_sink(test::tetrahedron(), MeshFormat::vrml, sink, options);
  const std::string text(sink.bytes().begin(), sink.bytes().end());
  EXPECT_EQ(text.find("Color {"), std::string::npos);
  EXPECT_EQ(text.find("Normal {"), std::string::npos);
  EXPECT_EQ(vrml_list(text, "coordIndex").size(), 16u);
}

TEST(StlWrite, BinaryTrianglesWithUnitNormalsReadBackByTheReader) {
  test::TempDir dir;
  const Mesh mesh = test::icosphere(1);
  write_mesh(mesh, dir / "sphere.stl");
  const std::string bytes = file_bytes(dir / "sphere.stl");
  ASSERT_EQ(bytes.size(), 84 + 50 * mesh.face_count());
  EXPECT_NE(bytes.rfind("solid", 0), 0u) << "a binary STL header must not begin with 'solid'";
  std::uint32_t count = 0;
  std::memcpy(&count, bytes.data() + 80, 4);
  EXPECT_EQ(count, mesh.face_count());
  for (std::size_t t = 0; t < mesh.face_count(); ++t) {
    float record[12];
    std::memcpy(record, bytes.data() + 84 + 50 * t, sizeof record);
    const Triangle& tri = mesh.triangles[t];
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k < 3; ++k) ASSERT_EQ(record[3 + 3 * c + k], mesh.positions[tri[static_cast<std::size_t>(c)]][k]);
    const Vec3f n(record[0], record[1], record[2]);
    const Vec3f expected = face_normal_weighted(mesh, tri).normalized();
    ASSERT_NEAR(n.norm(), 1.0f, 1e-6f);
    ASSERT_GT(n.dot(expected), 0.99999f);
  }
  // The reader welds the soup back: the icosphere has no duplicate positions, so it is the same mesh.
  const Mesh back = read_mesh(dir / "sphere.stl");
  ASSERT_EQ(back.face_count(), mesh.face_count());
  for (std::size_t t = 0; t < mesh.face_count(); ++t) {
    for (std::size_t c = 0; c < 3; ++c)
      ASSERT_EQ(back.positions[back.triangles[t][c]], mesh.positions[mesh.triangles[t][c]]);
  }
}

TEST(PrintFormats, AreWrittenOnly) {
  test::TempDir dir;
  write_mesh(test::tetrahedron(), dir / "t.3mf");
  write_mesh(test::tetrahedron(), dir / "t.wrl");
  EXPECT_FALSE(is_readable(MeshFormat::threemf));
  EXPECT_TRUE(is_readable(MeshFormat::stl));
  for (const char* name : {"t.3mf", "t.wrl"}) {
    try {
      read_mesh(dir / name);
      ADD_FAILURE() << name << " was read";
    } catch (const IoError& e) {
      EXPECT_NE(std::string(e.what()).find("does not read"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace scanpaint::io

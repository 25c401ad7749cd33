// Format-independent behaviour of read_mesh / write_mesh: dispatch, round trips of every writable format
// through real files, vertex order on the bunny, and the no-partial-output guarantee.

#include "io/mesh_io.h"

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <csignal>
#include <cstring>
#include <fstream>
#include <random>

#include "core/errors.h"
#include "support/temp_dir.h"
#include "support/test_meshes.h"

namespace scanpaint::io {
namespace {

Mesh colourful_sphere() {
  Mesh m = test::icosphere(2);
  // Coordinates that are not short decimals, so text formats must print round-trip digits.
  for (auto& p : m.positions) p = p * 0.1234567f + Vec3f(1.0f / 3.0f, -2.0f / 7.0f, 1e-3f);
  m.positions.push_back({0.1f, 0.2f, 0.3f});  // unreferenced, must survive in place
  test::randomize_colors(m, 11);
  return m;
}

void expect_same_geometry(const Mesh& a, const Mesh& b) {
  ASSERT_EQ(a.vertex_count(), b.vertex_count());
  ASSERT_EQ(a.face_count(), b.face_count());
  for (std::size_t v = 0; v < a.vertex_count(); ++v)
    ASSERT_EQ(std::memcmp(a.positions[v].data(), b.positions[v].data(), sizeof(Vec3f)), 0) << "vertex " << v;
  for (std::size_t f = 0; f < a.face_count(); ++f) ASSERT_EQ(a.triangles[f], b.triangles[f]) << "face " << f;
}

TEST(MeshIo, FormatFromExtension) {
  EXPECT_EQ(format_from_extension("a/b/c.PLY"), MeshFormat::ply);
  EXPECT_EQ(format_from_extension("x.obj"), MeshFormat::obj);
  EXPECT_EQ(format_from_extension("x.off"), MeshFormat::off);
  EXPECT_EQ(format_from_extension("x.stl"), MeshFormat::stl);
  EXPECT_EQ(format_from_extension("x.glb"), MeshFormat::glb);
  EXPECT_THROW(format_from_extension("x.fbx"), IoError);
  EXPECT_THROW(format_from_extension("noextension"), IoError);
}

class RoundTrip : public ::testing::TestWithParam<std::tuple<std::string, bool>> {};

TEST_P(RoundTrip, PositionsBitExactColoursExactOrderKept) {
  const auto [ext, ascii] = GetParam();
  test::TempDir dir;
  Mesh m = colourful_sphere();
  const bool keeps_alpha = ext == ".ply" || ext == ".glb" || ext == ".off";
  if (!keeps_alpha)
    for (auto& c : m.colors) c.a = 255;
  WriteOptions options;
  options.ascii = ascii;
  const auto path = dir / ("mesh" + ext);
  write_mesh(m, path, options);
  const Mesh back = read_mesh(path);
  expect_same_geometry(m, back);
  ASSERT_TRUE(back.has_colors()) << ext;
  for (std::size_t v = 0; v < m.vertex_count(); ++v) ASSERT_EQ(back.colors[v], m.colors[v]) << ext << " vertex " << v;
}

INSTANTIATE_TEST_SUITE_P(AllWritableFormats, RoundTrip,
                         ::testing::Values(std::tuple{".ply", false}, std::tuple{".ply", true},
                                           std::tuple{".obj", false}, std::tuple{".off", false},
                                           std::tuple{".glb", false}));

TEST(MeshIo, MaterialsSurvivePlyAndGlb) {
  test::TempDir dir;
  Mesh m = colourful_sphere();
  m.materials.resize(m.vertex_count());
  std::mt19937 rng(3);
  for (auto& mat : m.materials) mat = {static_cast<std::uint8_t>(rng() & 255), static_cast<std::uint8_t>(rng() & 255)};
  for (const char* name : {"m.ply", "m.glb"}) {
    write_mesh(m, dir / name);
    const Mesh back = read_mesh(dir / name);
    ASSERT_TRUE(back.has_materials()) << name;
    for (std::size_t v = 0; v < m.vertex_count(); ++v) ASSERT_EQ(back.materials[v], m.materials[v]) << name;
  }
}

TEST(MeshIo, Glmark2BunnyCountsAndOrderSurviveEveryFormat) {
  const Mesh bunny = read_mesh(test::glmark2_bunny_path());
  EXPECT_EQ(bunny.vertex_count(), 34835u);
  EXPECT_EQ(bunny.face_count(), 69666u);
  test::TempDir dir;
  for (const char* name : {"b.ply", "b.glb", "b.obj", "b.off"}) {
    write_mesh(bunny, dir / name);
    expect_same_geometry(bunny, read_mesh(dir / name));
  }
}

TEST(MeshIo, StanfordBunnyKeepsUnreferencedVerticesInOrder) {
  const auto path = test::stanford_bunny_path();
  if (!path) GTEST_SKIP() << "bun_zipper (../shared/data/stanford-bunny.obj) not present";
  const Mesh bunny = read_mesh(*path);
  EXPECT_EQ(bunny.vertex_count(), 35947u);
  EXPECT_EQ(bunny.face_count(), 69451u);
  EXPECT_EQ(count_unreferenced_vertices(bunny), 1113u);
  test::TempDir dir;
  for (const char* name : {"z.ply", "z.glb", "z.obj"}) {
    write_mesh(bunny, dir / name);
    expect_same_geometry(bunny, read_mesh(dir / name));
  }
}

TEST(MeshIo, MissingFileAndDirectoryAreIoErrors) {
  test::TempDir dir;
  EXPECT_THROW(read_mesh(dir / "absent.ply"), IoError);
  std::filesystem::create_directory(dir / "d.ply");
  EXPECT_THROW(read_mesh(dir / "d.ply"), IoError);
  try {
    read_mesh(dir / "absent.obj");
    FAIL();
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("absent.obj"), std::string::npos);
  }
}

TEST(MeshIo, EmptyFileIsAnErrorInEveryFormat) {
  test::TempDir dir;
  for (const char* name : {"e.ply", "e.obj", "e.off", "e.stl", "e.glb"}) {
    std::ofstream(dir / name).close();
    EXPECT_THROW(read_mesh(dir / name), IoError) << name;
  }
}

std::vector<std::filesystem::path> listing(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> out;
  for (auto& e : std::filesystem::directory_iterator(dir)) out.push_back(e.path().filename());
  std::sort(out.begin(), out.end());
  return out;
}

TEST(MeshIo, FailedWriteLeavesNoFileAndKeepsTheOldOne) {
  test::TempDir dir;
  const Mesh good = test::tetrahedron();
  write_mesh(good, dir / "keep.ply");
  const auto before = listing(dir.path());
  std::ifstream in(dir / "keep.ply", std::ios::binary);
  const std::string old_bytes((std::istreambuf_iterator<char>(in)), {});

  Mesh bad = test::tetrahedron();
  bad.triangles.push_back({0, 1, 7});  // out of range
  EXPECT_THROW(write_mesh(bad, dir / "keep.ply"), IoError);
  EXPECT_THROW(write_mesh(bad, dir / "new.glb"), IoError);
  EXPECT_THROW(write_mesh(good, dir / "no-such-dir" / "x.ply"), IoError);
  Mesh nothing_to_print = test::tetrahedron();
  nothing_to_print.triangles = {{0, 0, 1}};
  EXPECT_THROW(write_mesh(nothing_to_print, dir / "x.3mf"), IoError);
  EXPECT_EQ(listing(dir.path()), before);
  std::ifstream again(dir / "keep.ply", std::ios::binary);
  EXPECT_EQ(std::string((std::istreambuf_iterator<char>(again)), {}), old_bytes);
}

// An output path that is a symbolic link is written through to the link's target; the link stays.
TEST(MeshIo, WritingThroughASymbolicLinkKeepsTheLink) {
  namespace fs = std::filesystem;
  test::TempDir dir;
  fs::create_directory(dir / "store");
  write_mesh(test::tetrahedron(), dir / "store" / "real.ply");
  fs::create_symlink("store/real.ply", dir / "link.ply");  // relative, resolved from the link's directory
  fs::create_symlink(dir / "link.ply", dir / "chain.ply");  // a link to a link

  const Mesh sphere = colourful_sphere();
  write_mesh(sphere, dir / "chain.ply");
  EXPECT_TRUE(fs::is_symlink(dir / "chain.ply"));
  EXPECT_TRUE(fs::is_symlink(dir / "link.ply"));
  EXPECT_EQ(read_mesh(dir / "store" / "real.ply").vertex_count(), sphere.vertex_count());
  EXPECT_EQ(std::distance(fs::directory_iterator(dir / "store"), fs::directory_iterator{}), 1)
      << "no temporary left beside the target";

  // A dangling link is written through too, creating its target.
  fs::create_symlink("store/new.glb", dir / "dangling.glb");
  write_mesh(sphere, dir / "dangling.glb");
  EXPECT_TRUE(fs::is_symlink(dir / "dangling.glb"));
  EXPECT_TRUE(fs::is_regular_file(dir / "store" / "new.glb"));

  // A loop of links is an error naming the path, and writes nothing.
  fs::create_symlink("loop-b.ply", dir / "loop-a.ply");
  fs::create_symlink("loop-a.ply", dir / "loop-b.ply");
  try {
    write_mesh(sphere, dir / "loop-a.ply");
    ADD_FAILURE() << "a loop of links was written";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("loop-a.ply"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("symbolic links"), std::string::npos) << e.what();
  }
}

TEST(MeshIo, WriteBeyondFileSizeLimitFailsCleanly) {
  test::TempDir dir;
  const Mesh big = test::icosphere(5);  // ~10k vertices, ~20k faces: a few hundred kB
  write_mesh(test::tetrahedron(), dir / "old.ply");
  const auto old_size = std::filesystem::file_size(dir / "old.ply");
  // Lower only the soft limit, so it can be restored afterwards; ignore SIGXFSZ to get EFBIG instead.
  rlimit saved{};
  ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &saved), 0);
  auto* old_handler = std::signal(SIGXFSZ, SIG_IGN);
  rlimit small = saved;
  small.rlim_cur = 64 * 1024;
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small), 0);
  bool threw = false;
  try {
    write_mesh(big, dir / "old.ply");
  } catch (const IoError&) {
    threw = true;
  }
  setrlimit(RLIMIT_FSIZE, &saved);
  std::signal(SIGXFSZ, old_handler);
  EXPECT_TRUE(threw);
  EXPECT_EQ(std::filesystem::file_size(dir / "old.ply"), old_size);
  EXPECT_EQ(listing(dir.path()).size(), 1u);
}


// A mesh that would not fit in memory is refused with an estimate before its arrays are allocated. The
// available memory is given explicitly, so the test does not depend on the machine.
TEST(MeshIo, MeshTooLargeForMemoryIsRefusedWithAnEstimate) {
  test::TempDir dir;
  const Mesh sphere = test::icosphere(3);
  write_mesh(sphere, dir / "sphere.ply");
  const auto size = std::filesystem::file_size(dir / "sphere.ply");
  ReadOptions tight;
  tight.available_memory_bytes = size;  // the file alone fits, the file and its arrays do not
  try {
    (void)read_mesh(dir / "sphere.ply", tight);
    FAIL() << "expected ResourceLimit";
  } catch (const ResourceLimit& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("sphere.ply"), std::string::npos) << what;
    EXPECT_NE(what.find("needs about"), std::string::npos) << what;
    EXPECT_NE(what.find("is available"), std::string::npos) << what;
  }
  // Enough memory, or the check turned off: the same file reads.
  ReadOptions ample;
  ample.available_memory_bytes = 3 * size;
  EXPECT_EQ(read_mesh(dir / "sphere.ply", ample).vertex_count(), sphere.vertex_count());
  ReadOptions unchecked = tight;
  unchecked.check_memory = false;
  EXPECT_EQ(read_mesh(dir / "sphere.ply", unchecked).vertex_count(), sphere.vertex_count());
}

// From memory (no file size to go by), PLY and OFF check what their headers announce: 12 bytes a position
// and 12 a triangle, plus the attributes present.
TEST(MeshIo, HeaderCountsAreCheckedAgainstMemory) {
  const Mesh sphere = test::icosphere(2);
  for (const MeshFormat format : {MeshFormat::ply, MeshFormat::off}) {
    MemorySink sink;
    WriteOptions no_normals;
    no_normals.normals = false;
    write_mesh_to_sink(sphere, format, sink, no_normals);
    const std::uint64_t arrays = sphere.vertex_count() * sizeof(Vec3f) + sphere.face_count() * sizeof(Triangle);
    ReadOptions below;
    below.available_memory_bytes = arrays - 1;
    EXPECT_THROW((void)read_mesh_from_memory(sink.bytes(), format, "m", below), ResourceLimit) << to_string(format);
    ReadOptions enough;
    enough.available_memory_bytes = 2 * arrays + 16 * sphere.vertex_count();
    EXPECT_EQ(read_mesh_from_memory(sink.bytes(), format, "m", enough).face_count(), sphere.face_count())
        << to_string(format);
  }
}

}  // namespace
}  // namespace scanpaint::io

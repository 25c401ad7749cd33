#include "session/project.h"

#include <gtest/gtest.h>
#include <sched.h>
#include <sys/mount.h>

#include "core/errors.h"
#include "io/mesh_io.h"
#include "session/hash.h"
#include "session/memory_budget.h"
#include "session_test_support.h"
#include "support/temp_dir.h"
#include "support/test_meshes.h"

namespace scanpaint::session {
namespace {

using test::identical;

Project sample_project() {
  Project p;
  p.id = 0xfeedface12345678ull;
  p.mesh_source = "/scans/bunny.ply";
  p.mesh_source_bytes = 987654;
  p.mesh_source_hash = 0x0102030405060708ull;
  p.mesh = scanpaint::test::icosphere(2);
  scanpaint::test::randomize_colors(p.mesh, 3);
  compute_vertex_normals(p.mesh);
  p.mesh.ensure_materials({10, 20});
  p.mesh.materials[5] = {200, 100};
  p.mesh.positions[3] *= 1.01f;           // a displaced vertex
  p.mesh.positions.push_back({2, 2, 2});  // an unreferenced one
  p.mesh.normals.push_back({0, 0, 1});
  p.mesh.colors.push_back({1, 2, 3, 4});
  p.mesh.materials.push_back({5, 6});
  p.mesh.units = LengthUnit::mm;
  registration::RegistrationRecord reg;
  reg.mesh_from_tracker.scale = 25.4;
  reg.mesh_from_tracker.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()));
  reg.mesh_from_tracker.translation = Eigen::Vector3d(1, 2, 3);
  reg.rms = 0.02;
  reg.inlier_fraction = 0.9;
  reg.iterations = 4;
  reg.converged = true;
  reg.method = "pairs+icp";
  reg.tracker_units = LengthUnit::in;
  reg.mesh_units = LengthUnit::mm;
  p.registration = reg;
  paint::Brush a, b;
  a.shape.radius = 0.05f;
  b.shape.kind = paint::BrushShapeKind::cylinder;
  b.shape.radius = 0.1f;
  b.shape.length = 0.3f;
  b.filter.kind = paint::FilterKind::blend;
  b.filter.alpha = 0.25f;
  b.source = std::make_shared<paint::SolidColor>(Rgba8{9, 8, 7, 255});
  p.brushes = {a, b};
  p.active_brush = 1;
  p.tracker.source = "fastrak";
  p.tracker.device = "/dev/ttyUSB0";
  p.tracker.baud = 38400;
  p.tracker.stylus_station = 2;
  p.tracker.units = LengthUnit::cm;
  p.tracker.tip_offset = Eigen::Vector3d(5.25, 0.125, -0.5);
  p.tracker.filter.enabled = true;
  p.tracker.filter.position_beta = 0.75;
  return p;
}

TEST(Project, RoundTripKeepsEverything) {
  const Project p = sample_project();
  const Project q = decode_project(encode_project(p), "p.scanpaint");
  EXPECT_EQ(q.id, p.id);
  EXPECT_EQ(q.mesh_source, p.mesh_source);
  EXPECT_EQ(q.mesh_source_bytes, p.mesh_source_bytes);
  EXPECT_EQ(q.mesh_source_hash, p.mesh_source_hash);
  EXPECT_TRUE(identical(q.mesh, p.mesh));
  ASSERT_TRUE(q.registration);
  EXPECT_TRUE(q.registration->mesh_from_tracker.matrix().isApprox(p.registration->mesh_from_tracker.matrix(), 1e-12));
  EXPECT_EQ(q.registration->method, "pairs+icp");
  ASSERT_EQ(q.brushes.size(), 2u);
  EXPECT_EQ(q.active_brush, 1u);
  EXPECT_EQ(q.brushes[1].shape.kind, paint::BrushShapeKind::cylinder);
  EXPECT_FLOAT_EQ(q.brushes[1].shape.length, 0.3f);
  EXPECT_FLOAT_EQ(q.brushes[1].filter.alpha, 0.25f);
  EXPECT_EQ(q.tracker.source, "fastrak");
  EXPECT_EQ(q.tracker.device, "/dev/ttyUSB0");
  EXPECT_EQ(q.tracker.baud, 38400);
  EXPECT_EQ(q.tracker.stylus_station, 2);
  EXPECT_EQ(q.tracker.units, LengthUnit::cm);
  ASSERT_TRUE(q.tracker.tip_offset);
  EXPECT_EQ(*q.tracker.tip_offset, *p.tracker.tip_offset);
  EXPECT_TRUE(q.tracker.filter.enabled);
  EXPECT_EQ(q.tracker.filter.position_beta, 0.75);
  EXPECT_EQ(encode_project(q), encode_project(p));
}

// A survey-scale mesh's global shift (Mesh::global_shift) is kept, to double precision; a project without
// one (every project written before the key existed) reads with zero shift and writes no key.
TEST(Project, KeepsTheMeshGlobalShift) {
  Project p = sample_project();
  EXPECT_EQ(encode_project(p).find("global_shift"), std::string::npos);
  EXPECT_EQ(decode_project(encode_project(p), "p.scanpaint").mesh.global_shift, Vec3d::Zero());
  p.mesh.global_shift = Vec3d(500000, 4500001, 123.25);
  const Project q = decode_project(encode_project(p), "p.scanpaint");
  EXPECT_EQ(q.mesh.global_shift, p.mesh.global_shift);
  EXPECT_EQ(encode_project(q), encode_project(p));
  p.mesh.global_shift.x() = 0.1 + 1e6;  // not a short decimal: still exact
  EXPECT_EQ(decode_project(encode_project(p), "p.scanpaint").mesh.global_shift, p.mesh.global_shift);
}

TEST(Project, NewProjectRecordsTheSourceAndItsHash) {
  scanpaint::test::TempDir dir;
  Mesh mesh = scanpaint::test::icosphere(1);
  io::write_mesh(mesh, dir / "ball.ply");
  const Project p = new_project(dir / "ball.ply");
  const std::string bytes = test::read_bytes(dir / "ball.ply");
  EXPECT_EQ(p.mesh_source_hash, hash64(bytes.data(), bytes.size()));
  EXPECT_EQ(p.mesh_source_bytes, bytes.size());
  EXPECT_EQ(p.mesh.vertex_count(), mesh.vertex_count());
  EXPECT_TRUE(source_unchanged(p));
  mesh.positions[0].x() += 0.5f;
  io::write_mesh(mesh, dir / "ball.ply");
  EXPECT_FALSE(source_unchanged(p));
  EXPECT_NE(new_project(dir / "ball.ply").id, p.id);
}

TEST(Project, EveryTruncationIsACleanIoError) {
  const std::string bytes = encode_project(sample_project());
  for (std::size_t n = 0; n < bytes.size(); n += 1 + n / 64) {
    try {
      decode_project(std::string_view(bytes).substr(0, n), "p.scanpaint");
      ADD_FAILURE() << "a project cut at " << n << " bytes was accepted";
    } catch (const IoError& e) {
      EXPECT_EQ(e.file(), "p.scanpaint");
    }
  }
}

TEST(Project, EverySingleByteCorruptionIsACleanIoError) {
  Project p = sample_project();
  p.mesh = scanpaint::test::tetrahedron();  // keep the file small enough to flip every byte
  const std::string bytes = encode_project(p);
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    std::string bad = bytes;
    bad[i] = static_cast<char>(bad[i] ^ 0x5A);
    EXPECT_THROW(decode_project(bad, "p.scanpaint"), IoError) << "byte " << i;
  }
}

TEST(Project, AbsurdSizesAreRefusedBeforeAllocating) {
  const std::string bytes = encode_project(sample_project());
  // The META chunk's length (after magic, version and count, and its tag) claims 2^60 bytes.
  std::string huge = bytes;
  const std::uint64_t absurd = std::uint64_t{1} << 60;
  std::memcpy(huge.data() + 20, &absurd, 8);
  try {
    decode_project(huge, "p.scanpaint");
    ADD_FAILURE();
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("does not fit"), std::string::npos) << e.what();
    EXPECT_EQ(e.where().byte_offset, 28u);
  }
  std::string chunks = bytes;
  const std::uint32_t many = 1u << 30;
  std::memcpy(chunks.data() + 12, &many, 4);
  EXPECT_THROW(decode_project(chunks, "p.scanpaint"), IoError);
}

TEST(Project, MeshThatWouldNotFitInMemoryIsRefusedWithAnEstimate) {
  try {
    check_mesh_fits(100'000'000, 200'000'000, "huge.ply", std::uint64_t{8} << 30);
    ADD_FAILURE();
  } catch (const ResourceLimit& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("huge.ply"), std::string::npos);
    EXPECT_NE(what.find("38.7 GiB"), std::string::npos) << what;  // 100M * 160 + 200M * 128 bytes
    EXPECT_NE(what.find("8.0 GiB"), std::string::npos) << what;
  }
  EXPECT_NO_THROW(check_mesh_fits(35'000, 70'000, "bunny", std::uint64_t{1} << 30));
  const auto available = available_memory_bytes();
  ASSERT_TRUE(available);
  EXPECT_GT(*available, 0u);
  // A mesh larger than this machine's memory, as the project reader sees it.
  EXPECT_THROW(check_mesh_fits(*available / 100, *available / 100, "from meminfo"), ResourceLimit);
}

TEST(Project, SaveIsAtomicWhenTheFileSizeLimitIsHit) {
  scanpaint::test::TempDir dir;
  const auto path = dir / "p.scanpaint";
  Project small = sample_project();
  small.mesh = scanpaint::test::tetrahedron();
  save_project(small, path);
  const std::string before = test::read_bytes(path);
  const int status = test::in_child([&] {
    Project big = sample_project();
    big.mesh = scanpaint::test::icosphere(4);  // ~100 KiB
    test::FileSizeLimit limit(16 * 1024);
    try {
      save_project(big, path);
    } catch (const IoError& e) {
      return std::string(e.what()).find(path.string()) != std::string::npos ? 0 : 3;
    }
    return 2;
  });
  EXPECT_EQ(status, 0) << "2: the save succeeded; 3: the message does not name the file";
  EXPECT_EQ(test::read_bytes(path), before);
  EXPECT_EQ(test::files_starting_with(dir.path(), "p.scanpaint.tmp").size(), 0u);
}

TEST(Project, SaveIsAtomicOnAFullFilesystem) {
  scanpaint::test::TempDir dir;
  const int status = test::in_child([&] {
    // A private mount namespace, so the small tmpfs disappears with this child.
    if (unshare(CLONE_NEWNS) != 0 || mount(nullptr, "/", nullptr, MS_REC | MS_PRIVATE, nullptr) != 0) return 77;
    if (mount("tmpfs", dir.path().c_str(), "tmpfs", 0, "size=256k") != 0) return 77;
    const auto path = dir / "p.scanpaint";
    Project small = sample_project();
    small.mesh = scanpaint::test::tetrahedron();
    save_project(small, path);
    const std::string before = test::read_bytes(path);
    Project big = sample_project();
    big.mesh = scanpaint::test::icosphere(5);  // ~400 KiB: more than the filesystem holds
    bool refused = false;
    try {
      save_project(big, path);
    } catch (const IoError& e) {
      refused = std::string(e.what()).find("No space left") != std::string::npos;
      if (!refused) std::fprintf(stderr, "%s\n", e.what());
    }
    if (!refused) return 2;
    if (test::read_bytes(path) != before) return 3;
    if (!test::files_starting_with(dir.path(), "p.scanpaint.tmp").empty()) return 4;
    // And the old file still loads.
    return identical(load_project(path).mesh, small.mesh) ? 0 : 5;
  });
  if (status == 77) GTEST_SKIP() << "cannot mount a tmpfs here (needs CAP_SYS_ADMIN)";
  EXPECT_EQ(status, 0) << "2: no ENOSPC; 3: old file changed; 4: temporary left; 5: old file unreadable";
}

TEST(Project, SaveWithoutPermissionLeavesTheOldFile) {
  scanpaint::test::TempDir dir;
  const auto path = dir / "p.scanpaint";
  Project p = sample_project();
  save_project(p, path);
  const std::string before = test::read_bytes(path);
  std::filesystem::permissions(dir.path(), std::filesystem::perms::owner_all | std::filesystem::perms::group_read |
                                               std::filesystem::perms::group_exec |
                                               std::filesystem::perms::others_read |
                                               std::filesystem::perms::others_exec);
  const int status = test::in_child([&] {
    // Root ignores permissions: become nobody (when running as root) so that they apply.
    if (geteuid() == 0 && setuid(65534) != 0) return 77;
    p.mesh.colors[0] = {0, 0, 0, 0};
    try {
      save_project(p, path);
    } catch (const IoError& e) {
      return std::string(e.what()).find("Permission denied") != std::string::npos ? 0 : 3;
    }
    return 2;
  });
  if (status == 77) GTEST_SKIP() << "cannot drop privileges";
  EXPECT_EQ(status, 0);
  EXPECT_EQ(test::read_bytes(path), before);
}

TEST(Project, SaveIntoAVanishedDirectoryTellsWhy) {
  scanpaint::test::TempDir dir;
  std::filesystem::create_directory(dir / "gone");
  const auto path = dir / "gone" / "p.scanpaint";
  std::filesystem::remove(dir / "gone");
  try {
    save_project(sample_project(), path);
    ADD_FAILURE();
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("No such file or directory"), std::string::npos) << e.what();
    EXPECT_EQ(e.file(), path);
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "gone"));
}

TEST(Project, MetaErrorsNameTheKey) {
  Project p = sample_project();
  p.tracker.source = "carrier pigeon";
  // Encoding does not check the source name; decoding does, and says which key.
  const std::string bytes = encode_project(p);
  try {
    decode_project(bytes, "p.scanpaint");
    ADD_FAILURE();
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("tracker.source"), std::string::npos) << e.what();
  }
  p = sample_project();
  p.active_brush = 5;
  EXPECT_THROW(encode_project(p), InvalidInput);
  EXPECT_THROW(save_project(p, "/nonexistent/p.scanpaint"), IoError);
}

TEST(Project, TrackerPanelSettingsRoundTrip) {
  Project p = sample_project();
  p.tracker.source = "virtual_fastrak";
  p.tracker.replay_speed = 2.5;
  p.tracker.replay_loop = true;
  p.tracker.virtual_fastrak = {"idle", 1234, 0.75, 90, 0.01, 42};
  const Project q = decode_project(encode_project(p), "p.scanpaint");
  EXPECT_EQ(q.tracker.source, "virtual_fastrak");
  EXPECT_EQ(q.tracker.replay_speed, 2.5);
  EXPECT_TRUE(q.tracker.replay_loop);
  EXPECT_EQ(q.tracker.virtual_fastrak.hand, "idle");
  EXPECT_EQ(q.tracker.virtual_fastrak.scan_count, 1234u);
  EXPECT_EQ(q.tracker.virtual_fastrak.inches_per_mesh_unit, 0.75);
  EXPECT_EQ(q.tracker.virtual_fastrak.rate_hz, 90);
  EXPECT_EQ(q.tracker.virtual_fastrak.noise_in, 0.01);
  EXPECT_EQ(q.tracker.virtual_fastrak.seed, 42u);

  p.tracker.virtual_fastrak.hand = "wave";
  try {
    decode_project(encode_project(p), "p.scanpaint");
    ADD_FAILURE();
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("tracker.virtual_fastrak.hand"), std::string::npos) << e.what();
  }
}

TEST(Project, VersionOneFilesStillOpen) {
  // Written by the version 1 build (kept as a fuzzer seed): no replay or virtual_fastrak keys.
  const auto path = std::filesystem::path(SCANPAINT_SOURCE_DIR) / "fuzz" / "corpus" / "project" / "full-v1.scanpaint";
  const std::string bytes = test::read_bytes(path);
  ASSERT_GT(bytes.size(), 12u);
  std::uint32_t version = 0;
  std::memcpy(&version, bytes.data() + 8, 4);
  ASSERT_EQ(version, 1u) << "the seed is not a version 1 file any more";
  const Project p = load_project(path);
  const TrackerSettings defaults;
  EXPECT_EQ(p.tracker.replay_speed, defaults.replay_speed);
  EXPECT_EQ(p.tracker.virtual_fastrak.scan_count, defaults.virtual_fastrak.scan_count);
  EXPECT_FALSE(p.tracker.reference_station) << "a file without the key has no reference station";
  EXPECT_GT(p.mesh.vertex_count(), 0u);
}

// The tracker panel's reference station (a sensor fixed to the object): kept, absent when none, checked.
TEST(Project, TheReferenceStationRoundTripsAndIsChecked) {
  Project p = sample_project();
  p.tracker.stylus_station = 3;
  p.tracker.reference_station = 2;
  const Project q = decode_project(encode_project(p), "p.scanpaint");
  EXPECT_EQ(q.tracker.stylus_station, 3);
  EXPECT_EQ(q.tracker.reference_station, std::optional<int>(2));
  p.tracker.reference_station.reset();
  EXPECT_FALSE(decode_project(encode_project(p), "p.scanpaint").tracker.reference_station);
  // The journal's settings record carries it too.
  p.tracker.reference_station = 4;
  Project settings_only = sample_project();
  decode_settings(encode_settings(p), "journal", settings_only);
  EXPECT_EQ(settings_only.tracker.reference_station, std::optional<int>(4));

  // The stylus's own station, or one out of range, cannot be written, and is named when read.
  for (const int bad : {3, 0, 65}) {
    SCOPED_TRACE(bad);
    p.tracker.reference_station = bad;
    EXPECT_THROW(encode_project(p), InvalidInput);
  }
  p.tracker.reference_station = 2;
  std::string text = encode_settings(p);
  const std::string key = "\"reference_station\":2";
  const std::size_t at = text.find(key);
  ASSERT_NE(at, std::string::npos) << text;
  for (const char* bad : {"3", "0", "\"two\"", "2.5"}) {
    SCOPED_TRACE(bad);
    std::string edited = text;
    edited.replace(at, key.size(), std::string("\"reference_station\":") + bad);
    Project target = sample_project();
    try {
      decode_settings(edited, "journal", target);
      ADD_FAILURE() << "accepted " << bad;
    } catch (const IoError& e) {
      EXPECT_NE(std::string(e.what()).find("tracker.reference_station"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace scanpaint::session

#include "render/null_renderer.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/errors.h"
#include "render/snapshot.h"
#include "support/test_meshes.h"

namespace scanpaint::render {
namespace {

TEST(NullRenderer, RecordsUploadsAndFrames) {
  Mesh mesh = test::icosphere(1);
  NullRenderer r;
  r.upload_mesh(mesh);
  EXPECT_EQ(r.uploaded_vertex_count(), mesh.vertex_count());
  EXPECT_EQ(r.uploaded_face_count(), mesh.face_count());
  EXPECT_EQ(r.counters().mesh_bytes, full_upload_bytes(mesh));
  const std::vector<VertexRange> ranges = {{0, 3}, {10, 2}};
  r.upload_ranges(mesh, ranges, attribute::kPositions | attribute::kNormals);
  ASSERT_EQ(r.range_uploads().size(), 1u);
  EXPECT_EQ(r.range_uploads()[0].attributes, attribute::kPositions | attribute::kNormals);
  EXPECT_EQ(r.counters().mesh_bytes, full_upload_bytes(mesh) + 5 * 24);
  Overlay overlay;
  overlay.lines.push_back({Vec3f::Zero(), {}});
  overlay.lines.push_back({Vec3f::Ones(), {}});
  FrameDesc frame;
  frame.width = 4;
  frame.height = 3;
  frame.background = {1, 2, 3, 255};
  r.draw(frame, overlay);
  EXPECT_EQ(r.counters().frames, 1u);
  EXPECT_EQ(r.counters().overlay_bytes, 2 * sizeof(OverlayVertex));
  const RgbaImage image = r.read_pixels();
  EXPECT_EQ(image.width, 4);
  EXPECT_EQ(image.at(3, 2), (Rgba8{1, 2, 3, 255}));
}

TEST(NullRenderer, RejectsRangesOutsideTheMesh) {
  Mesh mesh = test::tetrahedron();
  NullRenderer r;
  const std::vector<VertexRange> inside = {{0, 4}};
  EXPECT_THROW(r.upload_ranges(mesh, inside, attribute::kColors), InvalidInput);  // nothing uploaded yet
  r.upload_mesh(mesh);
  r.upload_ranges(mesh, inside, attribute::kColors);
  const std::vector<VertexRange> outside = {{3, 2}};
  EXPECT_THROW(r.upload_ranges(mesh, outside, attribute::kColors), InvalidInput);
  Mesh bigger = test::icosphere(1);
  EXPECT_THROW(r.upload_ranges(bigger, inside, attribute::kColors), InvalidInput);
}

TEST(NullRenderer, SnapshotAndTurntableDrawEachFrame) {
  Mesh mesh = test::icosphere(1);
  NullRenderer r;
  SnapshotOptions options;
  options.width = 32;
  options.height = 16;
  const auto images = render_turntable(r, mesh, options, 4);
  ASSERT_EQ(images.size(), 4u);
  EXPECT_EQ(r.counters().full_uploads, 1u);
  ASSERT_EQ(r.frames().size(), 4u);
  // Each frame's view differs: the azimuth steps by 90 degrees.
  EXPECT_FALSE(r.frames()[0].view.isApprox(r.frames()[1].view));
  options.width = 0;
  EXPECT_THROW(render_snapshot(r, mesh, options), InvalidInput);
  options.width = 10;
  EXPECT_THROW(render_turntable(r, mesh, options, 0), InvalidInput);
}

TEST(Snapshot, RefusesNonFiniteViewParameters) {
  const Mesh mesh = test::tetrahedron();
  NullRenderer r;
  for (const float bad : {std::nanf(""), INFINITY}) {
    SnapshotOptions options;
    options.width = options.height = 8;
    options.azimuth_deg = bad;
    EXPECT_THROW(render_snapshot(r, mesh, options), InvalidInput);
    options.azimuth_deg = 0;
    options.elevation_deg = bad;
    EXPECT_THROW(render_turntable(r, mesh, options, 2), InvalidInput);
    options.elevation_deg = 0;
    options.display_scale = bad;
    EXPECT_THROW(render_snapshot(r, mesh, options), InvalidInput);
  }
  EXPECT_EQ(r.counters().frames, 0u);
}

}  // namespace
}  // namespace scanpaint::render

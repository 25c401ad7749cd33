// The paint engine's soak (fuzz/paint_soak.h) on seeded sessions: thousands of samples mixing every brush,
// fill, occlusion mode, glue, filter, texture with refine, displacement pull and push with heavy splitting,
// undo and redo, brush changes mid-stroke, strokes that leave the mesh, crash-and-recover and save, with the
// invariants checked after every step. Each seed is a test of its own, so ctest runs them in parallel.

#include <gtest/gtest.h>

#include "fuzz/paint_soak.h"
#include "support/temp_dir.h"

namespace scanpaint::soak {
namespace {

class PaintSoakSeed : public ::testing::TestWithParam<std::uint64_t> {};

TEST_P(PaintSoakSeed, EveryInvariantHoldsAfterEveryStep) {
  scanpaint::test::TempDir dir;
  SoakInput input(GetParam());
  SoakOptions options;
  options.dir = dir.path();
  options.max_steps = 1200;
  options.vertex_cap = 2500;
  options.queries = 12;
  SoakReport report;
  try {
    PaintSoak soak(input, options);
    report = soak.run();
  } catch (const SoakFailure& e) {
    FAIL() << e.what();
  }
  // The session really mixed what it is meant to (so the invariants were checked on all of it).
  EXPECT_EQ(report.steps, options.max_steps);
  EXPECT_GT(report.samples, 500u);
  EXPECT_GT(report.strokes, 30u);
  EXPECT_GT(report.brush_changes, 40u);
  EXPECT_GT(report.undos, 40u);
  EXPECT_GT(report.redos, 30u);
  EXPECT_GT(report.reopens, 20u);
  EXPECT_GT(report.displacing_samples, 20u);
  EXPECT_GT(report.refining_samples, 20u);
  EXPECT_GT(report.visible_samples, 50u);
  EXPECT_GT(report.off_mesh_samples, 5u);
  RecordProperty("samples", static_cast<int>(report.samples));
  RecordProperty("max_vertices", static_cast<int>(report.max_vertices));
}

INSTANTIATE_TEST_SUITE_P(Seeds, PaintSoakSeed, ::testing::Values(1u, 2u, 3u, 4u));

// The same sessions on textured meshes (two UV charts meeting at a seam, two textures): splitting under
// displacement and refine carries the texture coordinates through undo, redo, the journal and recovery, bit
// for bit.
class PaintSoakTexturedSeed : public ::testing::TestWithParam<std::uint64_t> {};

TEST_P(PaintSoakTexturedSeed, EveryInvariantHoldsAfterEveryStep) {
  scanpaint::test::TempDir dir;
  SoakInput input(GetParam());
  SoakOptions options;
  options.dir = dir.path();
  options.max_steps = 700;  // shorter than the seeds above, for the suite's time
  options.vertex_cap = 2500;
  options.queries = 12;
  options.texturing = SoakOptions::Texturing::always;
  SoakReport report;
  std::size_t vertices_at_start = 0, uvs_at_start = 0;
  try {
    PaintSoak soak(input, options);
    vertices_at_start = soak.mesh().vertex_count();
    uvs_at_start = soak.mesh().uvs.size();
    report = soak.run();
  } catch (const SoakFailure& e) {
    FAIL() << e.what();
  }
  EXPECT_EQ(report.steps, options.max_steps);
  EXPECT_GT(report.undos, 30u);
  EXPECT_GT(report.reopens, 15u);
  EXPECT_GT(report.displacing_samples, 20u);
  EXPECT_GT(report.refining_samples, 20u);
  // Edges were split, with new texture coordinates (checked through everything above).
  EXPECT_GT(uvs_at_start, 0u);
  EXPECT_GT(report.max_vertices, vertices_at_start);
  EXPECT_GT(report.max_uvs, uvs_at_start);
  RecordProperty("max_uvs", static_cast<int>(report.max_uvs));
  RecordProperty("max_vertices", static_cast<int>(report.max_vertices));
}

INSTANTIATE_TEST_SUITE_P(Seeds, PaintSoakTexturedSeed, ::testing::Values(12u));

}  // namespace
}  // namespace scanpaint::soak

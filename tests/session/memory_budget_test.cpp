#include "session/memory_budget.h"

#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "core/errors.h"
#include "paint/canvas.h"
#include "support/test_meshes.h"

namespace scanpaint::session {
namespace {

TEST(MemoryBudget, ReadsMemAvailableLikeTheKernelReportsIt) {
  // Independent reading of the same line.
  std::ifstream in("/proc/meminfo");
  std::string line;
  std::uint64_t kib = 0;
  while (std::getline(in, line))
    if (line.rfind("MemAvailable:", 0) == 0) kib = std::stoull(line.substr(13));
  ASSERT_GT(kib, 0u);
  const auto bytes = available_memory_bytes();
  ASSERT_TRUE(bytes);
  // Memory moves between the two reads; within 10 % is the same reading.
  EXPECT_NEAR(static_cast<double>(*bytes), static_cast<double>(kib) * 1024.0, 0.1 * static_cast<double>(kib) * 1024.0);
}

TEST(MemoryBudget, EstimateSaturatesInsteadOfOverflowing) {
  EXPECT_EQ(estimate_paint_bytes(10, 20), 10 * kPaintBytesPerVertex + 20 * kPaintBytesPerFace);
  EXPECT_EQ(estimate_paint_bytes(~std::uint64_t{0}, 1), ~std::uint64_t{0});
  EXPECT_THROW(check_mesh_fits(~std::uint64_t{0}, ~std::uint64_t{0}, "x", 1u << 30), ResourceLimit);
}

TEST(MemoryBudget, EstimateCoversWhatPaintingReallyHolds) {
  // The canvas's own accounting on a real mesh, with the mesh itself, stays under the estimate.
  Mesh mesh = scanpaint::test::icosphere(5);
  paint::Brush brush;
  brush.shape.radius = 0.05f;
  brush.occlusion = paint::Occlusion::visible;  // builds the Embree index too
  paint::Canvas canvas(mesh, brush);
  canvas.paint(paint::BrushPose::pointing({0, 0, 1.02f}, {0, 0, -1}));
  const std::uint64_t held = canvas.memory_bytes() + mesh.memory_bytes();
  EXPECT_LT(held, estimate_paint_bytes(mesh.vertex_count(), mesh.face_count()));
}

TEST(MemoryBudget, FormatsSizesForMessages) {
  EXPECT_EQ(format_bytes(512 * 1024), "512 KiB");
  EXPECT_EQ(format_bytes(std::uint64_t{320} << 20), "320 MiB");
  EXPECT_EQ(format_bytes(std::uint64_t{3} << 29), "1.5 GiB");
}

}  // namespace
}  // namespace scanpaint::session

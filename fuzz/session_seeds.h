#pragma once
// Seeds for the journal and project targets, written by the session module itself: a journal of real
// strokes painted by a Canvas on the fuzz mesh (deltas, an arrays record, group ends, an undo), a journal
// with a topology change, a displacement stroke that splits edges (resize records) with its undo and redo, and
// project files with and without registration and brushes.

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <string>
#include <string_view>

#include "fuzz/session_mesh.h"
#include "paint/canvas.h"
#include "session/journal.h"
#include "session/project.h"

namespace scanpaint::fuzz {

using SeedWriter = std::function<void(const std::string& target, const std::string& name, std::string_view bytes)>;

inline std::string slurp(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline void session_seeds(const SeedWriter& put) {
  using namespace scanpaint::session;
  const auto dir = std::filesystem::temp_directory_path() / ("scanpaint-seeds-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  JournalOptions no_sync;
  no_sync.sync = false;

  {
    Mesh mesh = journal_fuzz_mesh();
    mesh.materials.clear();  // so that a brush painting coefficients makes the journal add the array
    const JournalBase base = JournalBase::of(1, mesh);
    paint::Brush brush;
    brush.shape.radius = 0.12f;
    {
      JournalWriter journal(dir / "strokes.journal", base, no_sync);
      paint::Canvas canvas(mesh, brush);
      journal.sync_arrays(mesh);
      for (int i = 0; i < 4; ++i) {
        journal.append(mesh, canvas.paint(paint::BrushPose::pointing({0.1f + 0.1f * i, 0.3f, 0.02f}, {0, 0, -1})));
      }
      canvas.end_stroke();
      journal.end_group(GroupKind::stroke);
      brush.channels.specular = true;
      brush.source = std::make_shared<paint::SolidColor>(Rgba8{20, 200, 90, 255});
      canvas.set_brush(brush);
      journal.sync_arrays(mesh);
      Project settings;
      settings.brushes = {brush};
      journal.append_settings(encode_settings(settings));
      journal.append(mesh, canvas.paint(paint::BrushPose::pointing({0.3f, 0.3f, 0.02f}, {0, 0, -1})));
      canvas.end_stroke();
      journal.end_group(GroupKind::stroke);
      journal.append(mesh, canvas.undo());
      journal.end_group(GroupKind::undo);
    }
    const std::string bytes = slurp(dir / "strokes.journal");
    put("journal", "strokes.journal", bytes);
    put("journal", "strokes-torn.journal", std::string_view(bytes).substr(0, bytes.size() - 7));
  }
  {
    Mesh mesh = journal_fuzz_mesh();
    {
      JournalWriter journal(dir / "topology.journal", JournalBase::of(2, mesh), no_sync);
      mesh.positions.push_back({0.7f, 0.7f, 0.1f});
      mesh.normals.push_back({0, 0, 1});
      mesh.colors.push_back({1, 2, 3, 4});
      mesh.materials.push_back({5, 6});
      mesh.triangles.push_back({{48, 47, 49}});
      paint::ChangeSet topology;
      topology.topology = true;
      journal.append(mesh, topology);
      journal.end_group(GroupKind::edit);
    }
    put("journal", "topology.journal", slurp(dir / "topology.journal"));
  }
  {
    // A displacement stroke that splits edges (resize records), its undo and its redo.
    Mesh mesh = journal_fuzz_mesh();
    paint::Brush brush;
    brush.shape.radius = 0.15f;
    brush.displace = paint::Displacement{0.05f, 1, 0.12f};
    {
      JournalWriter journal(dir / "displace.journal", JournalBase::of(3, mesh), no_sync);
      paint::Canvas canvas(mesh, brush);
      for (int i = 0; i < 3; ++i)
        journal.append(mesh, canvas.paint(paint::BrushPose::pointing({0.25f + 0.05f * i, 0.3f, 0.1f}, {0, 0, -1})));
      canvas.end_stroke();
      journal.end_group(GroupKind::stroke);
      journal.append(mesh, canvas.undo());
      journal.end_group(GroupKind::undo);
      journal.append(mesh, canvas.redo());
      journal.end_group(GroupKind::redo);
    }
    put("journal", "displace.journal", slurp(dir / "displace.journal"));
  }

  Project project;
  project.id = 0x0123456789abcdefull;
  project.mesh_source = "/data/scans/grid.ply";
  project.mesh_source_bytes = 1234;
  project.mesh_source_hash = 42;
  project.mesh = journal_fuzz_mesh();
  put("project", "bare.scanpaint", encode_project(project));
  registration::RegistrationRecord reg;
  reg.mesh_from_tracker.scale = 0.0254;
  reg.rms = 0.01;
  reg.inlier_fraction = 1;
  reg.iterations = 3;
  reg.converged = true;
  reg.method = "pairs+icp";
  project.registration = reg;
  paint::Brush cone;
  cone.shape.kind = paint::BrushShapeKind::cone;
  cone.shape.angle_deg = 20;
  cone.shape.height = 0.05f;
  project.brushes = {paint::Brush{}, cone};
  project.active_brush = 1;
  project.tracker.source = "fastrak";
  project.tracker.device = "/dev/ttyUSB0";
  project.tracker.tip_offset = Eigen::Vector3d(5.5, 0, 0.25);
  project.mesh.positions.resize(10);
  project.mesh.normals.resize(10);
  project.mesh.colors.resize(10);
  project.mesh.materials.clear();
  project.mesh.triangles.resize(4);
  put("project", "full.scanpaint", encode_project(project));
  std::filesystem::remove_all(dir);
}

}  // namespace scanpaint::fuzz

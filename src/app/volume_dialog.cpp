#include "app/volume_dialog.h"

#include <imgui.h>

#include <cfloat>
#include <cmath>
#include <exception>

#include "io/mesh_io.h"
#include "volume/mesh_from_volume.h"
#include "volume/volume_io.h"

namespace scanpaint::app {

void VolumeDialog::begin(const std::filesystem::path& path, const Progress* progress) {
  volume::DicomOptions dicom;
  dicom.progress = progress;
  volume::ScalarVolume v = volume::read_volume(path, dicom);
  range_ = volume::value_range(v);
  constexpr int kBins = 128;
  const std::vector<std::uint64_t> counts = volume::histogram(v, kBins, range_);
  log_histogram_.clear();
  for (std::uint64_t c : counts) log_histogram_.push_back(static_cast<float>(std::log10(1.0 + static_cast<double>(c))));
  iso_ = volume::suggested_iso(v);
  path_ = path;
  volume_ = std::move(v);
  popup_pending_ = true;
}

std::optional<std::filesystem::path> VolumeDialog::draw(MessageLog& messages) {
  if (!volume_) return std::nullopt;
  if (popup_pending_) {
    ImGui::OpenPopup("Volume to mesh");
    popup_pending_ = false;
  }
  bool keep_open = true;
  ImGui::SetNextWindowSize(ImVec2(560, 0), ImGuiCond_Appearing);
  if (!ImGui::BeginPopupModal("Volume to mesh", &keep_open)) {
    if (!keep_open) volume_.reset();
    return std::nullopt;
  }
  const volume::ScalarVolume& v = *volume_;
  const Eigen::Vector3d spacing = v.spacing();
  ImGui::TextWrapped("%s", path_.string().c_str());
  ImGui::Text("%d x %d x %d voxels of %.3g x %.3g x %.3g mm, values %.6g to %.6g", v.nx, v.ny, v.nz, spacing.x(),
              spacing.y(), spacing.z(), range_.min, range_.max);
  ImGui::PlotHistogram("##histogram", log_histogram_.data(), static_cast<int>(log_histogram_.size()), 0,
                       "voxels per value (log scale)", 0.0f, FLT_MAX, ImVec2(-1, 120));
  // The iso value's place under the histogram.
  const float span = range_.max > range_.min ? range_.max - range_.min : 1.0f;
  ImGui::SliderFloat("iso value", &iso_, range_.min, range_.max, "%.6g");
  ImGui::ProgressBar((iso_ - range_.min) / span, ImVec2(-1, 4), "");
  ImGui::Checkbox("inside is below the iso value (cavities, air)", &inside_below_);
  ImGui::SliderInt("smoothing iterations", &smooth_iterations_, 0, 50);
  ImGui::TextDisabled("writes %s", volume::mesh_path_for_volume(path_, iso_).filename().string().c_str());
  std::optional<std::filesystem::path> result;
  const bool accept = ImGui::Button("Make mesh and open");
  ImGui::SameLine();
  const bool cancel = ImGui::Button("Cancel");
  if (accept) {
    try {
      volume::MeshFromVolumeOptions options;
      options.iso = iso_;
      options.smooth_iterations = smooth_iterations_;
      options.inside_above = !inside_below_;
      const Mesh mesh = volume::mesh_from_volume(v, options);
      const std::filesystem::path out = volume::mesh_path_for_volume(path_, iso_);
      io::write_mesh(mesh, out);
      messages.info("wrote " + out.string() + ": " + std::to_string(mesh.vertex_count()) + " vertices, " +
                    std::to_string(mesh.face_count()) + " triangles, from " + path_.filename().string());
      result = out;
    } catch (const std::exception& e) {
      messages.error(e.what());
    }
  }
  if (accept || cancel || !keep_open) {
    volume_.reset();
    ImGui::CloseCurrentPopup();
  }
  ImGui::EndPopup();
  return result;
}

}  // namespace scanpaint::app

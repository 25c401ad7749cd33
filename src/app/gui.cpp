#include "app/gui.h"

#include <imgui.h>
#include <imgui_stdlib.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/errors.h"
#include "io/byte_sink.h"
#include "paint/brush_file.h"
#include "volume/mesh_from_volume.h"

namespace scanpaint::app {

namespace {

const ImVec4 kErrorColor{1.0f, 0.35f, 0.3f, 1.0f};
const ImVec4 kWarningColor{1.0f, 0.8f, 0.3f, 1.0f};

std::string human_bytes(double bytes) {
  char text[32];
  if (bytes < 1024) {
    std::snprintf(text, sizeof text, "%.0f B", bytes);
  } else if (bytes < 1024 * 1024) {
    std::snprintf(text, sizeof text, "%.1f KiB", bytes / 1024);
  } else {
    std::snprintf(text, sizeof text, "%.2f MiB", bytes / (1024 * 1024));
  }
  return text;
}

// A size slider on a logarithmic scale between a thousandth and half of the mesh diagonal.
bool size_slider(const char* label, float* value, float diagonal) {
  const float lo = diagonal * 1e-3f, hi = diagonal * 0.5f;
  return ImGui::SliderFloat(label, value, lo, hi, "%.4g", ImGuiSliderFlags_Logarithmic);
}

}  // namespace

namespace {

Rgba8 to_rgba8(const float rgba[4]) {
  auto byte = [](float x) { return static_cast<std::uint8_t>(std::lround(std::clamp(x, 0.0f, 1.0f) * 255)); };
  return Rgba8{byte(rgba[0]), byte(rgba[1]), byte(rgba[2]), byte(rgba[3])};
}

bool color_edit(const char* label, Rgba8& color) {
  float rgba[4] = {color.r / 255.0f, color.g / 255.0f, color.b / 255.0f, color.a / 255.0f};
  if (!ImGui::ColorEdit4(label, rgba)) return false;
  color = to_rgba8(rgba);
  return true;
}

bool vec3_input(const char* label, Vec3f& v) { return ImGui::InputFloat3(label, v.data(), "%.4g"); }

bool wrap_combo(const char* label, paint::TextureWrap& wrap) {
  int w = static_cast<int>(wrap);
  if (!ImGui::Combo(label, &w, "clamp (nothing outside)\0tile\0")) return false;
  wrap = static_cast<paint::TextureWrap>(w);
  return true;
}

}  // namespace

bool Gui::draw_source_controls(Painter& painter, BrushSettings& s, float diagonal) {
  bool changed = false;
  int source = static_cast<int>(s.source);
  if (ImGui::Combo("colour source", &source, "solid colour\0solid texture\0volume texture file\0image texture\0")) {
    s.source = static_cast<SourceKind>(source);
    changed = true;
  }
  ImGui::PushID("source");
  switch (s.source) {
    case SourceKind::solid_color:
      changed |= color_edit("colour", s.color);
      break;
    case SourceKind::solid_texture: {
      paint::SolidTextureOptions& t = s.solid;
      int pattern = static_cast<int>(t.pattern);
      if (ImGui::Combo("pattern", &pattern, "checkerboard\0value noise\0perlin noise\0marble\0")) {
        t.pattern = static_cast<paint::SolidPattern>(pattern);
        changed = true;
      }
      changed |= size_slider("scale", &t.scale, diagonal);
      changed |= vec3_input("offset", t.offset);
      changed |= color_edit("colour 0", t.colors[0]);
      changed |= color_edit("colour 1", t.colors[1]);
      int seed = static_cast<int>(t.seed & 0x7fffffff);
      if (t.pattern != paint::SolidPattern::checker && ImGui::InputInt("seed", &seed)) {
        t.seed = static_cast<std::uint32_t>(std::max(seed, 0));
        changed = true;
      }
      break;
    }
    case SourceKind::volume_texture: {
      ImGui::TextWrapped("volume: %s", s.volume ? s.volume_options.path.filename().string().c_str() : "(none loaded)");
      if (s.volume) ImGui::Text("%d x %d x %d voxels", s.volume->nx, s.volume->ny, s.volume->nz);
      if (ImGui::Button("load volume file...")) open_dialog(DialogPurpose::volume_load, painter.document().path().parent_path());
      changed |= size_slider("voxel size", &s.volume_options.scale, diagonal * 0.1f);
      changed |= vec3_input("voxel (0,0,0) at", s.volume_options.offset);
      changed |= wrap_combo("outside", s.volume_options.wrap);
      break;
    }
    case SourceKind::image_texture: {
      paint::TexturePlane& plane = s.image_options.plane;
      ImGui::TextWrapped("image: %s", s.image ? s.image_options.path.filename().string().c_str() : "(none loaded)");
      if (s.image) ImGui::Text("%d x %d pixels", s.image->width, s.image->height);
      if (ImGui::Button("load image (PNG, JPEG)..."))
        open_dialog(DialogPurpose::image_load, painter.document().path().parent_path());
      changed |= vec3_input("plane centre", plane.origin);
      const Eigen::Matrix3f r = plane.rotation.normalized().toRotationMatrix();
      Vec3f normal = r.col(2), up = r.col(1);
      // Both inputs are drawn every frame, so neither call may be skipped by short-circuiting.
      const bool normal_changed = vec3_input("plane normal", normal);
      const bool up_changed = vec3_input("image up", up);
      const bool turned = normal_changed || up_changed;
      if (turned) {
        try {
          plane.rotation = plane_rotation(normal, up);
          changed = true;
        } catch (const InvalidInput& e) {
          painter.messages().error(e.what());
        }
      }
      changed |= size_slider("width", &plane.width, diagonal);
      changed |= size_slider("height", &plane.height, diagonal);
      changed |= wrap_combo("outside", s.image_options.wrap);
      bool tool = painter.tools().tool() == Tool::plane;
      if (ImGui::Checkbox("plane tool", &tool)) painter.tools().set_tool(tool ? Tool::plane : Tool::paint);
      ImGui::TextDisabled("drag: move, Shift: turn, Ctrl or wheel: scale;\nP or Alt+click: place it under the cursor");
      if (ImGui::Button("place at the view centre"))
        painter.tools().place_plane_at(0.5f * static_cast<float>(painter.view().width),
                               0.5f * static_cast<float>(painter.view().height));
      break;
    }
  }
  ImGui::PopID();
  return changed;
}

void Gui::open_dialog(DialogPurpose purpose, const std::filesystem::path& start, const std::string& name) {
  std::error_code ec;
  std::filesystem::path dir = start.empty() ? std::filesystem::current_path(ec) : start;
  if (!std::filesystem::is_directory(dir, ec)) dir = dir.parent_path();
  if (dir.empty() || !std::filesystem::is_directory(dir, ec)) dir = std::filesystem::current_path(ec);
  dialog_dir_ = std::filesystem::absolute(dir, ec);
  dialog_name_ = name;
  dialog_purpose_ = purpose;
  dialog_open_ = true;
  dialog_popup_pending_ = true;
}

void Gui::open_mesh_dialog(const Painter& painter) {
  open_dialog(DialogPurpose::open_mesh, painter.document().path().parent_path());
}

void Gui::draw(Painter& painter, TrackerSession& tracker) {
  sync_tracker_settings(painter);
  draw_menu(painter);
  draw_brush_panel(painter);
  draw_tracker_panel(painter, tracker);
  draw_registration_panel(painter, tracker);
  draw_stats(painter, tracker);
  draw_messages(painter);
  draw_file_dialog(painter);
  if (auto mesh = volume_dialog_.draw(painter.messages())) painter.commands().push(OpenFileCommand{*mesh});
  draw_recovery(painter);
}

void Gui::sync_tracker_settings(const Painter& painter) {
  // A newly opened project brings its tracker settings to the panel (only its stations when it has no
  // source yet: the panel keeps the device it shows).
  if (painter.document().generation() == tracker_settings_generation_) return;
  tracker_settings_generation_ = painter.document().generation();
  const session::TrackerSettings* project = painter.document().project_tracker();
  if (!project) return;
  if (project->source != "none") {
    tracker_settings = from_project_settings(*project);
  } else {
    tracker_settings.stylus_station = project->stylus_station;
    tracker_settings.reference_station = project->reference_station;
  }
}

void Gui::choose_tracker_stations(Painter& painter, int stylus, std::optional<int> reference) {
  // The painter keeps the choice in the project too.
  if (!painter.stylus().set_tracker_stations(stylus, reference)) return;  // it said why
  tracker_settings.stylus_station = stylus;
  tracker_settings.reference_station = reference;
  painter.messages().info("tracker: stylus on station " + std::to_string(stylus) +
                          (reference ? ", the object's sensor on station " + std::to_string(*reference)
                                     : std::string(", no sensor on the object")));
}

void Gui::draw_station_choice(Painter& painter, const TrackerSession& tracker) {
  // The painter's stations are the truth (a project sets them on opening); the panel shows them.
  const int stylus = painter.stylus().live_path().config().stylus_station;
  const std::optional<int> reference = painter.stylus().live_path().config().reference_station;
  constexpr int kStations = 4;  // a Fastrak's; other sources map their sensors onto the same two roles
  ImGui::Text("stylus station   ");
  for (int i = 1; i <= kStations; ++i) {
    ImGui::SameLine();
    ImGui::BeginDisabled(reference == i);
    const std::string label = std::to_string(i) + "###stylus_" + std::to_string(i);
    // Disabled items can still be activated (keyboard navigation): the check is repeated here.
    if (ImGui::RadioButton(label.c_str(), stylus == i) && stylus != i && reference != i)
      choose_tracker_stations(painter, i, reference);
    ImGui::EndDisabled();
  }
  ImGui::Text("object's sensor  ");
  ImGui::SameLine();
  if (ImGui::RadioButton("none###reference_none", !reference) && reference)
    choose_tracker_stations(painter, stylus, std::nullopt);
  for (int i = 1; i <= kStations; ++i) {
    ImGui::SameLine();
    ImGui::BeginDisabled(stylus == i);
    const std::string label = std::to_string(i) + "###reference_" + std::to_string(i);
    if (ImGui::RadioButton(label.c_str(), reference == i) && reference != i && stylus != i)
      choose_tracker_stations(painter, stylus, i);
    ImGui::EndDisabled();
  }
  if (reference) {
    ImGui::TextDisabled("the object may be moved after registering");
    if (painter.stylus().live_path().paused()) ImGui::TextColored(kWarningColor, "%s", painter.stylus().live_path().pause_message().c_str());
  }
  if (tracker.running()) ImGui::TextDisabled("a running source reads new stations once restarted");
}

void Gui::draw_recovery(Painter& painter) {
  const auto& offer = painter.document().recovery_offer();
  if (!offer || painter.commands().pending<RecoverCommand>()) return;
  if (!ImGui::IsPopupOpen("Recover unsaved painting?")) ImGui::OpenPopup("Recover unsaved painting?");
  if (!ImGui::BeginPopupModal("Recover unsaved painting?", nullptr, ImGuiWindowFlags_AlwaysAutoResize)) return;
  ImGui::Text("%s", offer->project.string().c_str());
  ImGui::PushTextWrapPos(520);
  ImGui::TextWrapped("The last session on this project ended without saving: %s.", offer->summary.c_str());
  ImGui::TextWrapped(
      "Replay applies them, giving exactly the paint that was on screen. Set aside keeps the saved "
      "project and moves the journal beside it (it is not deleted).");
  ImGui::PopTextWrapPos();
  const std::string replay = "Replay " + std::to_string(offer->journal.change_records) + " changes";
  if (ImGui::IsWindowAppearing()) ImGui::SetKeyboardFocusHere();
  if (ImGui::Button(replay.c_str())) painter.commands().push(RecoverCommand{session::Recovery::replay});
  ImGui::SetItemDefaultFocus();
  ImGui::SameLine();
  if (ImGui::Button("Set aside")) painter.commands().push(RecoverCommand{session::Recovery::discard});
  if (painter.commands().pending<RecoverCommand>()) ImGui::CloseCurrentPopup();
  ImGui::EndPopup();
}

void Gui::draw_menu(Painter& painter) {
  if (!ImGui::BeginMainMenuBar()) return;
  if (ImGui::BeginMenu("File")) {
    if (ImGui::MenuItem("Open mesh or project...", "Ctrl+O")) open_mesh_dialog(painter);
    if (ImGui::MenuItem("Save project", "Ctrl+S", false, painter.document().has_mesh())) painter.document().save();
    if (ImGui::MenuItem("Export mesh (PLY, GLB)...", nullptr, false, painter.document().has_mesh()))
      open_dialog(DialogPurpose::export_mesh, painter.document().path().parent_path(),
                  painter.document().default_export_path().filename().string());
    if (ImGui::MenuItem("Export for printing (3MF, VRML colour; STL)...", nullptr, false, painter.document().has_mesh()))
      open_dialog(DialogPurpose::export_mesh, painter.document().path().parent_path(),
                  painter.document().default_export_path().replace_extension(".3mf").filename().string());
    if (ImGui::MenuItem("Export curves (CURVES.json)...", nullptr, false, painter.document().curve_network() != nullptr))
      open_dialog(DialogPurpose::export_mesh, painter.document().path().parent_path(),
                  painter.document().path().stem().string() + "-curves.json");
    ImGui::Separator();
    if (ImGui::MenuItem("Quit")) painter.commands().push(QuitCommand{});
    ImGui::EndMenu();
  }
  if (ImGui::BeginMenu("Edit")) {
    if (ImGui::MenuItem("Undo", "Ctrl+Z", false, painter.document().can_undo())) painter.document().undo();
    if (ImGui::MenuItem("Redo", "Ctrl+Shift+Z", false, painter.document().can_redo())) painter.document().redo();
    if (ImGui::MenuItem("Undo curve", "Ctrl+Z (curve tool)", false, painter.document().can_curve_undo()))
      painter.document().curve_undo();
    if (ImGui::MenuItem("Redo curve", "Ctrl+Shift+Z (curve tool)", false, painter.document().can_curve_redo()))
      painter.document().curve_redo();
    bool curve_tool = painter.tools().tool() == Tool::curve;
    if (ImGui::MenuItem("Curve tool (trace patch boundaries)", nullptr, &curve_tool))
      painter.tools().set_tool(curve_tool ? Tool::curve : Tool::paint);
    ImGui::EndMenu();
  }
  if (ImGui::BeginMenu("View")) {
    ImGui::MenuItem("Wireframe", "W", &painter.view().wireframe);
    ImGui::MenuItem("Sensor samples", nullptr, &painter.view().show_samples);
    ImGui::MenuItem("Brush volume", nullptr, &painter.view().show_brush);
    ImGui::MenuItem("Curves", nullptr, &painter.view().show_curves);
    ImGui::MenuItem("Patches (tinted by label)", nullptr, &painter.view().show_patches);
    if (ImGui::MenuItem("Frame the mesh", "F")) painter.tools().frame_mesh();
    if (ImGui::BeginMenu("Up axis")) {
      for (const render::UpAxis axis : render::kAllUpAxes) {
        std::string label(render::up_axis_name(axis));
        if (label.front() != '-') label.insert(0, "+");
        label[1] = static_cast<char>(label[1] - 'a' + 'A');
        if (axis == render::UpAxis::pos_y) label += " (glTF)";
        if (axis == render::UpAxis::pos_z) label += " (many scanners, CAD)";
        if (ImGui::MenuItem(label.c_str(), nullptr, painter.up_axis() == axis)) painter.set_up_axis(axis);
      }
      ImGui::EndMenu();
    }
    ImGui::EndMenu();
  }
  ImGui::TextDisabled("%s%s", painter.document().has_mesh() ? painter.document().path().filename().string().c_str() : "no mesh",
                      painter.document().modified() ? " (unsaved changes, journaled)" : "");
  ImGui::EndMainMenuBar();
}

// The pressure response of a stylus with tip force (the MX Ink, an analog trigger, a DTrack controller): the
// size and alpha at a light touch and at full force, the curve between them, and the curves drawn.
bool Gui::draw_pressure_controls(BrushSettings& s) {
  paint::Brush& b = s.brush;
  bool changed = false;
  bool on = b.pressure.has_value();
  if (ImGui::Checkbox("pressure (tip force shapes size and alpha)", &on)) {
    set_pressure(s, on);
    changed = true;
  }
  if (!b.pressure) return changed;
  paint::Pressure& p = *b.pressure;
  bool size = p.radius.has_value();
  if (ImGui::Checkbox("size follows force", &size)) {
    p.radius = size ? std::optional(s.pressure.radius.value_or(paint::PressureRange{1.0f / 3.0f, 1.0f})) : std::nullopt;
    changed = true;
  }
  if (p.radius)
    changed |= ImGui::DragFloatRange2("size factor", &p.radius->min, &p.radius->max, 0.01f, 1.0f / 64.0f, 16.0f,
                                      "light %.2f", "full %.2f", ImGuiSliderFlags_AlwaysClamp);
  bool alpha = p.alpha.has_value();
  if (ImGui::Checkbox("alpha follows force", &alpha)) {
    p.alpha = alpha ? std::optional(s.pressure.alpha.value_or(paint::PressureRange{0.2f, 1.0f})) : std::nullopt;
    changed = true;
  }
  if (p.alpha)
    changed |= ImGui::DragFloatRange2("alpha range", &p.alpha->min, &p.alpha->max, 0.005f, 0.0f, 1.0f, "light %.2f",
                                      "full %.2f", ImGuiSliderFlags_AlwaysClamp);
  // BRUSH.json's named curves are gammas: linear 1, soft 0.5 (light touches count more), firm 2.
  int curve = p.gamma == 1.0f ? 0 : p.gamma == 0.5f ? 1 : p.gamma == 2.0f ? 2 : 3;
  if (ImGui::Combo("curve", &curve, "linear\0soft\0firm\0custom\0")) {
    constexpr float kGammas[] = {1.0f, 0.5f, 2.0f};
    if (curve < 3) p.gamma = kGammas[curve];
    changed = true;
  }
  changed |= ImGui::SliderFloat("gamma", &p.gamma, 0.1f, 10.0f, "%.2f", ImGuiSliderFlags_Logarithmic | ImGuiSliderFlags_AlwaysClamp);
  constexpr int kPoints = 48;
  const PressureCurve c = pressure_curve(b, kPoints);
  float top = 1.0f;
  for (float f : c.radius_factor) top = std::max(top, f);
  ImGui::PlotLines("size x", c.radius_factor.data(), kPoints, 0, "force 0 .. 1", 0.0f, top, ImVec2(0, 42));
  ImGui::PlotLines("alpha", c.alpha.data(), kPoints, 0, "force 0 .. 1", 0.0f, 1.0f, ImVec2(0, 42));
  s.pressure = p;
  return changed;
}

bool Gui::open_if_volume(Painter& painter, const std::filesystem::path& path) {
  const bool slice = path.extension() == ".dcm";  // a DICOM slice stands for its series' folder
  if (!slice && !volume::looks_like_volume(path)) return false;
  try {
    volume_dialog_.begin(slice ? path.parent_path() : path);
  } catch (const std::exception& e) {
    painter.messages().error(std::string("open: ") + e.what());
  }
  return true;
}

void Gui::draw_brush_panel(Painter& painter) {
  ImGui::SetNextWindowPos(ImVec2(10, 30), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSize(ImVec2(340, 470), ImGuiCond_FirstUseEver);
  if (!ImGui::Begin("Brush")) {
    ImGui::End();
    return;
  }
  if (!painter.document().has_mesh()) {
    ImGui::TextDisabled("Open a mesh to paint (File > Open, or drop a file here).");
    ImGui::End();
    return;
  }
  const float diagonal = bounds(painter.document().mesh()).diagonal();
  BrushSettings s = painter.brushes().brush_settings();
  paint::Brush& b = s.brush;
  bool changed = false;

  int shape = static_cast<int>(b.shape.kind);
  changed |= ImGui::Combo("shape", &shape, "sphere\0cylinder\0cone\0");
  b.shape.kind = static_cast<paint::BrushShapeKind>(shape);
  switch (b.shape.kind) {
    case paint::BrushShapeKind::sphere:
      changed |= size_slider("radius", &b.shape.radius, diagonal);
      break;
    case paint::BrushShapeKind::cylinder:
      changed |= size_slider("radius", &b.shape.radius, diagonal);
      changed |= size_slider("length", &b.shape.length, diagonal);
      break;
    case paint::BrushShapeKind::cone:
      changed |= ImGui::SliderFloat("half-angle", &b.shape.angle_deg, 1.0f, 80.0f, "%.0f deg");
      changed |= size_slider("height", &b.shape.height, diagonal);
      break;
  }
  ImGui::TextDisabled("[ and ] change the size");

  changed |= draw_source_controls(painter, s, diagonal);
  bool dropper = painter.tools().tool() == Tool::eyedropper;
  if (ImGui::Checkbox("eyedropper (or Alt + click)", &dropper))
    painter.tools().set_tool(dropper ? Tool::eyedropper : Tool::paint);

  int filter = static_cast<int>(b.filter.kind);
  changed |= ImGui::Combo("filter", &filter, "over\0blend\0distance\0");
  b.filter.kind = static_cast<paint::FilterKind>(filter);
  if (b.filter.kind != paint::FilterKind::over) changed |= ImGui::SliderFloat("alpha", &b.filter.alpha, 0.0f, 1.0f);
  if (b.filter.kind == paint::FilterKind::distance) {
    int falloff = static_cast<int>(b.filter.falloff);
    changed |= ImGui::Combo("falloff", &falloff, "linear\0smooth\0proportional\0");
    b.filter.falloff = static_cast<paint::Falloff>(falloff);
  }
  int fill = static_cast<int>(b.fill);
  changed |= ImGui::Combo("fill", &fill, "flood (paper)\0volume\0");
  b.fill = static_cast<paint::Fill>(fill);
  int occlusion = static_cast<int>(b.occlusion);
  changed |= ImGui::Combo("occlusion", &occlusion, "facing (paper)\0visible\0none\0");
  b.occlusion = static_cast<paint::Occlusion>(occlusion);
  changed |= ImGui::Checkbox("glue to surface", &b.glue);
  ImGui::Text("paints:");
  ImGui::SameLine();
  changed |= ImGui::Checkbox("colour", &b.channels.color);
  ImGui::SameLine();
  changed |= ImGui::Checkbox("specular", &b.channels.specular);
  ImGui::SameLine();
  changed |= ImGui::Checkbox("shininess", &b.channels.shininess);
  changed |= ImGui::Checkbox("refine under the brush (texture detail)", &b.refine);

  bool displace = b.displace.has_value();
  if (ImGui::Checkbox("displace (moves the surface, paints nothing)", &displace)) {
    set_displacement(s, displace);
    changed = true;
  }
  if (b.displace) {
    paint::Displacement& d = *b.displace;
    const float lo = diagonal * 1e-5f, hi = diagonal * 0.05f;
    changed |= ImGui::SliderFloat("amount per sample", &d.amount, lo, hi, "%.3g", ImGuiSliderFlags_Logarithmic);
    int pull = d.sign > 0 ? 0 : 1;
    if (ImGui::Combo("direction", &pull, "pull (towards the stylus)\0push\0")) {
      d.sign = pull == 0 ? 1 : -1;
      changed = true;
    }
    changed |= ImGui::SliderFloat("max edge length", &d.max_edge_length, diagonal * 1e-4f, diagonal * 0.1f, "%.3g",
                                  ImGuiSliderFlags_Logarithmic);
    s.displace = d;
  }
  changed |= draw_pressure_controls(s);
  if (changed) painter.brushes().set_brush_settings(s);
  if (!painter.brushes().brush_settings_error().empty())
    ImGui::TextColored(kErrorColor, "%s", painter.brushes().brush_settings_error().c_str());

  ImGui::Separator();
  if (presets_diagonal_ != diagonal) {
    try {
      presets_ = builtin_presets(diagonal);
    } catch (const InvalidInput& e) {
      presets_.clear();
      painter.messages().error(e.what());
    }
    presets_diagonal_ = diagonal;
  }
  ImGui::Text("presets");
  for (std::size_t i = 0; i < presets_.size(); ++i) {
    if (i % 2) ImGui::SameLine();
    if (ImGui::Button(presets_[i].name.c_str(), ImVec2(140, 0))) painter.brushes().set_brush(presets_[i].brush);
  }
  if (ImGui::Button("load BRUSH.json")) open_dialog(DialogPurpose::brush_load, painter.document().path().parent_path());
  ImGui::SameLine();
  if (ImGui::Button("save BRUSH.json"))
    open_dialog(DialogPurpose::brush_save, painter.document().path().parent_path(), "BRUSH.json");

  ImGui::Separator();
  ImGui::SliderFloat("display scale", &painter.view().camera.display_scale, 0.05f, 4.0f, "%.2f",
                     ImGuiSliderFlags_Logarithmic);
  ImGui::Text("mean edge on screen: %.2f px", painter.mean_edge_pixels());
  ImGui::Checkbox("wireframe", &painter.view().wireframe);
  ImGui::End();
}

void Gui::draw_tracker_panel(Painter& painter, TrackerSession& tracker) {
  ImGui::SetNextWindowPos(ImVec2(10, 510), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSize(ImVec2(340, 270), ImGuiCond_FirstUseEver);
  if (!ImGui::Begin("Tracker")) {
    ImGui::End();
    return;
  }
  TrackerSettings& s = tracker_settings;
  int kind = static_cast<int>(s.kind);
  ImGui::Combo("source", &kind,
               "Fastrak (serial)\0virtual Fastrak\0OpenTrack UDP\0POSES.csv replay\0source spec (OpenXR, VRPN, DTrack)\0");
  s.kind = static_cast<TrackerKind>(kind);
  switch (s.kind) {
    case TrackerKind::fastrak:
      ImGui::InputText("serial device", &s.serial_port);
      ImGui::InputInt("baud", &s.baud);
      break;
    case TrackerKind::virtual_fastrak: {
      int script = s.script.kind == tracking::HandScript::Kind::idle ? 0 : 1;
      ImGui::Combo("hand", &script, "idle (hover)\0scan the surface\0");
      s.script.kind = script ? tracking::HandScript::Kind::scan : tracking::HandScript::Kind::idle;
      int count = static_cast<int>(s.script.scan_count);
      if (ImGui::InputInt("scan points", &count)) s.script.scan_count = static_cast<std::size_t>(std::max(count, 10));
      float size = static_cast<float>(s.inches_per_mesh_unit);
      if (ImGui::InputFloat("in/unit (0: auto)", &size)) s.inches_per_mesh_unit = std::max(0.0f, size);
      break;
    }
    case TrackerKind::opentrack:
      ImGui::InputText("address", &s.opentrack_address);
      ImGui::InputInt("port", &s.opentrack_port);
      break;
    case TrackerKind::replay:
      ImGui::InputText("POSES.csv", &s.replay_path);
      ImGui::SameLine();
      if (ImGui::SmallButton("...")) open_dialog(DialogPurpose::replay, painter.document().path().parent_path());
      ImGui::InputDouble("speed", &s.replay_speed);
      ImGui::Checkbox("loop", &s.replay_loop);
      break;
    case TrackerKind::spec:
      ImGui::InputText("spec", &s.source_spec);
      ImGui::TextWrapped("e.g. openxr?stylus=mx-ink&object=waist, vrpn:Tracker0@host?object=1&button=Button0, "
                         "dtrack:5000?object=1 (the README's Pose sources)");
      break;
  }
  draw_station_choice(painter, tracker);
  if (!tracker.running()) {
    if (ImGui::Button("start")) {
      try {
        // The source reads the stations the painter uses.
        s.stylus_station = painter.stylus().live_path().config().stylus_station;
        s.reference_station = painter.stylus().live_path().config().reference_station;
        tracker.start(s, painter.document().has_mesh() ? &painter.document().mesh() : nullptr);
        painter.document().tracker_units = tracker.units();
        if (const session::TrackerSettings* project = painter.document().project_tracker()) {
          session::TrackerSettings kept = to_project_settings(s, *project);
          kept.units = tracker.units();
          painter.document().set_project_tracker(kept);
        }
        painter.messages().info("tracker: " + tracker.status_line());
      } catch (const std::exception& e) {
        painter.messages().error(std::string("tracker: ") + e.what());
      }
    }
  } else if (ImGui::Button("stop")) {
    tracker.stop();
  }
  ImGui::TextWrapped("%s", tracker.status_line().c_str());
  if (!tracker.last_error().empty()) ImGui::TextColored(kErrorColor, "%s", tracker.last_error().c_str());
  ImGui::Text("rate %.0f Hz   age %.1f ms   latency %.1f ms", tracker.rate_hz(), tracker.sample_age_ms(),
              tracker.latency_ms());
  ImGui::Checkbox("paint with the stylus button", &painter.stylus().tracker_painting);
  ImGui::InputText("record to", &record_path_);
  if (!tracker.recording()) {
    if (ImGui::Button("record") && tracker.running()) {
      try {
        tracker.start_recording(record_path_);
      } catch (const std::exception& e) {
        painter.messages().error(std::string("record: ") + e.what());
      }
    }
  } else {
    ImGui::Text("recording: %zu samples", tracker.recorded());
    if (ImGui::Button("stop recording")) {
      try {
        const std::size_t n = tracker.stop_recording();
        painter.messages().info("recorded " + std::to_string(n) + " samples to " + record_path_);
      } catch (const std::exception& e) {
        painter.messages().error(std::string("record: ") + e.what());
      }
    }
  }
  ImGui::End();
}

std::optional<AmbiguityNotice> ambiguity_notice(const RegistrationWizard& wizard) {
  const std::optional<double> confidence = wizard.pending_ambiguous_confidence();
  if (!confidence) return std::nullopt;
  AmbiguityNotice notice;
  notice.headline = "Ambiguous: nothing was applied.";
  notice.message = wizard.pending_ambiguous_message() + ".";
  notice.guidance =
      "Add pairs: in step 2 click a point on the mesh and touch it with the stylus, three or more times, then "
      "Horn and ICP.";
  char label[64];
  std::snprintf(label, sizeof label, "Accept anyway (confidence %.2f)", *confidence);
  notice.accept_label = label;
  return notice;
}

void Gui::draw_registration_panel(Painter& painter, TrackerSession& tracker) {
  // On the right, below the stats.
  const ImGuiViewport* viewport = ImGui::GetMainViewport();
  ImGui::SetNextWindowPos(ImVec2(viewport->WorkPos.x + viewport->WorkSize.x - 10, viewport->WorkPos.y + 150),
                          ImGuiCond_FirstUseEver, ImVec2(1, 0));
  ImGui::SetNextWindowSize(ImVec2(340, 430), ImGuiCond_FirstUseEver);
  if (!ImGui::Begin("Registration")) {
    ImGui::End();
    return;
  }
  RegistrationWizard* wizard = painter.document().wizard();
  if (!wizard) {
    ImGui::TextDisabled("Open a mesh first.");
    ImGui::End();
    return;
  }
  ImGui::Text("step: %s", to_string(wizard->step()));
  int step = static_cast<int>(wizard->step());
  if (ImGui::Combo("go to", &step, "1. collect\0002. pairs\0003. rough\0004. refine\0005. ICP\0done\0"))
    wizard->go_to(static_cast<WizardStep>(step));

  ImGui::Separator();
  ImGui::TextDisabled("1. samples");
  ImGui::Text("%zu samples (run the stylus over the object, button held)", wizard->samples().size());
  if (ImGui::SmallButton("clear samples")) wizard->clear_samples();

  ImGui::Separator();
  ImGui::TextDisabled("2. pairs");
  bool picking = painter.tools().tool() == Tool::pick_pair;
  if (ImGui::Checkbox("click the mesh to pick", &picking)) painter.tools().set_tool(picking ? Tool::pick_pair : Tool::paint);
  ImGui::Text("%zu pairs%s%s", wizard->pairs().size(), wizard->pending_mesh_point() ? ", mesh point waiting" : "",
              wizard->pending_tracker_point() ? ", stylus point waiting" : "");
  if (ImGui::SmallButton("remove last pair")) wizard->remove_last_pair();

  ImGui::Separator();
  ImGui::TextDisabled("3-5. align");
  if (ImGui::Button("rough (scale, centroids)")) painter.document().wizard_rough();
  ImGui::SameLine();
  if (ImGui::Button("Horn")) painter.document().wizard_horn();
  bool moving = painter.tools().tool() == Tool::move_samples;
  if (ImGui::Checkbox("drag samples (Shift: turn)", &moving))
    painter.tools().set_tool(moving ? Tool::move_samples : Tool::paint);
  if (ImGui::Button("ICP")) painter.document().wizard_icp();
  ImGui::SameLine();
  if (ImGui::Button("Auto (no pairs)")) {
    std::optional<double> scale;
    if (object_size_in_ > 0) scale = 1.0 / object_size_in_;
    if (!scale && tracker.virtual_inches_per_mesh_unit()) scale = 1.0 / *tracker.virtual_inches_per_mesh_unit();
    painter.document().wizard_auto(scale);
  }
  ImGui::InputFloat("in per mesh unit", &object_size_in_);
  ImGui::TextDisabled("for Auto when the mesh's units are unknown");
  if (const std::optional<AmbiguityNotice> notice = ambiguity_notice(*wizard)) {
    // Auto refused a guess (a symmetric object): say why, how to settle it, and let the painter take it.
    ImGui::TextColored(kWarningColor, "%s", notice->headline.c_str());
    ImGui::TextWrapped("%s", notice->message.c_str());
    ImGui::TextWrapped("%s", notice->guidance.c_str());
    if (ImGui::Button((notice->accept_label + "###accept_ambiguous").c_str())) painter.document().wizard_accept_ambiguous();
  }
  if (const auto& r = wizard->record()) {
    ImGui::Text("%s: rms %.4g %s, inliers %.0f%%, %d iterations%s", r->method.c_str(), r->rms,
                std::string(to_string(painter.document().tracker_units)).c_str(), 100 * r->inlier_fraction, r->iterations,
                r->converged ? "" : " (not converged)");
  }
  ImGui::InputText("REG.json", &registration_path_);
  if (ImGui::Button("save")) painter.document().wizard_save(registration_path_);
  ImGui::SameLine();
  if (ImGui::Button("load")) painter.document().wizard_load(registration_path_);
  ImGui::End();
}

void Gui::draw_stats(const Painter& painter, const TrackerSession& tracker) {
  const ImGuiViewport* viewport = ImGui::GetMainViewport();
  ImGui::SetNextWindowPos(ImVec2(viewport->WorkPos.x + viewport->WorkSize.x - 10, viewport->WorkPos.y + 10),
                          ImGuiCond_Always, ImVec2(1, 0));
  ImGui::SetNextWindowBgAlpha(0.5f);
  const ImGuiWindowFlags flags = ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_AlwaysAutoResize |
                                 ImGuiWindowFlags_NoSavedSettings | ImGuiWindowFlags_NoFocusOnAppearing |
                                 ImGuiWindowFlags_NoNav | ImGuiWindowFlags_NoMove;
  if (ImGui::Begin("stats", nullptr, flags)) {
    const FrameStats& f = painter.last_frame();
    ImGui::Text("frame %.1f ms (%.0f fps)", f.frame_ms, f.frame_ms > 0 ? 1000.0 / f.frame_ms : 0.0);
    ImGui::Text("uploaded %s in %zu ranges%s", human_bytes(static_cast<double>(f.upload.bytes)).c_str(),
                f.upload.ranges, f.upload.full ? " (whole mesh)" : "");
    ImGui::Text("%zu vertices changed by %zu samples", f.upload.vertices_touched, f.samples_painted);
    ImGui::Text("tracker %.0f Hz, sample age %.1f ms", tracker.rate_hz(), tracker.sample_age_ms());
    if (painter.document().has_mesh())
      ImGui::Text("%zu triangles, edge %.2f px", painter.document().mesh().face_count(), painter.mean_edge_pixels());
    ImGui::Text("tool: %s", to_string(painter.tools().tool()));
  }
  ImGui::End();
}

void Gui::draw_messages(Painter& painter) {
  const Message* error = painter.messages().last_error();
  if (error && std::chrono::steady_clock::now() - error->when < std::chrono::seconds(8)) {
    const ImGuiViewport* viewport = ImGui::GetMainViewport();
    ImGui::SetNextWindowPos(ImVec2(viewport->WorkPos.x + viewport->WorkSize.x * 0.5f, viewport->WorkPos.y + 10),
                            ImGuiCond_Always, ImVec2(0.5f, 0));
    ImGui::SetNextWindowBgAlpha(0.85f);
    if (ImGui::Begin("error", nullptr,
                     ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_AlwaysAutoResize |
                         ImGuiWindowFlags_NoSavedSettings | ImGuiWindowFlags_NoFocusOnAppearing)) {
      ImGui::PushTextWrapPos(600);
      ImGui::TextColored(kErrorColor, "%s", error->text.c_str());
      ImGui::PopTextWrapPos();
    }
    ImGui::End();
  }
  const ImGuiViewport* main = ImGui::GetMainViewport();
  ImGui::SetNextWindowSize(ImVec2(460, 150), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowPos(ImVec2(main->WorkPos.x + main->WorkSize.x * 0.5f, main->WorkPos.y + main->WorkSize.y - 10),
                          ImGuiCond_FirstUseEver, ImVec2(0.5f, 1));
  if (ImGui::Begin("Messages")) {
    if (ImGui::SmallButton("clear")) painter.messages().clear();
    ImGui::BeginChild("log");
    for (const Message& m : painter.messages().messages()) {
      if (m.level == MessageLevel::error) {
        ImGui::TextColored(kErrorColor, "%s", m.text.c_str());
      } else if (m.level == MessageLevel::warning) {
        ImGui::TextColored(kWarningColor, "%s", m.text.c_str());
      } else {
        ImGui::TextUnformatted(m.text.c_str());
      }
    }
    if (ImGui::GetScrollY() >= ImGui::GetScrollMaxY()) ImGui::SetScrollHereY(1.0f);
    ImGui::EndChild();
  }
  ImGui::End();
}

void Gui::draw_file_dialog(Painter& painter) {
  if (!dialog_open_) return;
  if (dialog_popup_pending_) {
    ImGui::OpenPopup("Choose a file");
    dialog_popup_pending_ = false;
  }
  ImGui::SetNextWindowSize(ImVec2(560, 420), ImGuiCond_Appearing);
  if (!ImGui::BeginPopupModal("Choose a file", &dialog_open_)) return;
  ImGui::TextWrapped("%s", dialog_dir_.string().c_str());
  if (ImGui::Button("up")) dialog_dir_ = dialog_dir_.parent_path();
  const bool opening_mesh = dialog_purpose_ == DialogPurpose::open_mesh;
  ImGui::BeginChild("entries", ImVec2(0, opening_mesh ? -88 : -60), true);
  std::vector<std::filesystem::directory_entry> entries;
  std::error_code ec;
  for (const auto& e :
       std::filesystem::directory_iterator(dialog_dir_, std::filesystem::directory_options::skip_permission_denied, ec))
    entries.push_back(e);
  std::sort(entries.begin(), entries.end(), [](const auto& a, const auto& b) {
    if (a.is_directory() != b.is_directory()) return a.is_directory();
    return a.path().filename() < b.path().filename();
  });
  std::optional<std::filesystem::path> enter;
  for (const auto& e : entries) {
    const std::string name = e.path().filename().string();
    if (!name.empty() && name[0] == '.') continue;
    if (e.is_directory()) {
      if (ImGui::Selectable((name + "/").c_str(), false, ImGuiSelectableFlags_AllowDoubleClick)) enter = e.path();
    } else if (ImGui::Selectable(name.c_str(), dialog_name_ == name, ImGuiSelectableFlags_AllowDoubleClick)) {
      dialog_name_ = name;
    }
  }
  if (ec) ImGui::TextColored(kErrorColor, "%s", ec.message().c_str());
  ImGui::EndChild();
  if (enter) dialog_dir_ = *enter;
  ImGui::InputText("file", &dialog_name_);
  if (opening_mesh) {
    ImGui::Checkbox("weld vertices at equal positions (renumbers them; for GLB that splits corners)",
                    &painter.document().weld_on_open);
  }
  const bool accept = ImGui::Button("OK");
  ImGui::SameLine();
  if (ImGui::Button("Cancel")) {
    dialog_open_ = false;
    ImGui::CloseCurrentPopup();
  }
  if (accept && !dialog_name_.empty()) {
    const std::filesystem::path chosen = dialog_dir_ / dialog_name_;
    try {
      switch (dialog_purpose_) {
        case DialogPurpose::open_mesh:
          // A CT or MRI volume becomes a mesh first, in its dialog.
          if (!open_if_volume(painter, chosen)) painter.commands().push(OpenFileCommand{chosen});
          break;
        case DialogPurpose::export_mesh:
          if (chosen.extension() == ".json") {
            painter.document().export_curves(chosen);  // File > Export curves
          } else {
            painter.document().export_mesh(chosen);
          }
          break;
        case DialogPurpose::open_registration:
          painter.document().wizard_load(chosen);
          break;
        case DialogPurpose::save_registration:
          painter.document().wizard_save(chosen);
          break;
        case DialogPurpose::replay:
          tracker_settings.replay_path = chosen.string();
          break;
        case DialogPurpose::record:
          record_path_ = chosen.string();
          break;
        case DialogPurpose::brush_load:
          if (!painter.document().has_mesh()) throw InvalidInput("open a mesh before loading a brush sized for it");
          painter.brushes().set_brush(paint::read_brush_file(chosen, bounds(painter.document().mesh()).diagonal()));
          break;
        case DialogPurpose::volume_load:
          painter.brushes().load_texture(SourceKind::volume_texture, chosen);
          break;
        case DialogPurpose::image_load:
          painter.brushes().load_texture(SourceKind::image_texture, chosen);
          break;
        case DialogPurpose::brush_save: {
          const std::string json = paint::brush_to_json(painter.brushes().brush());
          io::write_file_atomically(chosen, json);
          painter.messages().info("saved brush " + chosen.string());
          break;
        }
      }
    } catch (const std::exception& e) {
      painter.messages().error(e.what());
    }
    dialog_open_ = false;
    ImGui::CloseCurrentPopup();
  }
  ImGui::EndPopup();
}

}  // namespace scanpaint::app

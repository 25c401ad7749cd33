#include "app/projector_window.h"

#include <GLFW/glfw3.h>
#include <imgui.h>

#include <algorithm>
#include <cstdio>

#include "render/gl_error.h"
#include "render/projector_renderer.h"

namespace scanpaint::app {

std::vector<std::string> monitor_names() {
  int count = 0;
  GLFWmonitor** monitors = glfwGetMonitors(&count);
  std::vector<std::string> names;
  for (int i = 0; i < count; ++i) {
    const char* name = glfwGetMonitorName(monitors[i]);
    names.emplace_back(name ? name : "monitor " + std::to_string(i));
  }
  return names;
}

struct ProjectorWindow::Impl {
  GLFWwindow* window = nullptr;
  std::unique_ptr<render::GlProjectorRenderer> renderer;
  std::uint64_t generation = 0;
};

ProjectorWindow::ProjectorWindow(GLFWwindow* share) : impl_(std::make_unique<Impl>()), share_(share) {}

ProjectorWindow::~ProjectorWindow() { close(); }

bool ProjectorWindow::is_open() const { return impl_->window != nullptr; }

void ProjectorWindow::close() {
  if (!impl_->window) return;
  glfwMakeContextCurrent(impl_->window);
  impl_->renderer.reset();
  glfwDestroyWindow(impl_->window);
  impl_->window = nullptr;
  glfwMakeContextCurrent(share_);
  status_ = "closed";
  last_placement_.reset();
}

bool ProjectorWindow::open(ProjectorOutput& output, std::optional<int> monitor, MessageLog& messages) {
  close();
  if (!output.record()) {
    messages.error("projector: load a calibration (PROJECTOR.json) first");
    return false;
  }
  const projector::ProjectorModel& model = output.record()->model;
  int count = 0;
  GLFWmonitor** monitors = glfwGetMonitors(&count);
  GLFWmonitor* target = nullptr;
  if (count >= 2 && monitor && *monitor >= 0 && *monitor < count) target = monitors[*monitor];
  int width = model.width, height = model.height;
  if (target) {
    const GLFWvidmode* mode = glfwGetVideoMode(target);
    if (mode) {
      width = mode->width;
      height = mode->height;
      glfwWindowHint(GLFW_REFRESH_RATE, mode->refreshRate);
    }
  } else {
    // Windowed: at most 960 pixels wide, the projector's aspect.
    const double shrink = std::min(1.0, 960.0 / model.width);
    width = std::max(1, static_cast<int>(model.width * shrink));
    height = std::max(1, static_cast<int>(model.height * shrink));
  }
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  GLFWwindow* window = glfwCreateWindow(width, height, "scanpaint projector", target, share_);
  glfwDefaultWindowHints();
  if (!window) {
    messages.error("projector: cannot open the projector window");
    glfwMakeContextCurrent(share_);
    return false;
  }
  glfwMakeContextCurrent(window);
  glfwSwapInterval(0);
  try {
    impl_->renderer = std::make_unique<render::GlProjectorRenderer>(model);
  } catch (const std::exception& e) {
    glfwDestroyWindow(window);
    glfwMakeContextCurrent(share_);
    messages.error(std::string("projector: ") + e.what());
    return false;
  }
  impl_->window = window;
  impl_->generation = output.generation();
  output.mark_all();  // a new renderer holds nothing yet
  glfwMakeContextCurrent(share_);
  char line[160];
  if (target) {
    const char* name = glfwGetMonitorName(target);
    std::snprintf(line, sizeof line, "fullscreen on %s (%dx%d; projector %dx%d)", name ? name : "?", width, height,
                  model.width, model.height);
  } else {
    std::snprintf(line, sizeof line, "windowed %dx%d (%s; projector %dx%d)", width, height,
                  count >= 2 ? "no monitor chosen" : "one monitor", model.width, model.height);
  }
  status_ = line;
  messages.info(std::string("projector: ") + status_);
  return true;
}

double ProjectorWindow::frame(ProjectorOutput& output, std::chrono::steady_clock::time_point display,
                              MessageLog& messages) {
  if (!impl_->window) return 0;
  if (glfwWindowShouldClose(impl_->window) || impl_->generation != output.generation()) {
    close();
    return 0;
  }
  const auto start = std::chrono::steady_clock::now();
  glfwMakeContextCurrent(impl_->window);
  try {
    render::GlProjectorRenderer& renderer = *impl_->renderer;
    output.flush(renderer);
    last_placement_ = output.placement(display);
    render::FrameDesc frame = renderer.frame_for(last_placement_ ? last_placement_->mesh_from_tracker : Similarity{});
    // Black while the object's pose is unknown (no registration, or its sensor has not reported).
    frame.draw_mesh = last_placement_.has_value() && output.mesh() != nullptr;
    renderer.draw(frame, {});
    int w = 0, h = 0;
    glfwGetFramebufferSize(impl_->window, &w, &h);
    renderer.present(w, h);
    glfwSwapBuffers(impl_->window);
  } catch (const std::exception& e) {
    messages.error(std::string("projector: ") + e.what());
    glfwMakeContextCurrent(share_);
    close();
    return 0;
  }
  glfwMakeContextCurrent(share_);
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

render::RgbaImage ProjectorWindow::read_image() {
  if (!impl_->window) return {};
  glfwMakeContextCurrent(impl_->window);
  render::RgbaImage image = impl_->renderer->read_pixels();
  glfwMakeContextCurrent(share_);
  return image;
}

void ProjectorPanel::draw(ProjectorOutput& output, ProjectorWindow& window, MessageLog& messages) {
  if (!ImGui::Begin("Projector")) {
    ImGui::End();
    return;
  }
  char buffer[512];
  std::snprintf(buffer, sizeof buffer, "%s", path.c_str());
  if (ImGui::InputText("PROJECTOR.json", buffer, sizeof buffer)) path = buffer;
  if (ImGui::Button("Load")) output.load(path);
  if (const auto& record = output.record()) {
    ImGui::Text("%dx%d, fx %.1f fy %.1f, rms %.2f px (%.2f mm), %zu/%zu touches", record->model.width,
                record->model.height, record->model.fx, record->model.fy, record->rms_px, record->rms_mm,
                record->inliers, record->touches);
  } else {
    ImGui::TextUnformatted("no calibration loaded");
  }
  const std::vector<std::string> monitors = monitor_names();
  ImGui::TextUnformatted("Monitor:");
  for (std::size_t i = 0; i < monitors.size(); ++i) {
    ImGui::SameLine();
    const std::string label = monitors[i] + (i == 0 ? " (primary)" : "") + "##monitor" + std::to_string(i);
    if (ImGui::RadioButton(label.c_str(), monitor == static_cast<int>(i))) monitor = static_cast<int>(i);
  }
  if (window.is_open()) {
    if (ImGui::Button("Hide")) window.close();
  } else if (ImGui::Button("Show")) {
    window.open(output, monitor, messages);
  }
  ImGui::SameLine();
  ImGui::TextUnformatted(window.status().c_str());
  projector::ProjectorColorOptions options = output.color_options();
  bool changed = false;
  int content = options.content == projector::ProjectorContent::paint_only ? 0 : 1;
  changed |= ImGui::RadioButton("paint only", &content, 0);
  ImGui::SameLine();
  changed |= ImGui::RadioButton("whole model", &content, 1);
  changed |= ImGui::Checkbox("compensate the object's colour", &options.compensate);
  if (changed) {
    options.content = content == 0 ? projector::ProjectorContent::paint_only : projector::ProjectorContent::whole_model;
    output.set_color_options(options);
  }
  ImGui::Checkbox("predict the object's pose to the display time", &output.predict);
  if (const auto& p = window.last_placement()) {
    ImGui::Text("object placed; prediction %.1f ms", p->horizon_ms);
  } else if (window.is_open()) {
    ImGui::TextUnformatted("black: no registration, or the object's sensor has not reported");
  }
  ImGui::End();
}

}  // namespace scanpaint::app

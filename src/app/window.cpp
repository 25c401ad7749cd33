#include "app/window.h"

#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#include <imgui.h>

#include <chrono>
#include <cstdlib>
#include <deque>
#include <memory>
#include <thread>
#include <type_traits>
#include <variant>

#include "app/input_script.h"
#include "app/projector_output.h"
#include "app/projector_window.h"
#include "core/errors.h"
#include "render/gl_error.h"
#include "render/gl_renderer.h"
#include "render/image.h"

namespace scanpaint::app {

namespace {

std::string g_glfw_error;

void on_glfw_error(int code, const char* description) {
  g_glfw_error = std::string(description ? description : "unknown") + " (GLFW error " + std::to_string(code) + ")";
}

int modifiers_from_glfw(int mods) {
  int m = 0;
  if (mods & GLFW_MOD_SHIFT) m |= modifier::kShift;
  if (mods & GLFW_MOD_CONTROL) m |= modifier::kControl;
  if (mods & GLFW_MOD_ALT) m |= modifier::kAlt;
  return m;
}

Key key_from_glfw(int key) {
  switch (key) {
    case GLFW_KEY_Z:
      return Key::z;
    case GLFW_KEY_Y:
      return Key::y;
    case GLFW_KEY_S:
      return Key::s;
    case GLFW_KEY_O:
      return Key::o;
    case GLFW_KEY_W:
      return Key::w;
    case GLFW_KEY_F:
      return Key::f;
    case GLFW_KEY_P:
      return Key::p;
    case GLFW_KEY_LEFT_BRACKET:
      return Key::left_bracket;
    case GLFW_KEY_RIGHT_BRACKET:
      return Key::right_bracket;
    case GLFW_KEY_ESCAPE:
      return Key::escape;
    default:
      return Key::other;
  }
}

// Everything the GLFW callbacks need, reached through the window's user pointer.
struct WindowState {
  GLFWwindow* window = nullptr;
  Painter* painter = nullptr;
  Gui* gui = nullptr;
  bool show_ui = true;
  bool confirm_close = false;
  //! While a script plays, the real pointer and keyboard are ignored, so that the script alone decides.
  bool scripted = false;

  // Window coordinates → framebuffer pixels (they differ on high-density displays).
  float scale_x() const {
    int w = 0, h = 0, fw = 0, fh = 0;
    glfwGetWindowSize(window, &w, &h);
    glfwGetFramebufferSize(window, &fw, &fh);
    return w > 0 ? static_cast<float>(fw) / static_cast<float>(w) : 1.0f;
  }
  bool ui_wants_mouse() const { return show_ui && ImGui::GetIO().WantCaptureMouse; }
  bool ui_wants_keyboard() const { return show_ui && ImGui::GetIO().WantCaptureKeyboard; }
};

WindowState& state_of(GLFWwindow* window) { return *static_cast<WindowState*>(glfwGetWindowUserPointer(window)); }

void on_mouse_button(GLFWwindow* window, int button, int action, int mods) {
  WindowState& s = state_of(window);
  if (s.scripted) return;
  // A release always reaches the painter, so that a stroke that ends over a panel still ends.
  if (action == GLFW_PRESS && s.ui_wants_mouse()) return;
  double x = 0, y = 0;
  glfwGetCursorPos(window, &x, &y);
  const float k = s.scale_x();
  const MouseButton b = button == GLFW_MOUSE_BUTTON_RIGHT    ? MouseButton::right
                        : button == GLFW_MOUSE_BUTTON_MIDDLE ? MouseButton::middle
                                                             : MouseButton::left;
  s.painter->tools().mouse_button(b, action == GLFW_PRESS, static_cast<float>(x) * k, static_cast<float>(y) * k,
                          modifiers_from_glfw(mods));
}

void on_cursor(GLFWwindow* window, double x, double y) {
  WindowState& s = state_of(window);
  if (s.scripted) return;
  const float k = s.scale_x();
  s.painter->tools().mouse_move(static_cast<float>(x) * k, static_cast<float>(y) * k);
}

void on_scroll(GLFWwindow* window, double, double dy) {
  WindowState& s = state_of(window);
  if (!s.scripted && !s.ui_wants_mouse()) s.painter->tools().scroll(static_cast<float>(dy));
}

void on_key(GLFWwindow* window, int key, int, int action, int mods) {
  WindowState& s = state_of(window);
  if (s.scripted || action == GLFW_RELEASE || s.ui_wants_keyboard()) return;
  const Key k = key_from_glfw(key);
  if (k != Key::other) s.painter->tools().key(k, modifiers_from_glfw(mods));
}

void on_drop(GLFWwindow* window, int count, const char** paths) {
  WindowState& s = state_of(window);
  if (count <= 0) return;
  if (count > 1) s.painter->messages().warning(std::string("several files dropped: opening ") + paths[0]);
  // Opened between frames, with progress shown.
  s.painter->commands().push(OpenFileCommand{std::filesystem::path(paths[0])});
}

void on_close(GLFWwindow* window) {
  WindowState& s = state_of(window);
  if (s.painter->document().modified()) {
    glfwSetWindowShouldClose(window, GLFW_FALSE);
    s.confirm_close = true;
  }
}

// Unsaved changes: save the project, discard them (the journal is set aside, not deleted) or stay.
bool draw_close_confirmation(WindowState& s) {
  bool close = false;
  if (s.confirm_close) ImGui::OpenPopup("Unsaved paint");
  if (ImGui::BeginPopupModal("Unsaved paint", nullptr, ImGuiWindowFlags_AlwaysAutoResize)) {
    ImGui::Text("Save the project %s?", s.painter->document().path().string().c_str());
    if (ImGui::Button("Save and quit")) close = s.painter->document().save();
    ImGui::SameLine();
    if (ImGui::Button("Discard changes")) close = s.painter->document().discard_changes();
    ImGui::SameLine();
    if (ImGui::Button("Cancel") || close) {
      s.confirm_close = false;
      ImGui::CloseCurrentPopup();
    }
    ImGui::EndPopup();
  }
  return close;
}

// Progress of long work (opening a large mesh) drawn in the window: after half a second, a bar redrawn at
// most twenty times a second. Only called between frames, never inside an ImGui frame.
class WindowProgress final : public Progress {
 public:
  WindowProgress(GLFWwindow* window, render::Renderer& renderer)
      : window_(window), renderer_(renderer), main_thread_(std::this_thread::get_id()) {}
  void start() {
    start_ = std::chrono::steady_clock::now();
    last_draw_ = {};
  }
  void update(std::string_view stage, double fraction) const override {
    // The context is current on the main thread only; a report from a worker thread is skipped.
    if (std::this_thread::get_id() != main_thread_) return;
    const auto now = std::chrono::steady_clock::now();
    if (now - start_ < std::chrono::milliseconds(500) || now - last_draw_ < std::chrono::milliseconds(50)) return;
    last_draw_ = now;
    glfwPollEvents();  // keep the window responsive; input is not acted on while loading
    int w = 0, h = 0;
    glfwGetFramebufferSize(window_, &w, &h);
    if (w <= 0 || h <= 0) return;
    render::FrameDesc frame;
    frame.width = w;
    frame.height = h;
    frame.draw_mesh = false;
    renderer_.draw(frame, {});
    ImGui_ImplOpenGL3_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    ImGui::NewFrame();
    ImGui::SetNextWindowPos(ImVec2(0.5f * static_cast<float>(w), 0.5f * static_cast<float>(h)), ImGuiCond_Always,
                            ImVec2(0.5f, 0.5f));
    ImGui::Begin("progress", nullptr, ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_AlwaysAutoResize);
    ImGui::Text("%.*s", static_cast<int>(stage.size()), stage.data());
    ImGui::ProgressBar(static_cast<float>(fraction), ImVec2(400, 0));
    ImGui::End();
    ImGui::Render();
    ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
    glfwSwapBuffers(window_);
  }

 private:
  GLFWwindow* window_;
  render::Renderer& renderer_;
  std::thread::id main_thread_;
  std::chrono::steady_clock::time_point start_{};
  mutable std::chrono::steady_clock::time_point last_draw_{};
};

// GLFW started for the window's lifetime.
class GlfwSession {
 public:
  GlfwSession() {
    glfwSetErrorCallback(on_glfw_error);
    if (!glfwInit()) throw render::GlError("cannot start GLFW: " + g_glfw_error);
  }
  ~GlfwSession() { glfwTerminate(); }
  GlfwSession(const GlfwSession&) = delete;
  GlfwSession& operator=(const GlfwSession&) = delete;
};

// The window with a current OpenGL 3.3 core context.
class GlfwWindow {
 public:
  explicit GlfwWindow(const WindowOptions& options) {
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
    window_ = glfwCreateWindow(options.width, options.height, options.title.c_str(), nullptr, nullptr);
    if (!window_) throw render::GlError("cannot open a window with OpenGL 3.3 core: " + g_glfw_error);
    glfwMakeContextCurrent(window_);
    glfwSwapInterval(options.vsync ? 1 : 0);
  }
  ~GlfwWindow() { glfwDestroyWindow(window_); }
  GlfwWindow(const GlfwWindow&) = delete;
  GlfwWindow& operator=(const GlfwWindow&) = delete;
  GLFWwindow* get() const { return window_; }

 private:
  GLFWwindow* window_ = nullptr;
};

// Our input callbacks on the window, reaching `state`, for as long as this lives. Made before the ImGui
// backend, which installs its own and calls these after them (and puts these back when it shuts down).
class WindowCallbacks {
 public:
  WindowCallbacks(GLFWwindow* window, WindowState& state) : window_(window) {
    glfwSetWindowUserPointer(window_, &state);
    glfwSetMouseButtonCallback(window_, on_mouse_button);
    glfwSetCursorPosCallback(window_, on_cursor);
    glfwSetScrollCallback(window_, on_scroll);
    glfwSetKeyCallback(window_, on_key);
    glfwSetDropCallback(window_, on_drop);
    glfwSetWindowCloseCallback(window_, on_close);
  }
  ~WindowCallbacks() {
    glfwSetMouseButtonCallback(window_, nullptr);
    glfwSetCursorPosCallback(window_, nullptr);
    glfwSetScrollCallback(window_, nullptr);
    glfwSetKeyCallback(window_, nullptr);
    glfwSetDropCallback(window_, nullptr);
    glfwSetWindowCloseCallback(window_, nullptr);
    glfwSetWindowUserPointer(window_, nullptr);
  }
  WindowCallbacks(const WindowCallbacks&) = delete;
  WindowCallbacks& operator=(const WindowCallbacks&) = delete;

 private:
  GLFWwindow* window_;
};

// The Dear ImGui context and its GLFW and OpenGL 3 backends.
class ImGuiFrontend {
 public:
  explicit ImGuiFrontend(GLFWwindow* window) {
    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    ImGui::GetIO().IniFilename = nullptr;  // no imgui.ini in the user's working directory
    ImGui::StyleColorsDark();
    if (!ImGui_ImplGlfw_InitForOpenGL(window, true)) {
      ImGui::DestroyContext();
      throw render::GlError("cannot start Dear ImGui's GLFW backend");
    }
    if (!ImGui_ImplOpenGL3_Init("#version 330 core")) {
      ImGui_ImplGlfw_Shutdown();
      ImGui::DestroyContext();
      throw render::GlError("cannot start Dear ImGui's OpenGL 3 backend");
    }
  }
  ~ImGuiFrontend() {
    ImGui_ImplOpenGL3_Shutdown();
    ImGui_ImplGlfw_Shutdown();
    ImGui::DestroyContext();
  }
  ImGuiFrontend(const ImGuiFrontend&) = delete;
  ImGuiFrontend& operator=(const ImGuiFrontend&) = delete;
  static void new_frame() {
    ImGui_ImplOpenGL3_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    ImGui::NewFrame();
  }
  static void render() {
    ImGui::Render();
    ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
  }
};

// What the input script asks of one frame besides the painter's events.
struct ScriptFrame {
  std::optional<std::filesystem::path> screenshot, screenshot_ui;
  bool quit = false;
  bool failed = false;
};

// The input script, one command per frame (a `wait N` holds it N frames), fed to the painter as the
// callbacks would, without asking the panels.
class ScriptPlayer {
 public:
  explicit ScriptPlayer(const std::optional<std::filesystem::path>& path) {
    if (!path) return;
    const auto commands = read_input_script(*path);
    script_.assign(commands.begin(), commands.end());
  }
  ScriptFrame next(Painter& painter) {
    ScriptFrame frame;
    if (wait_frames_ > 0) {
      --wait_frames_;
      return frame;
    }
    if (script_.empty()) return frame;
    const ScriptCommand c = script_.front();
    script_.pop_front();
    using Kind = ScriptCommand::Kind;
    switch (c.kind) {
      case Kind::wait:
        wait_frames_ = c.frames;
        break;
      case Kind::screenshot:
        frame.screenshot = c.path;
        break;
      case Kind::screenshot_ui:
        frame.screenshot_ui = c.path;
        break;
      case Kind::quit:
        frame.quit = true;
        break;
      default:
        frame.failed = !play_command(painter, c);
        break;
    }
    return frame;
  }

 private:
  std::deque<ScriptCommand> script_;
  int wait_frames_ = 0;
};

template <typename... F>
struct Overloaded : F... {
  using F::operator()...;
};
template <typename... F>
Overloaded(F...) -> Overloaded<F...>;

// Handles the commands queued since the last frame, in order. False when one of them closes the window.
// With a script, a file that does not open fails the run.
bool run_commands(Painter& painter, Gui& gui, WindowProgress& progress, const WindowOptions& options,
                  int& exit_code) {
  bool keep_running = true;
  const bool scripted = options.input_script.has_value();
  for (const Command& command : painter.commands().drain()) {
    std::visit(Overloaded{
                   [&](const OpenFileCommand& c) {
                     // A volume goes to the volume dialog, which makes its mesh and opens that (with the UI on).
                     if (options.show_ui && gui.open_if_volume(painter, c.path)) return;
                     progress.start();
                     if (!painter.document().open(c.path, &progress) && scripted) exit_code = 1;
                   },
                   [&](const CreateProjectCommand& c) {
                     progress.start();
                     if (!painter.document().create_project(c.mesh, c.project, &progress) && scripted) exit_code = 1;
                   },
                   [&](const ShowOpenDialogCommand&) {
                     if (options.show_ui) gui.open_mesh_dialog(painter);
                   },
                   [&](const RecoverCommand& c) {
                     progress.start();
                     painter.document().recover(c.choice, &progress);
                   },
                   [&](const QuitCommand&) { keep_running = false; },
               },
               command);
    if (!keep_running) break;
  }
  return keep_running;
}

bool write_screenshot(render::GlRenderer& renderer, const std::optional<std::filesystem::path>& path) {
  if (!path) return true;
  try {
    render::write_png(renderer.read_pixels(), *path);
    return true;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "scanpaint: screenshot: %s\n", e.what());
    return false;
  }
}

}  // namespace

bool display_available() {
  const char* x = std::getenv("DISPLAY");
  const char* wayland = std::getenv("WAYLAND_DISPLAY");
  if ((!x || !*x) && (!wayland || !*wayland)) return false;
  glfwSetErrorCallback(on_glfw_error);
  // GLFW stays initialised for the window that follows (glfwInit again is then a no-op; the window's
  // session terminates it). Disconnecting here would make an X server with no other client (Xvfb, as
  // xvfb-run starts it) reset, and the window's connection, made during the reset, could fail with "Failed
  // to open display".
  return glfwInit() == GLFW_TRUE;
}

int run_window(const WindowOptions& options) {
  ScriptPlayer script(options.input_script);  // read first: a bad script opens no window
  // Made in this order and undone in the reverse: GLFW, the window and its context, what draws in it, the
  // callbacks, then Dear ImGui; an exception on the way undoes what was made.
  GlfwSession glfw;
  GlfwWindow window(options);
  render::GlRenderer renderer({.offscreen = false});
  Painter painter(renderer);
  painter.stylus().set_cursor_prediction(options.cursor_prediction);
  painter.document().weld_on_open = options.weld;
  TrackerSession tracker;
  Gui gui;
  WindowState state{window.get(), &painter, &gui, options.show_ui};
  state.scripted = options.input_script.has_value();
  WindowCallbacks callbacks(window.get(), state);
  ImGuiFrontend imgui(window.get());
  WindowProgress progress(window.get(), renderer);
  // The projector: its own window and context (sharing this one's objects), closed before this window goes.
  ProjectorOutput projector_output(painter.document(), painter.stylus(), painter.messages());
  ProjectorWindow projector_window(window.get());
  ProjectorPanel projector_panel;
  projector_panel.monitor = options.projector_monitor;
  bool projector_failed = false;
  if (options.projector) {
    projector_panel.path = options.projector->string();
    projector_failed = !projector_output.load(*options.projector) ||
                       !projector_window.open(projector_output, options.projector_monitor, painter.messages());
  }

  if (options.mesh) {
    if (options.fresh_project) {
      painter.commands().push(CreateProjectCommand{*options.mesh, *options.fresh_project});
    } else {
      painter.commands().push(OpenFileCommand{*options.mesh});
    }
  }
  int exit_code = projector_failed ? 1 : 0;
  auto last = std::chrono::steady_clock::now();
  bool running = true;
  while (running && !glfwWindowShouldClose(window.get())) {
    glfwPollEvents();
    int fb_w = 0, fb_h = 0;
    glfwGetFramebufferSize(window.get(), &fb_w, &fb_h);
    if (fb_w <= 0 || fb_h <= 0) {  // minimized
      glfwWaitEventsTimeout(0.1);
      continue;
    }
    painter.view().set_viewport(fb_w, fb_h);
    if (!run_commands(painter, gui, progress, options, exit_code)) break;
    // The per-frame hook (the demo) takes the tracker's samples itself.
    bool closing = false;
    if (options.per_frame) {
      closing = !options.per_frame(painter, tracker);  // this frame is still drawn
    } else {
      painter.stylus().tracker_samples(tracker.poll());
    }
    painter.stylus().set_tracker_stats(
        {tracker.status_line(), tracker.rate_hz(), tracker.sample_age_ms(), tracker.latency_ms()});

    ScriptFrame scripted = script.next(painter);
    if (scripted.failed) exit_code = 1;
    if (scripted.quit) running = false;

    const auto now = std::chrono::steady_clock::now();
    const double frame_ms = std::chrono::duration<double, std::milli>(now - last).count();
    last = now;
    painter.draw_frame(frame_ms);
    if (closing && options.screenshot_on_exit) scripted.screenshot = *options.screenshot_on_exit;
    if (!write_screenshot(renderer, scripted.screenshot)) exit_code = 1;

    ImGuiFrontend::new_frame();
    if (options.show_ui) gui.draw(painter, tracker);
    if (options.show_ui) projector_panel.draw(projector_output, projector_window, painter.messages());
    if (draw_close_confirmation(state)) running = false;
    ImGuiFrontend::render();
    if (!write_screenshot(renderer, scripted.screenshot_ui)) exit_code = 1;
    glfwSwapBuffers(window.get());
    // The projector's frame, shown about one frame period from now (the sample's age since it arrived and
    // the device's own latency are added to that).
    projector_output.device_latency_s = std::max(0.0, tracker.latency_ms() - tracker.sample_age_ms()) * 1e-3;
    projector_window.frame(projector_output,
                           std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                                  std::chrono::duration<double, std::milli>(frame_ms)),
                           painter.messages());
    if (closing) running = false;
  }
  if (options.projector_screenshot_on_exit) {
    try {
      render::write_png(projector_window.read_image(), *options.projector_screenshot_on_exit);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "scanpaint: projector screenshot: %s\n", e.what());
      exit_code = 1;
    }
  }
  // The window showed them; a terminal (and a script's caller) hears of them too.
  for (const Message& m : painter.messages().messages()) {
    if (m.level != MessageLevel::error) continue;
    std::fprintf(stderr, "scanpaint: %s\n", m.text.c_str());
    if (options.input_script) exit_code = 1;
  }
  tracker.stop();
  return exit_code;
}

}  // namespace scanpaint::app

#include "render/headless_context.h"

#include <epoxy/egl.h>

#include <cstring>
#include <string_view>

#include "render/gl_error.h"

namespace scanpaint::render {

struct HeadlessContext::Impl {
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;
};

namespace {

std::string egl_error_name(EGLint code) {
  switch (code) {
    case EGL_NOT_INITIALIZED: return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS: return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC: return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE: return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG: return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT: return "EGL_BAD_CONTEXT";
    case EGL_BAD_DISPLAY: return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH: return "EGL_BAD_MATCH";
    case EGL_BAD_PARAMETER: return "EGL_BAD_PARAMETER";
    default: return "EGL error " + std::to_string(code);
  }
}

bool has_extension(const char* list, std::string_view name) {
  if (!list) return false;
  std::string_view all(list);
  std::size_t pos = 0;
  while ((pos = all.find(name, pos)) != std::string_view::npos) {
    const bool start_ok = pos == 0 || all[pos - 1] == ' ';
    const std::size_t end = pos + name.size();
    if (start_ok && (end == all.size() || all[end] == ' ')) return true;
    pos = end;
  }
  return false;
}

// Initializes `display` and creates a current 3.3 core context on it; on failure returns why and leaves
// no context behind. Displays are never terminated: EGL displays are per-process singletons, and
// terminating one would break any other HeadlessContext on it.
std::string try_display(EGLDisplay display, EGLContext& context_out) {
  if (display == EGL_NO_DISPLAY) return "no display (" + egl_error_name(eglGetError()) + ")";
  EGLint major = 0, minor = 0;
  if (!eglInitialize(display, &major, &minor)) return "eglInitialize: " + egl_error_name(eglGetError());
  const char* extensions = eglQueryString(display, EGL_EXTENSIONS);
  if (!eglBindAPI(EGL_OPENGL_API)) {
    return "eglBindAPI(EGL_OPENGL_API): " + egl_error_name(eglGetError());
  }
  EGLConfig config = nullptr;
  const EGLint config_attributes[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
  EGLint config_count = 0;
  if (!eglChooseConfig(display, config_attributes, &config, 1, &config_count) || config_count == 0) {
    if (!has_extension(extensions, "EGL_KHR_no_config_context")) {
        return "no OpenGL config and no EGL_KHR_no_config_context";
    }
    config = EGL_NO_CONFIG_KHR;
  }
  const EGLint context_attributes[] = {EGL_CONTEXT_MAJOR_VERSION, 3,
                                       EGL_CONTEXT_MINOR_VERSION, 3,
                                       EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                       EGL_NONE};
  EGLContext context = eglCreateContext(display, config, EGL_NO_CONTEXT, context_attributes);
  if (context == EGL_NO_CONTEXT) {
    const std::string why = "eglCreateContext (OpenGL 3.3 core): " + egl_error_name(eglGetError());
    return why;
  }
  if (!eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context)) {
    const std::string why = "eglMakeCurrent without a surface: " + egl_error_name(eglGetError());
    eglDestroyContext(display, context);
    return why;
  }
  context_out = context;
  return {};
}

}  // namespace

HeadlessContext::HeadlessContext() : impl_(std::make_unique<Impl>()) {
  const char* client_extensions = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  std::string failures;
  auto attempt = [&](std::string_view name, EGLDisplay display) {
    const std::string why = try_display(display, impl_->context);
    if (why.empty()) {
      impl_->display = display;
      const char* vendor = eglQueryString(display, EGL_VENDOR);
      description_ = std::string(name) + " (" + (vendor ? vendor : "unknown vendor") + ")";
      return true;
    }
    failures += "\n  " + std::string(name) + ": " + why;
    return false;
  };
  const bool platforms = has_extension(client_extensions, "EGL_EXT_platform_base");
  if (platforms && has_extension(client_extensions, "EGL_MESA_platform_surfaceless") &&
      attempt("EGL surfaceless",
              eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr)))
    return;
  if (platforms && has_extension(client_extensions, "EGL_EXT_platform_device")) {
    EGLDeviceEXT devices[8];
    EGLint device_count = 0;
    if (eglQueryDevicesEXT(8, devices, &device_count)) {
      for (EGLint i = 0; i < device_count; ++i)
        if (attempt("EGL device " + std::to_string(i),
                    eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr)))
          return;
    }
  }
  if (attempt("EGL default display", eglGetDisplay(EGL_DEFAULT_DISPLAY))) return;
  throw GlError("no headless OpenGL 3.3 core context could be created (is Mesa's libegl1 installed?):" + failures);
}

HeadlessContext::~HeadlessContext() {
  if (impl_->display != EGL_NO_DISPLAY) {
    eglMakeCurrent(impl_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (impl_->context != EGL_NO_CONTEXT) eglDestroyContext(impl_->display, impl_->context);
  }
}

void HeadlessContext::make_current() {
  if (!eglMakeCurrent(impl_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, impl_->context))
    throw GlError("eglMakeCurrent: " + egl_error_name(eglGetError()));
}

}  // namespace scanpaint::render

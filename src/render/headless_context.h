#pragma once
// An OpenGL 3.3 core context with no window and no display server, for `scanpaint render`, the demo's
// headless session, the tests and the benchmarks. It uses EGL with Mesa: first the surfaceless platform
// (EGL_MESA_platform_surfaceless), then the device platform (EGL_EXT_platform_device), then the default
// display. Rendering goes to GlRenderer's offscreen framebuffer, so no EGL surface is needed.
//
// OSMesa is not used: libepoxy resolves GL entry points only through EGL or GLX, so it cannot dispatch to
// an OSMesa context, and every GL call here goes through libepoxy.

#include <memory>
#include <string>

namespace scanpaint::render {

class HeadlessContext {
 public:
  //! Creates the context and makes it current on this thread. Throws GlError listing what each attempt
  //! reported when none worked.
  HeadlessContext();
  ~HeadlessContext();
  HeadlessContext(const HeadlessContext&) = delete;
  HeadlessContext& operator=(const HeadlessContext&) = delete;

  //! Makes the context current on the calling thread again.
  void make_current();
  //! Which EGL platform was used, e.g. "EGL surfaceless (Mesa Project)".
  const std::string& description() const { return description_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string description_;
};

}  // namespace scanpaint::render

#include "render/projector_renderer.h"

#include <epoxy/gl.h>

#include <algorithm>
#include <string>
#include <vector>

#include "core/errors.h"
#include "render/gl_error.h"
#include "render/null_renderer.h"

namespace scanpaint::render {

namespace {

// Names distinct from gl_renderer.cpp's: both files may share one unity translation unit.
constexpr const char* kProjectorMeshVertexShader = R"(#version 330 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec4 a_color;
uniform mat4 u_model_view;
uniform mat4 u_projection;
out vec4 v_color;
void main() {
  gl_Position = u_projection * (u_model_view * vec4(a_position, 1.0));
  v_color = vec4(a_color.rgb, 1.0);
}
)";

constexpr const char* kProjectorMeshFragmentShader = R"(#version 330 core
in vec4 v_color;
out vec4 frag_color;
void main() { frag_color = v_color; }
)";

// One triangle covering the viewport, from gl_VertexID alone (no vertex buffer).
constexpr const char* kFullScreenVertexShader = R"(#version 330 core
void main() {
  vec2 p = vec2(gl_VertexID == 1 ? 3.0 : -1.0, gl_VertexID == 2 ? 3.0 : -1.0);
  gl_Position = vec4(p, 0.0, 1.0);
}
)";

// The distortion pass. Projector pixel (u, v) (origin at the centre of the top-left pixel, v down) is
// distorted normalized point d = ((u - cx) / fx, (v - cy) / fy); Newton's method finds n with distort(n) = d,
// and the undistorted render, drawn with the same focal lengths and principal point (ucx, ucy), holds that
// ray's colour at (fx n.x + ucx, fy n.y + ucy).
constexpr const char* kDistortionFragmentShader = R"(#version 330 core
uniform sampler2D u_undistorted;
uniform vec4 u_intrinsics;         // fx, fy, cx, cy
uniform vec2 u_undistorted_centre; // the principal point in the undistorted render
uniform ivec2 u_undistorted_size;
uniform int u_image_height;
uniform float u_k1, u_k2, u_p1, u_p2, u_k3;
out vec4 frag_color;

vec2 distort(vec2 n) {
  float r2 = dot(n, n);
  float radial = 1.0 + r2 * (u_k1 + r2 * (u_k2 + r2 * u_k3));
  return vec2(n.x * radial + 2.0 * u_p1 * n.x * n.y + u_p2 * (r2 + 2.0 * n.x * n.x),
              n.y * radial + u_p1 * (r2 + 2.0 * n.y * n.y) + 2.0 * u_p2 * n.x * n.y);
}

mat2 jacobian(vec2 n) {
  float x = n.x, y = n.y, r2 = x * x + y * y;
  float radial = 1.0 + r2 * (u_k1 + r2 * (u_k2 + r2 * u_k3));
  float dr = u_k1 + r2 * (2.0 * u_k2 + 3.0 * r2 * u_k3);
  // Columns: d/dx, d/dy.
  return mat2(radial + 2.0 * x * x * dr + 2.0 * u_p1 * y + 6.0 * u_p2 * x,
              2.0 * x * y * dr + 2.0 * u_p1 * x + 2.0 * u_p2 * y,
              2.0 * x * y * dr + 2.0 * u_p1 * x + 2.0 * u_p2 * y,
              radial + 2.0 * y * y * dr + 6.0 * u_p1 * y + 2.0 * u_p2 * x);
}

vec3 texel(int x, int y) {
  if (x < 0 || y < 0 || x >= u_undistorted_size.x || y >= u_undistorted_size.y) return vec3(0.0);
  // The render's rows are GL's, bottom first; y counts from the top.
  return texelFetch(u_undistorted, ivec2(x, u_undistorted_size.y - 1 - y), 0).rgb;
}

void main() {
  float u = gl_FragCoord.x - 0.5;
  float v = float(u_image_height) - gl_FragCoord.y - 0.5;
  vec2 d = vec2((u - u_intrinsics.z) / u_intrinsics.x, (v - u_intrinsics.w) / u_intrinsics.y);
  vec2 n = d;
  for (int i = 0; i < 10; ++i) {
    mat2 j = jacobian(n);
    if (abs(determinant(j)) < 1e-6) break;
    n -= inverse(j) * (distort(n) - d);
  }
  if (!(length(distort(n) - d) < 1e-5 * (1.0 + length(d)))) {
    frag_color = vec4(0.0, 0.0, 0.0, 1.0);
    return;
  }
  vec2 s = vec2(u_intrinsics.x * n.x, u_intrinsics.y * n.y) + u_undistorted_centre;
  vec2 base = floor(s);
  vec2 a = s - base;
  int x0 = int(base.x), y0 = int(base.y);
  vec3 top = mix(texel(x0, y0), texel(x0 + 1, y0), a.x);
  vec3 bottom = mix(texel(x0, y0 + 1), texel(x0 + 1, y0 + 1), a.x);
  frag_color = vec4(mix(top, bottom, a.y), 1.0);
}
)";

void check_projector_gl(const char* step) {
  const GLenum first = glGetError();
  if (first == GL_NO_ERROR) return;
  while (glGetError() != GL_NO_ERROR) {
  }
  throw GlError(std::string("projector renderer: ") + step + ": GL error " + std::to_string(first));
}

GLuint compile_projector_shader(GLenum type, const char* source, const char* name) {
  const GLuint shader = glCreateShader(type);
  glShaderSource(shader, 1, &source, nullptr);
  glCompileShader(shader);
  GLint ok = GL_FALSE;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (ok != GL_TRUE) {
    char log[2048] = {};
    glGetShaderInfoLog(shader, sizeof log, nullptr, log);
    glDeleteShader(shader);
    throw GlError(std::string("compiling the projector's ") + name + " shader: " + log);
  }
  return shader;
}

GLuint link_projector_program(const char* vertex_source, const char* fragment_source, const char* name) {
  const GLuint vs = compile_projector_shader(GL_VERTEX_SHADER, vertex_source, name);
  GLuint fs = 0;
  try {
    fs = compile_projector_shader(GL_FRAGMENT_SHADER, fragment_source, name);
  } catch (...) {
    glDeleteShader(vs);
    throw;
  }
  const GLuint program = glCreateProgram();
  glAttachShader(program, vs);
  glAttachShader(program, fs);
  glLinkProgram(program);
  glDeleteShader(vs);
  glDeleteShader(fs);
  GLint ok = GL_FALSE;
  glGetProgramiv(program, GL_LINK_STATUS, &ok);
  if (ok != GL_TRUE) {
    char log[2048] = {};
    glGetProgramInfoLog(program, sizeof log, nullptr, log);
    glDeleteProgram(program);
    throw GlError(std::string("linking the projector's ") + name + " program: " + log);
  }
  return program;
}

}  // namespace

// Outside the anonymous namespace: GlProjectorRenderer::Impl holds two.
// A framebuffer with an RGBA8 colour texture (and a depth renderbuffer when asked).
struct ProjectorTextureTarget {
  GLuint framebuffer = 0, color = 0, depth = 0;
  int width = 0, height = 0;

  void create(int w, int h, bool with_depth, const char* what) {
    width = w;
    height = h;
    glGenFramebuffers(1, &framebuffer);
    glGenTextures(1, &color);
    glBindTexture(GL_TEXTURE_2D, color);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, w, h, 0, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0);
    glBindTexture(GL_TEXTURE_2D, 0);
    glBindFramebuffer(GL_FRAMEBUFFER, framebuffer);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, color, 0);
    if (with_depth) {
      glGenRenderbuffers(1, &depth);
      glBindRenderbuffer(GL_RENDERBUFFER, depth);
      glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, w, h);
      glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth);
    }
    const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    if (status != GL_FRAMEBUFFER_COMPLETE)
      throw GlError(std::string("projector renderer: the ") + what + " framebuffer " + std::to_string(w) + "x" +
                    std::to_string(h) + " is incomplete (status " + std::to_string(status) + ")");
    check_projector_gl(what);
  }
  void destroy() {
    if (framebuffer) glDeleteFramebuffers(1, &framebuffer);
    if (color) glDeleteTextures(1, &color);
    if (depth) glDeleteRenderbuffers(1, &depth);
    framebuffer = color = depth = 0;
  }
  RgbaImage read() const {
    RgbaImage image(width, height);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, framebuffer);
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, image.pixels.data());
    glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
    check_projector_gl("reading pixels");
    const std::size_t row = static_cast<std::size_t>(width);
    for (int y = 0; y < height / 2; ++y)
      std::swap_ranges(image.pixels.begin() + static_cast<std::ptrdiff_t>(y * row),
                       image.pixels.begin() + static_cast<std::ptrdiff_t>((y + 1) * row),
                       image.pixels.begin() + static_cast<std::ptrdiff_t>((height - 1 - y) * row));
    return image;
  }
};

struct GlProjectorRenderer::Impl {
  explicit Impl(const projector::ProjectorModel& model) : view(model) {}
  ProjectorView view;
  UploadCounters counters;
  GLuint mesh_program = 0, distortion_program = 0;
  GLint u_model_view = -1, u_projection = -1;
  GLuint mesh_vao = 0, empty_vao = 0;
  GLuint position_buffer = 0, color_buffer = 0, index_buffer = 0;
  std::size_t vertex_count = 0, index_count = 0;
  bool uploaded = false;
  Aabb box;
  ProjectorTextureTarget undistorted, image;
};

GlProjectorRenderer::GlProjectorRenderer(const projector::ProjectorModel& model)
    : impl_(std::make_unique<Impl>(model)) {
  Impl& g = *impl_;
  if (epoxy_gl_version() < 33 || epoxy_is_desktop_gl() == 0)
    throw GlError("the projector renderer needs OpenGL 3.3 core, the current context offers " +
                  std::to_string(epoxy_gl_version() / 10) + "." + std::to_string(epoxy_gl_version() % 10));
  g.mesh_program = link_projector_program(kProjectorMeshVertexShader, kProjectorMeshFragmentShader, "mesh");
  try {
    g.distortion_program = link_projector_program(kFullScreenVertexShader, kDistortionFragmentShader, "distortion");
  } catch (...) {
    glDeleteProgram(g.mesh_program);
    throw;
  }
  g.u_model_view = glGetUniformLocation(g.mesh_program, "u_model_view");
  g.u_projection = glGetUniformLocation(g.mesh_program, "u_projection");

  const projector::ProjectorModel& m = g.view.model();
  glUseProgram(g.distortion_program);
  const GLuint p = g.distortion_program;
  glUniform1i(glGetUniformLocation(p, "u_undistorted"), 0);
  glUniform4f(glGetUniformLocation(p, "u_intrinsics"), static_cast<float>(m.fx), static_cast<float>(m.fy),
              static_cast<float>(m.cx), static_cast<float>(m.cy));
  glUniform2f(glGetUniformLocation(p, "u_undistorted_centre"), static_cast<float>(g.view.undistorted_cx()),
              static_cast<float>(g.view.undistorted_cy()));
  glUniform2i(glGetUniformLocation(p, "u_undistorted_size"), g.view.undistorted_width(), g.view.undistorted_height());
  glUniform1i(glGetUniformLocation(p, "u_image_height"), m.height);
  const char* names[5] = {"u_k1", "u_k2", "u_p1", "u_p2", "u_k3"};
  for (int i = 0; i < 5; ++i) glUniform1f(glGetUniformLocation(p, names[i]), static_cast<float>(m.distortion[i]));
  glUseProgram(0);

  glGenVertexArrays(1, &g.mesh_vao);
  glGenVertexArrays(1, &g.empty_vao);
  glGenBuffers(1, &g.position_buffer);
  glGenBuffers(1, &g.color_buffer);
  glGenBuffers(1, &g.index_buffer);
  glBindVertexArray(g.mesh_vao);
  glBindBuffer(GL_ARRAY_BUFFER, g.position_buffer);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, kPositionBytes, nullptr);
  glEnableVertexAttribArray(0);
  glBindBuffer(GL_ARRAY_BUFFER, g.color_buffer);
  glVertexAttribPointer(1, 4, GL_UNSIGNED_BYTE, GL_TRUE, kColorBytes, nullptr);
  glEnableVertexAttribArray(1);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.index_buffer);
  glBindVertexArray(0);
  glBindBuffer(GL_ARRAY_BUFFER, 0);
  try {
    g.undistorted.create(g.view.undistorted_width(), g.view.undistorted_height(), true, "undistorted");
    g.image.create(m.width, m.height, false, "image");
    check_projector_gl("creating the programs and buffers");
  } catch (...) {
    g.undistorted.destroy();
    g.image.destroy();
    const GLuint buffers[] = {g.position_buffer, g.color_buffer, g.index_buffer};
    glDeleteBuffers(3, buffers);
    glDeleteVertexArrays(1, &g.mesh_vao);
    glDeleteVertexArrays(1, &g.empty_vao);
    glDeleteProgram(g.mesh_program);
    glDeleteProgram(g.distortion_program);
    throw;
  }
}

GlProjectorRenderer::~GlProjectorRenderer() {
  Impl& g = *impl_;
  g.undistorted.destroy();
  g.image.destroy();
  const GLuint buffers[] = {g.position_buffer, g.color_buffer, g.index_buffer};
  glDeleteBuffers(3, buffers);
  glDeleteVertexArrays(1, &g.mesh_vao);
  glDeleteVertexArrays(1, &g.empty_vao);
  glDeleteProgram(g.mesh_program);
  glDeleteProgram(g.distortion_program);
}

const ProjectorView& GlProjectorRenderer::view() const { return impl_->view; }

FrameDesc GlProjectorRenderer::frame_for(const Similarity& mesh_from_tracker) const {
  return impl_->view.undistorted_frame(impl_->box, mesh_from_tracker);
}

void GlProjectorRenderer::draw_object(const Similarity& mesh_from_tracker) { draw(frame_for(mesh_from_tracker), {}); }

void GlProjectorRenderer::upload_mesh(const Mesh& mesh) {
  Impl& g = *impl_;
  mesh.validate();
  const std::size_t n = mesh.vertex_count();
  glBindBuffer(GL_ARRAY_BUFFER, g.position_buffer);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(n * kPositionBytes), mesh.positions.data(), GL_DYNAMIC_DRAW);
  glBindBuffer(GL_ARRAY_BUFFER, g.color_buffer);
  if (mesh.has_colors()) {
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(n * kColorBytes), mesh.colors.data(), GL_DYNAMIC_DRAW);
  } else {
    const std::vector<Rgba8> white(n, kDefaultColor);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(n * kColorBytes), white.data(), GL_DYNAMIC_DRAW);
  }
  glBindBuffer(GL_ARRAY_BUFFER, 0);
  glBindVertexArray(g.mesh_vao);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(mesh.face_count() * kIndexBytesPerTriangle),
               mesh.triangles.data(), GL_DYNAMIC_DRAW);
  glBindVertexArray(0);
  check_projector_gl("uploading the mesh");
  g.vertex_count = n;
  g.index_count = 3 * mesh.face_count();
  g.uploaded = true;
  g.box = bounds(mesh);
  g.counters.mesh_bytes += n * (kPositionBytes + kColorBytes) + mesh.face_count() * kIndexBytesPerTriangle;
  ++g.counters.full_uploads;
}

void GlProjectorRenderer::upload_ranges(const Mesh& mesh, std::span<const VertexRange> ranges, std::uint32_t attributes) {
  Impl& g = *impl_;
  if (!g.uploaded) throw InvalidInput("projector renderer: partial upload before the mesh was uploaded");
  check_ranges(mesh, g.vertex_count, ranges);
  for (const VertexRange& r : ranges) {
    if (r.count == 0) continue;
    if (attributes & attribute::kPositions) {
      glBindBuffer(GL_ARRAY_BUFFER, g.position_buffer);
      glBufferSubData(GL_ARRAY_BUFFER, static_cast<GLintptr>(r.first * kPositionBytes),
                      static_cast<GLsizeiptr>(r.count * kPositionBytes), mesh.positions.data() + r.first);
      for (std::uint32_t v = r.first; v < r.first + r.count; ++v) g.box.extend(mesh.positions[v]);
      g.counters.mesh_bytes += r.count * kPositionBytes;
      ++g.counters.range_uploads;
    }
    if ((attributes & attribute::kColors) && mesh.has_colors()) {
      glBindBuffer(GL_ARRAY_BUFFER, g.color_buffer);
      glBufferSubData(GL_ARRAY_BUFFER, static_cast<GLintptr>(r.first * kColorBytes),
                      static_cast<GLsizeiptr>(r.count * kColorBytes), mesh.colors.data() + r.first);
      g.counters.mesh_bytes += r.count * kColorBytes;
      ++g.counters.range_uploads;
    }
  }
  glBindBuffer(GL_ARRAY_BUFFER, 0);
  check_projector_gl("uploading changed vertex ranges");
}

void GlProjectorRenderer::draw(const FrameDesc& frame, const Overlay&) {
  Impl& g = *impl_;
  if (frame.width != g.undistorted.width || frame.height != g.undistorted.height)
    throw InvalidInput("projector renderer: the frame is " + std::to_string(frame.width) + "x" +
                       std::to_string(frame.height) + ", the undistorted target " + std::to_string(g.undistorted.width) +
                       "x" + std::to_string(g.undistorted.height));
  // The undistorted render: black, the mesh unlit.
  glBindFramebuffer(GL_FRAMEBUFFER, g.undistorted.framebuffer);
  glViewport(0, 0, g.undistorted.width, g.undistorted.height);
  glDisable(GL_SCISSOR_TEST);
  glDisable(GL_BLEND);
  glDisable(GL_CULL_FACE);
  glDepthMask(GL_TRUE);
  const float black[] = {0, 0, 0, 1};
  const float far_depth = 1.0f;
  glClearBufferfv(GL_COLOR, 0, black);
  glClearBufferfv(GL_DEPTH, 0, &far_depth);
  std::uint64_t triangles = 0;
  if (frame.draw_mesh && g.uploaded && g.index_count > 0) {
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LEQUAL);
    glPolygonMode(GL_FRONT_AND_BACK, GL_FILL);
    const Eigen::Matrix4f model_view = frame.view * frame.model;
    glUseProgram(g.mesh_program);
    glUniformMatrix4fv(g.u_model_view, 1, GL_FALSE, model_view.data());
    glUniformMatrix4fv(g.u_projection, 1, GL_FALSE, frame.projection.data());
    glBindVertexArray(g.mesh_vao);
    glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(g.index_count), GL_UNSIGNED_INT, nullptr);
    glBindVertexArray(0);
    triangles = g.index_count / 3;
  }
  // The distortion pass over the whole projector image.
  glDisable(GL_DEPTH_TEST);
  glBindFramebuffer(GL_FRAMEBUFFER, g.image.framebuffer);
  glViewport(0, 0, g.image.width, g.image.height);
  glUseProgram(g.distortion_program);
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, g.undistorted.color);
  glBindVertexArray(g.empty_vao);
  glDrawArrays(GL_TRIANGLES, 0, 3);
  glBindVertexArray(0);
  glBindTexture(GL_TEXTURE_2D, 0);
  glUseProgram(0);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  check_projector_gl("drawing a frame");
  ++g.counters.frames;
  g.counters.last_kind = FrameKind::full;
  g.counters.last_triangles = triangles;
  g.counters.triangles_drawn += triangles;
}

RgbaImage GlProjectorRenderer::read_pixels() { return impl_->image.read(); }

RgbaImage GlProjectorRenderer::read_undistorted() { return impl_->undistorted.read(); }

const UploadCounters& GlProjectorRenderer::counters() const { return impl_->counters; }

std::string GlProjectorRenderer::description() const {
  const auto* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  return std::string("projector ") + std::to_string(impl_->view.model().width) + "x" +
         std::to_string(impl_->view.model().height) + ", " + (renderer ? renderer : "?");
}

void GlProjectorRenderer::present(int width, int height) {
  const Impl& g = *impl_;
  if (width <= 0 || height <= 0) return;
  glBindFramebuffer(GL_READ_FRAMEBUFFER, g.image.framebuffer);
  glReadBuffer(GL_COLOR_ATTACHMENT0);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
  glDrawBuffer(GL_BACK);
  glViewport(0, 0, width, height);
  const float black[] = {0, 0, 0, 1};
  glClearBufferfv(GL_COLOR, 0, black);
  const bool same = width == g.image.width && height == g.image.height;
  glBlitFramebuffer(0, 0, g.image.width, g.image.height, 0, 0, width, height, GL_COLOR_BUFFER_BIT,
                    same ? GL_NEAREST : GL_LINEAR);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  check_projector_gl("presenting the image");
}

}  // namespace scanpaint::render

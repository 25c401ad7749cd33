#include "render/gl_renderer.h"

#include <epoxy/gl.h>

#include <algorithm>
#include <cstring>
#include <string>
#include <vector>

#include "core/errors.h"
#include "render/gl_error.h"
#include "render/gpu_layout.h"
#include "render/lazy_redraw.h"
#include "render/null_renderer.h"

namespace scanpaint::render {

namespace {

static_assert(sizeof(OverlayVertex) == 16, "overlay vertices are sent as float3 position + RGBA8 colour");
static_assert(sizeof(Material) == kMaterialBytes && sizeof(Rgba8) == kColorBytes && sizeof(Vec3f) == kPositionBytes);

constexpr const char* kMeshVertexShader = R"(#version 330 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec4 a_color;
layout(location = 3) in vec2 a_material;
layout(location = 4) in vec2 a_uv;
uniform mat4 u_model_view;
uniform mat4 u_projection;
uniform float u_ambient;
uniform int u_flat;
uniform vec4 u_flat_color;
uniform int u_textured;
out vec4 v_color;
// A textured mesh: the vertex colour, the light (diffuse factor) and the specular term go to the fragments
// apart, which multiply the texture by the first two and add the third.
out vec2 v_uv;
out float v_light;
out vec3 v_specular;
// A lazy frame redraws triangles over the kept frame and must rasterise them exactly as the full frame did.
invariant gl_Position;
const vec3 kLight = normalize(vec3(0.3, 0.45, 1.0));
void main() {
  vec4 eye_position = u_model_view * vec4(a_position, 1.0);
  gl_Position = u_projection * eye_position;
  v_uv = a_uv;
  v_light = 1.0;
  v_specular = vec3(0.0);
  if (u_flat != 0) { v_color = u_flat_color; return; }
  vec3 to_eye = normalize(-eye_position.xyz);
  vec3 n = mat3(u_model_view) * a_normal;
  float len = length(n);
  // A vertex without a normal is lit as facing the eye; scans are open, so back faces are lit as well.
  n = len > 1e-20 ? n / len : to_eye;
  if (dot(n, to_eye) < 0.0) n = -n;
  float diffuse = max(dot(n, kLight), 0.0);
  vec3 halfway = normalize(kLight + to_eye);
  float exponent = max(1.0, a_material.y * 255.0);
  float specular = diffuse > 0.0 ? a_material.x * pow(max(dot(n, halfway), 0.0), exponent) : 0.0;
  if (u_textured != 0) {
    v_color = a_color;
    v_light = u_ambient + (1.0 - u_ambient) * diffuse;
    v_specular = vec3(specular);
    return;
  }
  v_color = vec4(a_color.rgb * (u_ambient + (1.0 - u_ambient) * diffuse) + vec3(specular), a_color.a);
}
)";

constexpr const char* kColorFragmentShader = R"(#version 330 core
in vec4 v_color;
out vec4 frag_color;
void main() { frag_color = v_color; }
)";

// The mesh's fragments. Into the kept framebuffer (u_pass 1) each pixel also records the triangle that won it
// (face index in drawing order + 1, 0 for the background). A lazy pass (u_pass 2) draws a subset of the
// faces, whose indices come from u_face_ids, and writes only the pixels its triangle won in the kept frame:
// with the same depth, LEQUAL alone would let a touched triangle take a pixel an untouched one won on a
// depth tie. A textured mesh is drawn one texture at a time; u_id_base is the first face of each draw call
// (gl_PrimitiveID starts at 0 in each). The texture's t runs up from the image's last row: Texture rows are
// stored top first, and v = 1 is the top.
constexpr const char* kMeshFragmentShader = R"(#version 330 core
in vec4 v_color;
in vec2 v_uv;
in float v_light;
in vec3 v_specular;
uniform int u_pass;
uniform int u_id_base;
uniform int u_textured;
uniform usamplerBuffer u_face_ids;
uniform usampler2D u_kept_ids;
uniform sampler2D u_texture;
layout(location = 0) out vec4 frag_color;
layout(location = 1) out uint frag_id;
void main() {
  uint id = uint(u_id_base + gl_PrimitiveID);
  if (u_pass == 2) {
    id = texelFetch(u_face_ids, u_id_base + gl_PrimitiveID).r;
    if (texelFetch(u_kept_ids, ivec2(gl_FragCoord.xy), 0).r != id + 1u) discard;
  }
  if (u_textured != 0) {
    vec3 texel = texture(u_texture, vec2(v_uv.x, 1.0 - v_uv.y)).rgb;
    frag_color = vec4(texel * v_color.rgb * v_light + v_specular, v_color.a);
  } else {
    frag_color = v_color;
  }
  frag_id = id + 1u;
}
)";

constexpr const char* kOverlayVertexShader = R"(#version 330 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec4 a_color;
uniform mat4 u_model_view_projection;
out vec4 v_color;
void main() {
  gl_Position = u_model_view_projection * vec4(a_position, 1.0);
  v_color = a_color;
}
)";

void check_gl(const char* step) {
  GLenum first = glGetError();
  if (first == GL_NO_ERROR) return;
  while (glGetError() != GL_NO_ERROR) {
  }
  std::string name;
  switch (first) {
    case GL_INVALID_ENUM: name = "GL_INVALID_ENUM"; break;
    case GL_INVALID_VALUE: name = "GL_INVALID_VALUE"; break;
    case GL_INVALID_OPERATION: name = "GL_INVALID_OPERATION"; break;
    case GL_OUT_OF_MEMORY: name = "GL_OUT_OF_MEMORY"; break;
    case GL_INVALID_FRAMEBUFFER_OPERATION: name = "GL_INVALID_FRAMEBUFFER_OPERATION"; break;
    default: name = "GL error " + std::to_string(first);
  }
  throw GlError(std::string(step) + ": " + name);
}

GLuint compile_shader(GLenum type, const char* source, const char* name) {
  const GLuint shader = glCreateShader(type);
  glShaderSource(shader, 1, &source, nullptr);
  glCompileShader(shader);
  GLint ok = GL_FALSE;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (ok != GL_TRUE) {
    char log[2048] = {};
    glGetShaderInfoLog(shader, sizeof log, nullptr, log);
    glDeleteShader(shader);
    throw GlError(std::string("compiling the ") + name + " shader: " + log);
  }
  return shader;
}

GLuint link_program(const char* vertex_source, const char* fragment_source, const char* name) {
  const GLuint vs = compile_shader(GL_VERTEX_SHADER, vertex_source, name);
  const GLuint fs = compile_shader(GL_FRAGMENT_SHADER, fragment_source, name);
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
    throw GlError(std::string("linking the ") + name + " program: " + log);
  }
  return program;
}

void set_color_uniform(GLint location, Rgba8 c) {
  glUniform4f(location, c.r / 255.0f, c.g / 255.0f, c.b / 255.0f, c.a / 255.0f);
}

}  // namespace

struct GlRenderer::Impl {
  GlRendererOptions options;
  UploadCounters counters;
  GLuint mesh_program = 0, overlay_program = 0;
  GLint u_model_view = -1, u_projection = -1, u_ambient = -1, u_flat = -1, u_flat_color = -1;
  GLint u_overlay_mvp = -1, u_textured = -1, u_id_base = -1;
  GLuint mesh_vao = 0, overlay_vao = 0;
  GLuint position_buffer = 0, normal_buffer = 0, color_buffer = 0, material_buffer = 0, index_buffer = 0;
  // A textured mesh: its UVs (one per GPU vertex), its layout (split seam vertices, faces by texture), one
  // GL texture per mesh texture and their sizes; lazy frames' touched faces in drawing order.
  GLuint uv_buffer = 0;
  GpuMeshLayout layout;
  std::vector<GLuint> textures;
  std::vector<std::pair<int, int>> texture_sizes;
  std::vector<std::uint32_t> lazy_faces, lazy_indices;
  GLuint overlay_buffer = 0;
  std::size_t overlay_capacity = 0;
  std::size_t vertex_count = 0;
  std::size_t index_count = 0;
  bool uploaded = false;
  GLuint framebuffer = 0, color_renderbuffer = 0, depth_renderbuffer = 0;
  int target_width = 0, target_height = 0;
  int last_width = 0, last_height = 0;
  GLint u_pass = -1;
  // Lazy redraw: the touched faces' indices and their face numbers (a buffer texture the shader reads).
  LazyRedraw lazy;
  FullReason last_reason = FullReason::disabled;
  GLuint lazy_index_buffer = 0, face_id_buffer = 0, face_id_texture = 0;
  std::size_t lazy_index_capacity = 0, face_id_capacity = 0;
  // The kept frame (the mesh only): colour, the face that won each pixel, depth. kept_fbo has all three;
  // lazy_fbo only colour and depth, so that the lazy pass can read the face texture while drawing.
  GLuint kept_fbo = 0, lazy_fbo = 0, kept_color = 0, kept_depth = 0, kept_ids = 0;
  int kept_width = 0, kept_height = 0;

  void delete_kept() {
    if (kept_fbo == 0) return;
    glDeleteFramebuffers(1, &kept_fbo);
    glDeleteFramebuffers(1, &lazy_fbo);
    glDeleteRenderbuffers(1, &kept_color);
    glDeleteRenderbuffers(1, &kept_depth);
    glDeleteTextures(1, &kept_ids);
    kept_fbo = lazy_fbo = kept_color = kept_depth = kept_ids = 0;
  }

  void ensure_kept(int width, int height) {
    if (kept_fbo != 0 && width == kept_width && height == kept_height) return;
    delete_kept();
    lazy.invalidate();
    glGenFramebuffers(1, &kept_fbo);
    glGenFramebuffers(1, &lazy_fbo);
    glGenRenderbuffers(1, &kept_color);
    glGenRenderbuffers(1, &kept_depth);
    glGenTextures(1, &kept_ids);
    glBindRenderbuffer(GL_RENDERBUFFER, kept_color);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width, height);
    glBindRenderbuffer(GL_RENDERBUFFER, kept_depth);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, width, height);
    glActiveTexture(GL_TEXTURE1);
    glBindTexture(GL_TEXTURE_2D, kept_ids);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_R32UI, width, height, 0, GL_RED_INTEGER, GL_UNSIGNED_INT, nullptr);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0);
    glBindTexture(GL_TEXTURE_2D, 0);
    glActiveTexture(GL_TEXTURE0);
    const GLenum both[] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
    glBindFramebuffer(GL_FRAMEBUFFER, kept_fbo);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, kept_color);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, GL_TEXTURE_2D, kept_ids, 0);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, kept_depth);
    glDrawBuffers(2, both);
    GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    glBindFramebuffer(GL_FRAMEBUFFER, lazy_fbo);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, kept_color);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, kept_depth);
    if (status == GL_FRAMEBUFFER_COMPLETE) status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    if (status != GL_FRAMEBUFFER_COMPLETE)
      throw GlError("kept framebuffer " + std::to_string(width) + "x" + std::to_string(height) +
                    " is incomplete (status " + std::to_string(status) + ")");
    check_gl("creating the kept framebuffer");
    kept_width = width;
    kept_height = height;
  }

  // Sends `bytes` to a stream buffer, growing it when needed.
  static void stream(GLenum target, GLuint buffer, std::size_t& capacity, const void* data, std::size_t bytes) {
    glBindBuffer(target, buffer);
    if (bytes > capacity) {
      capacity = std::max(bytes, 2 * capacity);
      glBufferData(target, static_cast<GLsizeiptr>(capacity), nullptr, GL_STREAM_DRAW);
    }
    glBufferSubData(target, 0, static_cast<GLsizeiptr>(bytes), data);
  }

  void ensure_offscreen_target(int width, int height) {
    if (framebuffer != 0 && width == target_width && height == target_height) return;
    if (framebuffer == 0) {
      glGenFramebuffers(1, &framebuffer);
      glGenRenderbuffers(1, &color_renderbuffer);
      glGenRenderbuffers(1, &depth_renderbuffer);
    }
    glBindRenderbuffer(GL_RENDERBUFFER, color_renderbuffer);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width, height);
    glBindRenderbuffer(GL_RENDERBUFFER, depth_renderbuffer);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, width, height);
    glBindFramebuffer(GL_FRAMEBUFFER, framebuffer);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color_renderbuffer);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_renderbuffer);
    const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    if (status != GL_FRAMEBUFFER_COMPLETE)
      throw GlError("offscreen framebuffer " + std::to_string(width) + "x" + std::to_string(height) +
                    " is incomplete (status " + std::to_string(status) + ")");
    check_gl("creating the offscreen framebuffer");
    target_width = width;
    target_height = height;
  }

  // Sends `count` vertices of one attribute starting at `first`; data is the mesh's array or, when the mesh
  // lacks the attribute, a run of defaults.
  template <typename T>
  void sub_data(GLuint buffer, const std::vector<T>& source, T fallback, std::size_t bytes_per_vertex,
                std::uint32_t first, std::uint32_t count) {
    glBindBuffer(GL_ARRAY_BUFFER, buffer);
    const GLintptr offset = static_cast<GLintptr>(first) * static_cast<GLintptr>(bytes_per_vertex);
    const GLsizeiptr size = static_cast<GLsizeiptr>(count) * static_cast<GLsizeiptr>(bytes_per_vertex);
    if (!source.empty()) {
      glBufferSubData(GL_ARRAY_BUFFER, offset, size, source.data() + first);
    } else {
      const std::vector<T> defaults(count, fallback);
      glBufferSubData(GL_ARRAY_BUFFER, offset, size, defaults.data());
    }
    counters.mesh_bytes += static_cast<std::uint64_t>(size);
    ++counters.range_uploads;
  }

  // Sends the seam copies `copies` (GPU vertices past the mesh's, gpu_layout.h) of one attribute, each the
  // value of its mesh vertex.
  template <typename T>
  void copies_data(GLuint buffer, const std::vector<T>& source, T fallback, std::size_t bytes_per_vertex,
                   VertexRange copies) {
    std::vector<T> values(copies.count, fallback);
    if (!source.empty())
      for (std::uint32_t i = 0; i < copies.count; ++i)
        values[i] = source[layout.extra_vertex[copies.first - layout.mesh_vertices + i]];
    glBindBuffer(GL_ARRAY_BUFFER, buffer);
    const GLintptr offset = static_cast<GLintptr>(copies.first) * static_cast<GLintptr>(bytes_per_vertex);
    const GLsizeiptr size = static_cast<GLsizeiptr>(copies.count) * static_cast<GLsizeiptr>(bytes_per_vertex);
    glBufferSubData(GL_ARRAY_BUFFER, offset, size, values.data());
    counters.mesh_bytes += static_cast<std::uint64_t>(size);
    ++counters.range_uploads;
  }

  // One value per GPU vertex of the textured layout: the mesh's (or the fallback) and then each copy's.
  template <typename T>
  std::vector<T> expanded(const std::vector<T>& source, T fallback) const {
    std::vector<T> out(layout.gpu_vertex_count(), fallback);
    if (source.empty()) return out;
    std::copy(source.begin(), source.end(), out.begin());
    for (std::size_t e = 0; e < layout.extra_count(); ++e) out[layout.mesh_vertices + e] = source[layout.extra_vertex[e]];
    return out;
  }

  void delete_textures() {
    if (!textures.empty()) glDeleteTextures(static_cast<GLsizei>(textures.size()), textures.data());
    textures.clear();
    texture_sizes.clear();
  }
};

GlRenderer::GlRenderer(GlRendererOptions options) : impl_(std::make_unique<Impl>()) {
  Impl& g = *impl_;
  g.options = options;
  if (epoxy_gl_version() < 33 || epoxy_is_desktop_gl() == 0)
    throw GlError("OpenGL 3.3 core is required, the current context offers " +
                  std::to_string(epoxy_gl_version() / 10) + "." + std::to_string(epoxy_gl_version() % 10));
  g.mesh_program = link_program(kMeshVertexShader, kMeshFragmentShader, "mesh");
  g.overlay_program = link_program(kOverlayVertexShader, kColorFragmentShader, "overlay");
  g.u_model_view = glGetUniformLocation(g.mesh_program, "u_model_view");
  g.u_projection = glGetUniformLocation(g.mesh_program, "u_projection");
  g.u_ambient = glGetUniformLocation(g.mesh_program, "u_ambient");
  g.u_flat = glGetUniformLocation(g.mesh_program, "u_flat");
  g.u_flat_color = glGetUniformLocation(g.mesh_program, "u_flat_color");
  g.u_overlay_mvp = glGetUniformLocation(g.overlay_program, "u_model_view_projection");
  g.u_pass = glGetUniformLocation(g.mesh_program, "u_pass");
  g.u_textured = glGetUniformLocation(g.mesh_program, "u_textured");
  g.u_id_base = glGetUniformLocation(g.mesh_program, "u_id_base");
  glUseProgram(g.mesh_program);
  glUniform1i(glGetUniformLocation(g.mesh_program, "u_face_ids"), 0);
  glUniform1i(glGetUniformLocation(g.mesh_program, "u_kept_ids"), 1);
  glUniform1i(glGetUniformLocation(g.mesh_program, "u_texture"), 2);
  glUseProgram(0);
  glGenBuffers(1, &g.lazy_index_buffer);
  glGenBuffers(1, &g.face_id_buffer);
  glGenTextures(1, &g.face_id_texture);
  glBindTexture(GL_TEXTURE_BUFFER, g.face_id_texture);
  glBindBuffer(GL_TEXTURE_BUFFER, g.face_id_buffer);
  glBufferData(GL_TEXTURE_BUFFER, 4, nullptr, GL_STREAM_DRAW);
  glTexBuffer(GL_TEXTURE_BUFFER, GL_R32UI, g.face_id_buffer);
  glBindTexture(GL_TEXTURE_BUFFER, 0);
  glBindBuffer(GL_TEXTURE_BUFFER, 0);

  glGenVertexArrays(1, &g.mesh_vao);
  glGenBuffers(1, &g.position_buffer);
  glGenBuffers(1, &g.normal_buffer);
  glGenBuffers(1, &g.color_buffer);
  glGenBuffers(1, &g.material_buffer);
  glGenBuffers(1, &g.index_buffer);
  glGenBuffers(1, &g.uv_buffer);
  glBindVertexArray(g.mesh_vao);
  glBindBuffer(GL_ARRAY_BUFFER, g.position_buffer);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, kPositionBytes, nullptr);
  glEnableVertexAttribArray(0);
  glBindBuffer(GL_ARRAY_BUFFER, g.normal_buffer);
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, kNormalBytes, nullptr);
  glEnableVertexAttribArray(1);
  glBindBuffer(GL_ARRAY_BUFFER, g.color_buffer);
  glVertexAttribPointer(2, 4, GL_UNSIGNED_BYTE, GL_TRUE, kColorBytes, nullptr);
  glEnableVertexAttribArray(2);
  glBindBuffer(GL_ARRAY_BUFFER, g.material_buffer);
  glVertexAttribPointer(3, 2, GL_UNSIGNED_BYTE, GL_TRUE, kMaterialBytes, nullptr);
  glEnableVertexAttribArray(3);
  // UVs: enabled only while a textured mesh is uploaded.
  glBindBuffer(GL_ARRAY_BUFFER, g.uv_buffer);
  glVertexAttribPointer(4, 2, GL_FLOAT, GL_FALSE, kUvBytes, nullptr);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.index_buffer);
  glBindVertexArray(0);

  glGenVertexArrays(1, &g.overlay_vao);
  glGenBuffers(1, &g.overlay_buffer);
  glBindVertexArray(g.overlay_vao);
  glBindBuffer(GL_ARRAY_BUFFER, g.overlay_buffer);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(OverlayVertex),
                        nullptr);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(1, 4, GL_UNSIGNED_BYTE, GL_TRUE, sizeof(OverlayVertex),
                        reinterpret_cast<const void*>(kPositionBytes));
  glEnableVertexAttribArray(1);
  glBindVertexArray(0);
  check_gl("creating the renderer's programs and buffers");
}

GlRenderer::~GlRenderer() {
  Impl& g = *impl_;
  const GLuint buffers[] = {g.position_buffer, g.normal_buffer, g.color_buffer,
                            g.material_buffer, g.index_buffer,  g.overlay_buffer};
  glDeleteBuffers(6, buffers);
  glDeleteBuffers(1, &g.uv_buffer);
  g.delete_textures();
  glDeleteBuffers(1, &g.lazy_index_buffer);
  glDeleteBuffers(1, &g.face_id_buffer);
  glDeleteTextures(1, &g.face_id_texture);
  g.delete_kept();
  glDeleteVertexArrays(1, &g.mesh_vao);
  glDeleteVertexArrays(1, &g.overlay_vao);
  glDeleteProgram(g.mesh_program);
  glDeleteProgram(g.overlay_program);
  if (g.framebuffer) {
    glDeleteFramebuffers(1, &g.framebuffer);
    glDeleteRenderbuffers(1, &g.color_renderbuffer);
    glDeleteRenderbuffers(1, &g.depth_renderbuffer);
  }
}

void GlRenderer::upload_mesh(const Mesh& mesh) {
  Impl& g = *impl_;
  mesh.validate();
  GpuMeshLayout layout = build_gpu_layout(mesh);
  if (layout.textured) {
    // Refused before anything is sent: a texture this GPU cannot hold.
    GLint max_size = 0;
    glGetIntegerv(GL_MAX_TEXTURE_SIZE, &max_size);
    for (std::size_t t = 0; t < mesh.textures.size(); ++t) {
      const Texture& texture = mesh.textures[t];
      if (texture.width > max_size || texture.height > max_size)
        throw InvalidInput("texture " + std::to_string(t) + " (" + texture.name + ") is " +
                           std::to_string(texture.width) + "x" + std::to_string(texture.height) +
                           ", larger than this GPU's limit of " + std::to_string(max_size) + " texels a side");
    }
  }
  g.layout = std::move(layout);
  const bool textured = g.layout.textured;
  const std::size_t n = textured ? g.layout.gpu_vertex_count() : mesh.vertex_count();
  auto full = [&](GLuint buffer, std::size_t bytes_per_vertex, const void* data) {
    glBindBuffer(GL_ARRAY_BUFFER, buffer);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(n * bytes_per_vertex), data, GL_DYNAMIC_DRAW);
  };
  if (textured) {
    full(g.position_buffer, kPositionBytes, g.expanded(mesh.positions, Vec3f(Vec3f::Zero())).data());
    full(g.normal_buffer, kNormalBytes, g.expanded(mesh.normals, Vec3f(Vec3f::Zero())).data());
    full(g.color_buffer, kColorBytes, g.expanded(mesh.colors, kDefaultColor).data());
    full(g.material_buffer, kMaterialBytes, g.expanded(mesh.materials, kDefaultMaterial).data());
    full(g.uv_buffer, kUvBytes, g.layout.uvs.data());
  } else {
    full(g.position_buffer, kPositionBytes, mesh.positions.data());
    if (mesh.has_normals()) {
      full(g.normal_buffer, kNormalBytes, mesh.normals.data());
    } else {
      const std::vector<Vec3f> zero(n, Vec3f::Zero());
      full(g.normal_buffer, kNormalBytes, zero.data());
    }
    if (mesh.has_colors()) {
      full(g.color_buffer, kColorBytes, mesh.colors.data());
    } else {
      const std::vector<Rgba8> white(n, kDefaultColor);
      full(g.color_buffer, kColorBytes, white.data());
    }
    if (mesh.has_materials()) {
      full(g.material_buffer, kMaterialBytes, mesh.materials.data());
    } else {
      const std::vector<Material> defaults(n, kDefaultMaterial);
      full(g.material_buffer, kMaterialBytes, defaults.data());
    }
  }
  glBindVertexArray(g.mesh_vao);
  if (textured) {
    glEnableVertexAttribArray(4);
  } else {
    glDisableVertexAttribArray(4);
  }
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(mesh.face_count() * kIndexBytesPerTriangle),
               textured ? g.layout.triangles.data() : mesh.triangles.data(), GL_DYNAMIC_DRAW);
  glBindVertexArray(0);

  // The textures, whole: bilinear, wrapping (as OBJ and glTF define UVs outside [0, 1]), no mipmaps (texel
  // paint updates rectangles of level 0 only).
  g.delete_textures();
  if (textured) {
    g.textures.resize(mesh.textures.size());
    glGenTextures(static_cast<GLsizei>(g.textures.size()), g.textures.data());
    glActiveTexture(GL_TEXTURE2);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    for (std::size_t t = 0; t < mesh.textures.size(); ++t) {
      const Texture& texture = mesh.textures[t];
      glBindTexture(GL_TEXTURE_2D, g.textures[t]);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0);
      glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, texture.width, texture.height, 0, GL_RGBA, GL_UNSIGNED_BYTE,
                   texture.texels.empty() ? nullptr : texture.texels.data());
      g.texture_sizes.emplace_back(texture.width, texture.height);
    }
    glBindTexture(GL_TEXTURE_2D, 0);
    glActiveTexture(GL_TEXTURE0);
  }
  check_gl("uploading the mesh");
  g.vertex_count = mesh.vertex_count();
  g.index_count = 3 * mesh.face_count();
  g.uploaded = true;
  if (g.options.lazy_redraw) g.lazy.mesh_uploaded(mesh);
  g.counters.mesh_bytes += full_upload_bytes(mesh, g.layout);
  g.counters.texture_bytes += full_texture_bytes(mesh);
  ++g.counters.full_uploads;
}

void GlRenderer::upload_ranges(const Mesh& mesh, std::span<const VertexRange> ranges, std::uint32_t attributes) {
  Impl& g = *impl_;
  if (!g.uploaded) throw InvalidInput("partial upload before the mesh was uploaded");
  check_ranges(mesh, g.vertex_count, ranges);
  for (const VertexRange& r : ranges) {
    if (r.count == 0) continue;
    // A textured mesh's seam copies of these vertices (one more contiguous range, gpu_layout.h).
    const VertexRange copies = g.layout.copies_of(r);
    if (attributes & attribute::kPositions) {
      g.sub_data(g.position_buffer, mesh.positions, Vec3f(Vec3f::Zero()), kPositionBytes, r.first, r.count);
      if (copies.count) g.copies_data(g.position_buffer, mesh.positions, Vec3f(Vec3f::Zero()), kPositionBytes, copies);
    }
    if (attributes & attribute::kNormals) {
      g.sub_data(g.normal_buffer, mesh.normals, Vec3f(Vec3f::Zero()), kNormalBytes, r.first, r.count);
      if (copies.count) g.copies_data(g.normal_buffer, mesh.normals, Vec3f(Vec3f::Zero()), kNormalBytes, copies);
    }
    if (attributes & attribute::kColors) {
      g.sub_data(g.color_buffer, mesh.colors, kDefaultColor, kColorBytes, r.first, r.count);
      if (copies.count) g.copies_data(g.color_buffer, mesh.colors, kDefaultColor, kColorBytes, copies);
    }
    if (attributes & attribute::kMaterials) {
      g.sub_data(g.material_buffer, mesh.materials, kDefaultMaterial, kMaterialBytes, r.first, r.count);
      if (copies.count) g.copies_data(g.material_buffer, mesh.materials, kDefaultMaterial, kMaterialBytes, copies);
    }
  }
  check_gl("uploading changed vertex ranges");
  if (g.options.lazy_redraw) g.lazy.ranges_uploaded(mesh, ranges, attributes);
}

void GlRenderer::upload_texels(const Mesh& mesh, std::uint32_t texture, std::span<const TexelRect> rects) {
  Impl& g = *impl_;
  if (!g.uploaded) throw InvalidInput("texel upload before the mesh was uploaded");
  check_texel_rects(mesh, texture, g.texture_sizes, rects);
  const Texture& t = mesh.textures[texture];
  glActiveTexture(GL_TEXTURE2);
  glBindTexture(GL_TEXTURE_2D, g.textures[texture]);
  // Each rectangle straight from the texture's rows: the row length is the texture's width.
  glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
  glPixelStorei(GL_UNPACK_ROW_LENGTH, t.width);
  bool any = false;
  for (const TexelRect& r : rects) {
    if (r.width == 0 || r.height == 0) continue;
    glPixelStorei(GL_UNPACK_SKIP_PIXELS, r.x);
    glPixelStorei(GL_UNPACK_SKIP_ROWS, r.y);
    glTexSubImage2D(GL_TEXTURE_2D, 0, r.x, r.y, r.width, r.height, GL_RGBA, GL_UNSIGNED_BYTE, t.texels.data());
    g.counters.texture_bytes += static_cast<std::uint64_t>(r.width) * static_cast<std::uint64_t>(r.height) * sizeof(Rgba8);
    ++g.counters.texel_rects;
    any = true;
  }
  glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
  glPixelStorei(GL_UNPACK_SKIP_PIXELS, 0);
  glPixelStorei(GL_UNPACK_SKIP_ROWS, 0);
  glBindTexture(GL_TEXTURE_2D, 0);
  glActiveTexture(GL_TEXTURE0);
  check_gl("uploading changed texels");
  if (any && g.options.lazy_redraw) g.lazy.texels_uploaded();
}

void GlRenderer::draw(const FrameDesc& frame, const Overlay& overlay) {
  Impl& g = *impl_;
  if (frame.width <= 0 || frame.height <= 0)
    throw InvalidInput("frame size " + std::to_string(frame.width) + "x" + std::to_string(frame.height) +
                       " must be positive");
  const bool keep = g.options.lazy_redraw;
  // With lazy redraw the mesh is drawn into the kept framebuffer and copied to the offscreen target, where
  // the overlays go; a window gets that target's colour at the end.
  GLuint target = 0;
  if (g.options.offscreen || keep) {
    g.ensure_offscreen_target(frame.width, frame.height);
    target = g.framebuffer;
  }
  RedrawPlan plan;
  plan.reason = FullReason::disabled;
  if (keep) plan = g.lazy.plan(frame);  // a new size is a full frame, so remaking the kept buffers is safe
  if (keep) g.ensure_kept(frame.width, frame.height);
  const bool lazy = plan.kind == FrameKind::lazy;

  glBindFramebuffer(GL_FRAMEBUFFER, keep ? (lazy ? g.lazy_fbo : g.kept_fbo) : target);
  glViewport(0, 0, frame.width, frame.height);
  const float background[] = {frame.background.r / 255.0f, frame.background.g / 255.0f,
                              frame.background.b / 255.0f, frame.background.a / 255.0f};
  const float far_depth = 1.0f;
  const GLuint no_face = 0;
  glDepthMask(GL_TRUE);
  glDisable(GL_SCISSOR_TEST);
  if (!lazy) {
    glClearBufferfv(GL_COLOR, 0, background);
    if (keep) glClearBufferuiv(GL_COLOR, 1, &no_face);
    glClearBufferfv(GL_DEPTH, 0, &far_depth);
  }
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LEQUAL);
  glDisable(GL_CULL_FACE);
  glDisable(GL_BLEND);

  const Eigen::Matrix4f model_view = frame.view * frame.model;
  const bool mesh_shown = frame.draw_mesh && g.uploaded && g.index_count > 0;
  std::uint64_t triangles = 0;
  if (mesh_shown && (!lazy || !plan.faces.empty())) {
    glUseProgram(g.mesh_program);
    glUniformMatrix4fv(g.u_model_view, 1, GL_FALSE, model_view.data());
    glUniformMatrix4fv(g.u_projection, 1, GL_FALSE, frame.projection.data());
    glUniform1f(g.u_ambient, frame.ambient);
    glUniform1i(g.u_flat, 0);
    const bool textured = g.layout.textured;
    glUniform1i(g.u_textured, textured ? 1 : 0);
    glUniform1i(g.u_id_base, 0);
    glBindVertexArray(g.mesh_vao);
    glPolygonMode(GL_FRONT_AND_BACK, GL_FILL);
    // Draws faces [first, first + count) of the bound index buffer with texture `texture` (textured meshes);
    // their ids in the face id buffer or the kept frame start at first.
    const auto draw_faces = [&](std::size_t first, std::size_t count, std::uint32_t texture) {
      if (count == 0) return;
      if (textured) {
        glActiveTexture(GL_TEXTURE2);
        glBindTexture(GL_TEXTURE_2D, g.textures[texture]);
        glActiveTexture(GL_TEXTURE0);
      }
      glUniform1i(g.u_id_base, static_cast<GLint>(first));
      glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(3 * count), GL_UNSIGNED_INT,
                     reinterpret_cast<const void*>(first * kIndexBytesPerTriangle));
    };
    if (lazy) {
      // The touched faces over the kept frame; the kept depth is the full frame's, so it is not written.
      glUniform1i(g.u_pass, 2);
      std::span<const std::uint32_t> ids = plan.faces, indices = plan.indices;
      if (textured) {
        // In drawing order (so by texture), with the layout's split vertices.
        g.lazy_faces.clear();
        for (const std::uint32_t f : plan.faces) g.lazy_faces.push_back(g.layout.position[f]);
        std::sort(g.lazy_faces.begin(), g.lazy_faces.end());
        g.lazy_indices.clear();
        for (const std::uint32_t i : g.lazy_faces) {
          const Triangle& t = g.layout.triangles[i];
          g.lazy_indices.insert(g.lazy_indices.end(), {t[0], t[1], t[2]});
        }
        ids = g.lazy_faces;
        indices = g.lazy_indices;
      }
      Impl::stream(GL_ELEMENT_ARRAY_BUFFER, g.lazy_index_buffer, g.lazy_index_capacity, indices.data(),
                   indices.size_bytes());
      const std::size_t id_bytes = ids.size_bytes();
      const std::size_t id_capacity = g.face_id_capacity;
      Impl::stream(GL_TEXTURE_BUFFER, g.face_id_buffer, g.face_id_capacity, ids.data(), id_bytes);
      glActiveTexture(GL_TEXTURE0);
      glBindTexture(GL_TEXTURE_BUFFER, g.face_id_texture);
      if (g.face_id_capacity != id_capacity) glTexBuffer(GL_TEXTURE_BUFFER, GL_R32UI, g.face_id_buffer);
      glActiveTexture(GL_TEXTURE1);
      glBindTexture(GL_TEXTURE_2D, g.kept_ids);
      glActiveTexture(GL_TEXTURE0);
      glDepthMask(GL_FALSE);
      if (textured) {
        for (const GpuMeshLayout::Group& group : g.layout.groups) {
          const auto begin = std::lower_bound(g.lazy_faces.begin(), g.lazy_faces.end(), group.first_face);
          const auto end = std::lower_bound(begin, g.lazy_faces.end(), group.first_face + group.face_count);
          draw_faces(static_cast<std::size_t>(begin - g.lazy_faces.begin()), static_cast<std::size_t>(end - begin),
                     group.texture);
        }
      } else {
        draw_faces(0, plan.faces.size(), 0);
      }
      glDepthMask(GL_TRUE);
      glActiveTexture(GL_TEXTURE1);
      glBindTexture(GL_TEXTURE_2D, 0);
      glActiveTexture(GL_TEXTURE0);
      glBindTexture(GL_TEXTURE_BUFFER, 0);
      glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.index_buffer);
      triangles = plan.faces.size();
    } else {
      glUniform1i(g.u_pass, keep ? 1 : 0);
      if (frame.wireframe) {
        // Push the filled surface back a little so that its own edges win the depth test.
        glEnable(GL_POLYGON_OFFSET_FILL);
        glPolygonOffset(1.0f, 1.0f);
      }
      if (textured) {
        for (const GpuMeshLayout::Group& group : g.layout.groups) draw_faces(group.first_face, group.face_count, group.texture);
      } else {
        draw_faces(0, g.index_count / 3, 0);
      }
      triangles = g.index_count / 3;
      if (frame.wireframe) {
        glDisable(GL_POLYGON_OFFSET_FILL);
        glUniform1i(g.u_textured, 0);
        glUniform1i(g.u_id_base, 0);
        glUniform1i(g.u_flat, 1);
        set_color_uniform(g.u_flat_color, frame.wireframe_color);
        glPolygonMode(GL_FRONT_AND_BACK, GL_LINE);
        glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(g.index_count), GL_UNSIGNED_INT, nullptr);
        glPolygonMode(GL_FRONT_AND_BACK, GL_FILL);
      }
    }
    if (textured) {
      glActiveTexture(GL_TEXTURE2);
      glBindTexture(GL_TEXTURE_2D, 0);
      glActiveTexture(GL_TEXTURE0);
    }
    glBindVertexArray(0);
  }
  if (keep) {
    // The overlays go on a copy: the kept frame holds the mesh only.
    glBindFramebuffer(GL_READ_FRAMEBUFFER, g.kept_fbo);
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, target);
    glBlitFramebuffer(0, 0, frame.width, frame.height, 0, 0, frame.width, frame.height,
                      GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT, GL_NEAREST);
    glBindFramebuffer(GL_FRAMEBUFFER, target);
    g.lazy.frame_drawn(frame, mesh_shown && !frame.wireframe);
  }
  g.last_reason = plan.reason;
  g.counters.last_kind = plan.kind;
  g.counters.last_triangles = triangles;
  g.counters.triangles_drawn += triangles;
  if (lazy) ++g.counters.lazy_frames;

  const std::size_t overlay_vertices = overlay.lines.size() + overlay.triangles.size();
  if (overlay_vertices > 0) {
    glBindBuffer(GL_ARRAY_BUFFER, g.overlay_buffer);
    const std::size_t bytes = overlay_vertices * sizeof(OverlayVertex);
    if (bytes > g.overlay_capacity) {
      g.overlay_capacity = std::max(bytes, 2 * g.overlay_capacity);
      glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(g.overlay_capacity), nullptr, GL_STREAM_DRAW);
    }
    glBufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(overlay.lines.size() * sizeof(OverlayVertex)),
                    overlay.lines.data());
    glBufferSubData(GL_ARRAY_BUFFER, static_cast<GLintptr>(overlay.lines.size() * sizeof(OverlayVertex)),
                    static_cast<GLsizeiptr>(overlay.triangles.size() * sizeof(OverlayVertex)),
                    overlay.triangles.data());
    g.counters.overlay_bytes += bytes;
    const Eigen::Matrix4f mvp = frame.projection * model_view;
    glUseProgram(g.overlay_program);
    glUniformMatrix4fv(g.u_overlay_mvp, 1, GL_FALSE, mvp.data());
    glBindVertexArray(g.overlay_vao);
    if (!overlay.lines.empty()) glDrawArrays(GL_LINES, 0, static_cast<GLsizei>(overlay.lines.size()));
    if (!overlay.triangles.empty()) {
      glEnable(GL_BLEND);
      glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
      glDepthMask(GL_FALSE);
      glDrawArrays(GL_TRIANGLES, static_cast<GLint>(overlay.lines.size()),
                   static_cast<GLsizei>(overlay.triangles.size()));
      glDepthMask(GL_TRUE);
      glDisable(GL_BLEND);
    }
    glBindVertexArray(0);
  }
  glUseProgram(0);
  if (keep && !g.options.offscreen) {
    glBindFramebuffer(GL_READ_FRAMEBUFFER, target);
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
    glDrawBuffer(GL_BACK);
    glBlitFramebuffer(0, 0, frame.width, frame.height, 0, 0, frame.width, frame.height, GL_COLOR_BUFFER_BIT,
                      GL_NEAREST);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
  }
  check_gl("drawing a frame");
  g.last_width = frame.width;
  g.last_height = frame.height;
  ++g.counters.frames;
}

RgbaImage GlRenderer::read_pixels() {
  Impl& g = *impl_;
  if (g.last_width <= 0 || g.last_height <= 0) return {};
  RgbaImage image(g.last_width, g.last_height);
  if (g.options.offscreen) {
    glBindFramebuffer(GL_READ_FRAMEBUFFER, g.framebuffer);
    glReadBuffer(GL_COLOR_ATTACHMENT0);
  } else {
    glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
    glReadBuffer(GL_BACK);
  }
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, g.last_width, g.last_height, GL_RGBA, GL_UNSIGNED_BYTE, image.pixels.data());
  check_gl("reading pixels");
  // GL's rows start at the bottom.
  const std::size_t row = static_cast<std::size_t>(g.last_width);
  for (int y = 0; y < g.last_height / 2; ++y)
    std::swap_ranges(image.pixels.begin() + static_cast<std::ptrdiff_t>(y * row),
                     image.pixels.begin() + static_cast<std::ptrdiff_t>((y + 1) * row),
                     image.pixels.begin() + static_cast<std::ptrdiff_t>((g.last_height - 1 - y) * row));
  return image;
}

const UploadCounters& GlRenderer::counters() const { return impl_->counters; }

FullReason GlRenderer::last_full_reason() const { return impl_->last_reason; }

std::string GlRenderer::description() const {
  const auto* version = reinterpret_cast<const char*>(glGetString(GL_VERSION));
  const auto* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  return std::string("OpenGL ") + (version ? version : "?") + ", " + (renderer ? renderer : "?");
}

}  // namespace scanpaint::render

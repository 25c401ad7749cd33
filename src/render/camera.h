#pragma once
// The orbit camera: it looks at a target from a distance, turned by azimuth about the +Y axis and raised
// by elevation. The display scale (paper §3) scales the mesh about the target, so that the painter can
// shrink its on-screen size until triangles are below a pixel. No GL here: this is plain geometry.

#include <Eigen/Core>
#include <optional>

#include "core/mesh.h"

namespace scanpaint::render {

struct Ray {
  Vec3f origin;
  Vec3f direction;  //!< unit length
};

class OrbitCamera {
 public:
  Vec3f target = Vec3f::Zero();
  float distance = 3.0f;
  float azimuth_deg = 0.0f;    //!< 0: the eye on +Z looking towards -Z; positive turns the eye towards +X
  float elevation_deg = 0.0f;  //!< positive: the eye above the target (+Y), clamped to ±89
  float fov_y_deg = 35.0f;
  float display_scale = 1.0f;  //!< mesh size multiplier about the target (> 0)

  //! Aims at the box's centre from a distance at which its bounding sphere fills the view at display scale 1.
  void frame(const Aabb& box);

  Vec3f eye() const;
  //! Mesh → world: scale by display_scale about the target.
  Eigen::Matrix4f model() const;
  Eigen::Matrix4f view() const;
  //! Perspective for the given aspect (width / height); near and far planes follow the distance.
  Eigen::Matrix4f projection(float aspect) const;

  //! Turns the eye by mouse motion in pixels (0.4° per pixel).
  void orbit(float dx_px, float dy_px);
  //! Moves the target in the view plane so that the point under the cursor follows it.
  void pan(float dx_px, float dy_px, int viewport_height_px);
  //! Multiplies the distance by exp(-steps / 8), i.e. positive steps come closer.
  void zoom(float steps);

  //! The ray in mesh coordinates through pixel (x, y) of a width × height viewport, y growing downwards,
  //! pixel centres at +0.5.
  Ray pick_ray(float x_px, float y_px, int width, int height) const;
  //! Where a mesh-space point lands in a width × height viewport (x right, y down, in pixels), or nullopt if
  //! it is behind the eye.
  std::optional<Eigen::Vector2f> project(const Vec3f& mesh_point, int width, int height) const;
  //! On-screen pixels per mesh unit at the target's depth (for the sub-pixel triangle size of paper §3).
  float pixels_per_unit_at_target(int height) const;
};

}  // namespace scanpaint::render

#pragma once
// The orbit camera: it looks at a target from a distance, turned by azimuth about the up axis (+Y unless
// told otherwise) and raised by elevation. The display scale (paper §3) scales the mesh about the target, so that the painter can
// shrink its on-screen size until triangles are below a pixel. No GL here: this is plain geometry.

#include <Eigen/Core>
#include <optional>
#include <string_view>

#include "core/mesh.h"

namespace scanpaint::render {

//! Which mesh axis points up on screen. glTF defines +Y; scanners and CAD often write +Z.
enum class UpAxis { pos_x, neg_x, pos_y, neg_y, pos_z, neg_z };
inline constexpr UpAxis kAllUpAxes[] = {UpAxis::pos_x, UpAxis::neg_x, UpAxis::pos_y,
                                        UpAxis::neg_y, UpAxis::pos_z, UpAxis::neg_z};

//! "x", "-x", "y", "-y", "z", "-z".
std::string_view up_axis_name(UpAxis axis);
//! The axis of a name (as up_axis_name writes it; "+x" and upper case are taken too), or nullopt.
std::optional<UpAxis> parse_up_axis(std::string_view name);
//! The rotation from the camera's canonical frame (+Y up, azimuth 0 on +Z) to mesh coordinates: its second
//! column is the up axis. For +Z up the azimuth-0 eye is on -Y (the front view of Z-up tools).
Eigen::Matrix3f mesh_from_y_up(UpAxis axis);

struct Ray {
  Vec3f origin;
  Vec3f direction;  //!< unit length
};

class OrbitCamera {
 public:
  Vec3f target = Vec3f::Zero();
  float distance = 3.0f;
  //! Angles below are about this axis; with +Y up, the eye at azimuth 0 is on +Z (see mesh_from_y_up).
  UpAxis up = UpAxis::pos_y;
  float azimuth_deg = 0.0f;    //!< 0: the eye on +Z looking towards -Z (+Y up); positive turns the eye towards +X
  float elevation_deg = 0.0f;  //!< positive: the eye above the target (along `up`), clamped to ±89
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

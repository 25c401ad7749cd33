#include "tracking/virtual_world.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <system_error>

#include "core/errors.h"
#include "core/text.h"
#include "core/units.h"
#include "io/mapped_file.h"

namespace scanpaint::tracking {
namespace {

constexpr double kMaxMoveDeg = 25.0;
constexpr double kMaxShiftIn = 2.0;

Eigen::Vector3d any_perpendicular(const Eigen::Vector3d& v) {
  const Eigen::Vector3d other = std::abs(v.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  return v.cross(other).normalized();
}

Eigen::Quaterniond random_rotation(std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::Quaterniond q(g(rng), g(rng), g(rng), g(rng));
  return q.normalized();
}

Similarity as_similarity(const RigidPose& p) {
  Similarity s;
  s.rotation = p.orientation;
  s.translation = p.position;
  return s;
}

}  // namespace

std::vector<std::vector<Eigen::Vector3d>> parse_strokes_csv(std::string_view text, const std::filesystem::path& name) {
  std::vector<std::vector<Eigen::Vector3d>> strokes;
  std::vector<long long> ids;
  std::uint64_t line_number = 0;
  std::size_t pos = 0;
  auto fail = [&](const std::string& message) { return IoError(name, message, FileLocation{line_number, std::nullopt}); };
  bool header = true;
  while (pos < text.size() || header) {
    const std::size_t end = text.find('\n', pos);
    const std::string_view line = trim(text.substr(pos, end == std::string_view::npos ? std::string_view::npos : end - pos));
    pos = end == std::string_view::npos ? text.size() : end + 1;
    ++line_number;
    std::vector<std::string_view> fields;
    for (std::size_t start = 0;;) {
      const std::size_t comma = line.find(',', start);
      fields.push_back(trim(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }
    if (header) {
      header = false;
      if (fields.size() != 4 || fields[0] != "stroke" || fields[1] != "x" || fields[2] != "y" || fields[3] != "z") {
        throw fail("bad header: expected stroke,x,y,z");
      }
      continue;
    }
    if (line.empty()) continue;
    if (fields.size() != 4) throw fail(std::to_string(fields.size()) + " columns, expected 4 (stroke,x,y,z)");
    long long id = 0;
    {
      auto [ptr, ec] = std::from_chars(fields[0].data(), fields[0].data() + fields[0].size(), id);
      if (fields[0].empty() || ec != std::errc() || ptr != fields[0].data() + fields[0].size()) {
        throw fail("stroke id '" + std::string(fields[0]) + "' is not an integer");
      }
    }
    double v[3];
    for (int i = 0; i < 3; ++i) {
      const std::string_view f = fields[static_cast<std::size_t>(i + 1)];
      auto [ptr, ec] = std::from_chars(f.data(), f.data() + f.size(), v[i]);
      if (f.empty() || ec != std::errc() || ptr != f.data() + f.size() || !std::isfinite(v[i])) {
        throw fail("'" + std::string(f) + "' is not a finite number");
      }
    }
    if (ids.empty() || ids.back() != id) {
      if (std::find(ids.begin(), ids.end(), id) != ids.end()) {
        throw fail("stroke " + std::to_string(id) + " continues after another stroke; keep a stroke's lines together");
      }
      if (!strokes.empty() && strokes.back().size() < 2) {
        throw fail("stroke " + std::to_string(ids.back()) + " has a single point");
      }
      ids.push_back(id);
      strokes.emplace_back();
    }
    strokes.back().emplace_back(v[0], v[1], v[2]);
  }
  if (!strokes.empty() && strokes.back().size() < 2) {
    throw IoError(name, "stroke " + std::to_string(ids.back()) + " has a single point");
  }
  if (strokes.empty()) throw IoError(name, "no strokes");
  return strokes;
}

std::vector<std::vector<Eigen::Vector3d>> read_strokes_csv(const std::filesystem::path& path) {
  const io::MappedFile file(path);
  return parse_strokes_csv(std::string_view(file.bytes().data(), file.bytes().size()), path);
}

std::vector<double> stroke_start_times_s(const HandScript& script, double inches_per_mesh_unit) {
  if (!(inches_per_mesh_unit > 0) || !std::isfinite(inches_per_mesh_unit))
    throw InvalidInput("strokes: inches per mesh unit must be positive");
  if (!(script.stroke_speed_in_s > 0) || !std::isfinite(script.stroke_speed_in_s))
    throw InvalidInput("strokes: the stroke speed must be positive");
  std::vector<double> starts;
  starts.reserve(script.strokes.size() + 1);
  double t = 0;
  for (const auto& stroke : script.strokes) {
    if (stroke.size() < 2) throw InvalidInput("virtual world: a stroke needs at least two points");
    double length = 0;
    for (std::size_t i = 0; i < stroke.size(); ++i) {
      if (!stroke[i].allFinite()) throw InvalidInput("virtual world: a stroke point is not finite");
      if (i) length += (stroke[i] - stroke[i - 1]).norm();
    }
    starts.push_back(t);
    t += script.approach_s + length * inches_per_mesh_unit / script.stroke_speed_in_s + script.lift_s;
  }
  starts.push_back(t);
  return starts;
}

Similarity random_placement(const Mesh& mesh, double inches_per_mesh_unit, std::uint64_t seed) {
  if (!(inches_per_mesh_unit > 0) || !std::isfinite(inches_per_mesh_unit)) {
    throw InvalidInput("placement: inches per mesh unit must be positive");
  }
  const Aabb box = bounds(mesh);
  if (box.empty()) throw InvalidInput("placement: the mesh has no vertices");
  const Eigen::Vector3d centre = (0.5 * (box.min + box.max)).cast<double>();
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double distance = 12.0 + 12.0 * u(rng);
  const double off_axis = 45.0 * kRadiansPerDegree * std::sqrt(u(rng));
  const double around = 2 * std::numbers::pi * u(rng);
  const Eigen::Vector3d direction(std::cos(off_axis), std::sin(off_axis) * std::cos(around), std::sin(off_axis) * std::sin(around));
  Similarity tracker_from_mesh;
  tracker_from_mesh.scale = inches_per_mesh_unit;
  tracker_from_mesh.rotation = random_rotation(rng);
  tracker_from_mesh.translation = distance * direction - inches_per_mesh_unit * (tracker_from_mesh.rotation * centre);
  return tracker_from_mesh.inverse();
}

VirtualWorld::VirtualWorld(Mesh mesh, const Similarity& mesh_from_tracker, HandScript script, WorldOptions options)
    : mesh_(std::move(mesh)), mesh_from_tracker_(mesh_from_tracker), script_(std::move(script)), options_(options) {
  if (mesh_.positions.empty()) throw InvalidInput("virtual world: the mesh has no vertices");
  if (!(mesh_from_tracker_.scale > 0) || !std::isfinite(mesh_from_tracker_.scale) ||
      !mesh_from_tracker_.translation.allFinite() || !mesh_from_tracker_.rotation.coeffs().allFinite()) {
    throw InvalidInput("virtual world: mesh_from_tracker must be a finite similarity with a positive scale");
  }
  tracker_from_mesh0_ = mesh_from_tracker_.inverse();
  for (double t : {script_.scan_point_s, script_.approach_s, script_.dwell_s, script_.lift_s, script_.stroke_speed_in_s,
                   options_.move_interval_s}) {
    if (!(t > 0) || !std::isfinite(t)) throw InvalidInput("virtual world: times and speeds must be positive");
  }
  if (const auto& move = options_.scripted_move) {
    if (!(move->duration_s > 0) || !std::isfinite(move->duration_s) || !std::isfinite(move->start_s) ||
        !std::isfinite(move->turn_deg) || !move->shift_in.allFinite() || !move->axis.allFinite() ||
        !(move->axis.norm() > 0)) {
      throw InvalidInput("virtual world: the object's scripted move needs a finite start, a positive duration, a "
                         "non-zero axis and a finite turn and shift");
    }
  }
  if (!(script_.lift_fraction >= 0 && script_.lift_fraction <= 1)) {
    throw InvalidInput("virtual world: lift fraction must be in [0, 1]");
  }
  if (!(script_.pivot_s >= 0) || !(script_.max_tilt_deg >= 0 && script_.max_tilt_deg < 90) || !(script_.hover_in > 0)) {
    throw InvalidInput("virtual world: pivot time >= 0, tilt in [0, 90) degrees and hover > 0 required");
  }
  const Aabb box = bounds(mesh_);
  centre_mesh_ = (0.5 * (box.min + box.max)).cast<double>();
  radius_in_ = 0.5 * box.diagonal() * tracker_from_mesh0_.scale;
  sensor_in_mesh_ = box.min.cast<double>();
  if (script_.kind == HandScript::Kind::pairs || script_.kind == HandScript::Kind::strokes) {
    if (mesh_.normals.size() != mesh_.positions.size()) compute_vertex_normals(mesh_);
  }

  std::mt19937_64 rng(options_.seed * 0x9E3779B97F4A7C15ull + 17);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto random_tilt = [&](const Eigen::Vector3d& normal) {
    const double lean = script_.max_tilt_deg * kRadiansPerDegree * u(rng);
    const Eigen::Vector3d p = any_perpendicular(normal);
    const Eigen::Vector3d axis = Eigen::AngleAxisd(2 * std::numbers::pi * u(rng), normal) * p;
    // A lean about a random axis in the tangent plane; the roll about the stylus is chosen per use.
    return Eigen::Quaterniond(Eigen::AngleAxisd(lean, axis));
  };

  switch (script_.kind) {
    case HandScript::Kind::idle:
      break;
    case HandScript::Kind::scan: {
      if (script_.scan_count == 0) throw InvalidInput("virtual world: scan needs at least one point");
      const SurfaceSampler sampler(mesh_);
      scan_points_.reserve(script_.scan_count);
      for (std::size_t i = 0; i < script_.scan_count; ++i) {
        scan_points_.push_back(sampler.sample(rng));
        scan_tilts_.push_back(random_tilt(scan_points_.back().normal));
        scan_lifts_in_.push_back(u(rng) < script_.lift_fraction ? 0.1 + 0.9 * u(rng) : 0.0);
      }
      duration_s_ = static_cast<double>(script_.scan_count) * script_.scan_point_s;
      break;
    }
    case HandScript::Kind::pairs: {
      if (script_.pair_vertices.empty()) throw InvalidInput("virtual world: pairs needs at least one vertex");
      for (std::uint32_t v : script_.pair_vertices) {
        if (v >= mesh_.positions.size()) {
          throw InvalidInput("virtual world: pair vertex " + std::to_string(v) + " is out of range (" +
                             std::to_string(mesh_.positions.size()) + " vertices)");
        }
        if (!(mesh_.normals[v].norm() > 0)) {
          throw InvalidInput("virtual world: pair vertex " + std::to_string(v) + " has no faces (no normal)");
        }
        scan_tilts_.push_back(random_tilt(vertex_normal(v)));
      }
      duration_s_ = static_cast<double>(script_.pair_vertices.size()) *
                    (script_.approach_s + script_.dwell_s + script_.lift_s);
      // Moves happen before each touch, while the tip is lifted.
      if (options_.move_object) options_.move_interval_s = script_.approach_s + script_.dwell_s + script_.lift_s;
      break;
    }
    case HandScript::Kind::strokes: {
      if (script_.strokes.empty()) throw InvalidInput("virtual world: no strokes");
      stroke_starts_s_ = stroke_start_times_s(script_, tracker_from_mesh0_.scale);
      for (const auto& stroke : script_.strokes) {
        for (std::size_t i = 0; i < stroke.size(); ++i) {
          // The normal of the nearest vertex: strokes are short lists, a brute-force search is enough.
          std::size_t best = 0;
          double best_d = INFINITY;
          for (std::size_t v = 0; v < mesh_.positions.size(); ++v) {
            if (!(mesh_.normals[v].squaredNorm() > 0)) continue;
            const double d = (mesh_.positions[v].cast<double>() - stroke[i]).squaredNorm();
            if (d < best_d) {
              best_d = d;
              best = v;
            }
          }
          stroke_normals_.push_back(vertex_normal(static_cast<std::uint32_t>(best)));
        }
      }
      duration_s_ = stroke_starts_s_.back();
      break;
    }
    case HandScript::Kind::pivot:
      if (!(script_.pivot_s > 0)) throw InvalidInput("virtual world: pivot needs a duration");
      duration_s_ = script_.pivot_s;
      break;
  }
}

Eigen::Vector3d VirtualWorld::vertex_normal(std::uint32_t v) const {
  const Eigen::Vector3d n = mesh_.normals[v].cast<double>();
  return n.norm() > 0 ? Eigen::Vector3d(n.normalized()) : Eigen::Vector3d::UnitZ();
}

RigidPose VirtualWorld::object_motion(double t_s) const {
  if (!options_.scripted_move) return random_motion(t_s);
  // The scripted move after the random jumps, about the centre where the jumps left it.
  const ObjectMove& move = *options_.scripted_move;
  const double f = std::clamp((t_s - move.start_s) / move.duration_s, 0.0, 1.0);
  const double eased = f * f * (3 - 2 * f);
  const RigidPose jumped = random_motion(t_s);
  const Eigen::Quaterniond turn(Eigen::AngleAxisd(eased * move.turn_deg * std::numbers::pi / 180.0, move.axis.normalized()));
  const Eigen::Vector3d c = jumped.apply(tracker_from_mesh0_.apply(centre_mesh_));
  const RigidPose scripted{c + eased * move.shift_in - turn * c, turn};
  return scripted * jumped;
}

RigidPose VirtualWorld::random_motion(double t_s) const {
  if (!options_.move_object || t_s < options_.move_interval_s) return {};
  const auto segment = static_cast<std::uint64_t>(std::floor(t_s / options_.move_interval_s));
  std::mt19937_64 rng((options_.seed + 1) * 0xD1B54A32D192ED03ull ^ segment);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  const Eigen::Vector3d axis = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
  const Eigen::Quaterniond r(Eigen::AngleAxisd(kMaxMoveDeg * kRadiansPerDegree * u(rng), axis));
  const Eigen::Vector3d shift = kMaxShiftIn * Eigen::Vector3d(u(rng), u(rng), u(rng)) / std::sqrt(3.0);
  const Eigen::Vector3d c = tracker_from_mesh0_.apply(centre_mesh_);
  return {c + shift - r * c, r};
}

Similarity VirtualWorld::tracker_from_mesh(double t_s) const {
  return as_similarity(object_motion(t_s)) * tracker_from_mesh0_;
}

RigidPose VirtualWorld::object_sensor(double t_s) const {
  const RigidPose at_rest{tracker_from_mesh0_.apply(sensor_in_mesh_), tracker_from_mesh0_.rotation};
  return object_motion(t_s) * at_rest;
}

Eigen::Quaterniond VirtualWorld::holding(const Eigen::Vector3d& direction, double roll_rad) const {
  const Eigen::Vector3d d = direction.normalized();
  const Eigen::Quaterniond aim = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitX(), d);
  return (Eigen::Quaterniond(Eigen::AngleAxisd(roll_rad, d)) * aim).normalized();
}

HandState VirtualWorld::idle(double t_s) const {
  const Similarity placement = tracker_from_mesh(std::max(t_s, 0.0));
  HandState h;
  // Hovering above the object ("above" is the tracker's -Z), pointing down at it.
  h.tip = placement.apply(centre_mesh_) - (radius_in_ + 2.0) * Eigen::Vector3d::UnitZ();
  h.orientation = holding(Eigen::Vector3d::UnitZ(), 0.0);
  h.pressed = false;
  return h;
}

HandState VirtualWorld::hand(double t_s) const {
  if (t_s < 0 || t_s >= duration_s_ || script_.kind == HandScript::Kind::idle) return idle(t_s);
  const Similarity placement = tracker_from_mesh(t_s);
  const double mesh_per_inch = 1.0 / placement.scale;
  HandState h;
  switch (script_.kind) {
    case HandScript::Kind::idle:
      return idle(t_s);
    case HandScript::Kind::scan: {
      const auto k = std::min(static_cast<std::size_t>(t_s / script_.scan_point_s), scan_points_.size() - 1);
      const SurfacePoint& p = scan_points_[k];
      const Eigen::Vector3d tip_mesh = p.position + p.normal * (scan_lifts_in_[k] * mesh_per_inch);
      h.tip = placement.apply(tip_mesh);
      const Eigen::Quaterniond tilt = scan_tilts_[k];
      h.orientation = holding(placement.apply_direction(tilt * -p.normal), 2.0 * std::numbers::pi * static_cast<double>(k % 97) / 97.0);
      h.pressed = true;
      return h;
    }
    case HandScript::Kind::pairs: {
      const double period = script_.approach_s + script_.dwell_s + script_.lift_s;
      const auto k = std::min(static_cast<std::size_t>(t_s / period), script_.pair_vertices.size() - 1);
      const double phase = t_s - static_cast<double>(k) * period;
      const std::uint32_t v = script_.pair_vertices[k];
      const Eigen::Vector3d n = vertex_normal(v);
      const bool touching = phase >= script_.approach_s && phase < script_.approach_s + script_.dwell_s;
      const Eigen::Vector3d tip_mesh = mesh_.positions[v].cast<double>() + (touching ? 0.0 : script_.hover_in * mesh_per_inch) * n;
      h.tip = placement.apply(tip_mesh);
      h.orientation = holding(placement.apply_direction(scan_tilts_[k] * -n), 0.3 * static_cast<double>(k));
      h.pressed = touching;
      return h;
    }
    case HandScript::Kind::strokes: {
      const auto it = std::upper_bound(stroke_starts_s_.begin(), stroke_starts_s_.end(), t_s);
      const auto s = static_cast<std::size_t>(std::max<std::ptrdiff_t>(it - stroke_starts_s_.begin() - 1, 0));
      const auto& stroke = script_.strokes[s];
      std::size_t first_normal = 0;
      for (std::size_t i = 0; i < s; ++i) first_normal += script_.strokes[i].size();
      const double local = t_s - stroke_starts_s_[s];
      double along = (local - script_.approach_s) * script_.stroke_speed_in_s * mesh_per_inch;
      const bool before = local < script_.approach_s;
      std::size_t seg = 0;
      double f = 0;
      bool after = true;
      if (before) {
        after = false;
      } else {
        for (seg = 0; seg + 1 < stroke.size(); ++seg) {
          const double len = (stroke[seg + 1] - stroke[seg]).norm();
          if (along <= len) {
            f = len > 0 ? along / len : 0.0;
            after = false;
            break;
          }
          along -= len;
        }
      }
      Eigen::Vector3d point, normal;
      if (before) {
        point = stroke.front();
        normal = stroke_normals_[first_normal];
      } else if (after) {
        point = stroke.back();
        normal = stroke_normals_[first_normal + stroke.size() - 1];
      } else {
        point = (1 - f) * stroke[seg] + f * stroke[seg + 1];
        normal = ((1 - f) * stroke_normals_[first_normal + seg] + f * stroke_normals_[first_normal + seg + 1]).normalized();
      }
      const bool touching = !before && !after;
      h.tip = placement.apply(point + (touching ? 0.0 : script_.hover_in * mesh_per_inch) * normal);
      h.orientation = holding(placement.apply_direction(-normal), 0.0);
      h.pressed = touching;
      return h;
    }
    case HandScript::Kind::pivot: {
      const HandState rest = idle(0.0);
      // Swing around the divot through a cone whose opening and roll both vary, so every axis is exercised.
      const double opening = (20.0 + 15.0 * std::sin(2 * std::numbers::pi * t_s / 2.3)) * kRadiansPerDegree;
      const double around = 2 * std::numbers::pi * t_s / 1.7;
      const Eigen::Vector3d d = std::cos(opening) * Eigen::Vector3d::UnitZ() +
                                std::sin(opening) * (std::cos(around) * Eigen::Vector3d::UnitX() + std::sin(around) * Eigen::Vector3d::UnitY());
      h.tip = rest.tip;
      h.orientation = holding(d, 60.0 * kRadiansPerDegree * std::sin(2 * std::numbers::pi * t_s / 3.1));
      h.pressed = true;
      return h;
    }
  }
  return idle(t_s);
}

}  // namespace scanpaint::tracking

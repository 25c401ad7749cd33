#include "projector/projector_file.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "core/errors.h"
#include "io/byte_sink.h"
#include "io/mapped_file.h"

namespace scanpaint::projector {
namespace {

using nlohmann::json;

constexpr double kRigidTolerance = 1e-5;  // matrices typed with six decimals pass
constexpr double kMaxSize = 65536;

json projector_number_or_null(double value) { return std::isfinite(value) ? json(value) : json(nullptr); }

class ProjectorParser {
 public:
  ProjectorParser(const json& root, const std::filesystem::path& name) : root_(root), name_(name) {}

  [[noreturn]] void fail(std::string_view key, const std::string& message) const {
    throw IoError(name_, "key '" + std::string(key) + "': " + message);
  }
  const json& required(std::string_view key) const {
    const auto it = root_.find(key);
    if (it == root_.end()) throw IoError(name_, "missing key '" + std::string(key) + "'");
    return *it;
  }
  const json* optional(std::string_view key) const {
    const auto it = root_.find(key);
    return it == root_.end() || it->is_null() ? nullptr : &*it;
  }
  double number(std::string_view key, const json& value) const {
    if (value.is_null()) fail(key, "is null (not a number)");
    if (!value.is_number()) fail(key, "expected a number, found " + std::string(value.type_name()));
    const double x = value.get<double>();
    if (!std::isfinite(x)) fail(key, "is not finite");
    return x;
  }
  std::size_t count(std::string_view key, const json& value, double max) const {
    const double x = number(key, value);
    if (x < 0 || x != std::floor(x) || x > max) {
      fail(key, "expected a whole number from 0 to " + std::to_string(static_cast<long long>(max)));
    }
    return static_cast<std::size_t>(x);
  }
  //! rows × cols numbers, as rows of arrays or flat row-major.
  Eigen::MatrixXd matrix(std::string_view key, int rows, int cols) const {
    const json& value = required(key);
    Eigen::MatrixXd m(rows, cols);
    const std::string shape = std::to_string(rows) + " arrays of " + std::to_string(cols) + " numbers or " +
                              std::to_string(rows * cols) + " numbers";
    if (!value.is_array()) fail(key, "expected " + shape);
    if (value.size() == static_cast<std::size_t>(rows * cols)) {
      for (int i = 0; i < rows * cols; ++i) m(i / cols, i % cols) = number(key, value[static_cast<std::size_t>(i)]);
    } else if (value.size() == static_cast<std::size_t>(rows)) {
      for (int r = 0; r < rows; ++r) {
        const json& row = value[static_cast<std::size_t>(r)];
        if (!row.is_array() || row.size() != static_cast<std::size_t>(cols)) {
          fail(key, "row " + std::to_string(r) + " is not " + std::to_string(cols) + " numbers");
        }
        for (int c = 0; c < cols; ++c) m(r, c) = number(key, row[static_cast<std::size_t>(c)]);
      }
    } else {
      fail(key, "expected " + shape + ", found " + std::to_string(value.size()) + " entries");
    }
    return m;
  }

  ProjectorRecord parse() const {
    if (!root_.is_object()) throw IoError(name_, "expected a JSON object at the top level");
    ProjectorRecord record;
    ProjectorModel& m = record.model;
    const std::size_t width = count("width", required("width"), kMaxSize);
    const std::size_t height = count("height", required("height"), kMaxSize);
    if (width == 0) fail("width", "must be at least 1");
    if (height == 0) fail("height", "must be at least 1");
    m.width = static_cast<int>(width);
    m.height = static_cast<int>(height);

    const Eigen::MatrixXd K = matrix("K", 3, 3);
    if (K(0, 1) != 0) fail("K", "has skew (K[0][1] = " + std::to_string(K(0, 1)) + "); the model has none");
    if (K(1, 0) != 0 || K(2, 0) != 0 || K(2, 1) != 0 || K(2, 2) != 1) {
      fail("K", "expected [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]");
    }
    if (!(K(0, 0) > 0) || !(K(1, 1) > 0)) fail("K", "focal lengths must be positive");
    m.fx = K(0, 0);
    m.fy = K(1, 1);
    m.cx = K(0, 2);
    m.cy = K(1, 2);

    const json& distortion = required("distortion");
    if (!distortion.is_array() || distortion.size() != 5) fail("distortion", "expected 5 numbers [k1, k2, p1, p2, k3]");
    for (std::size_t i = 0; i < 5; ++i) m.distortion[i] = number("distortion", distortion[i]);

    const Eigen::MatrixXd T = matrix("projector_from_tracker", 4, 4);
    const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
    if (T(3, 0) != 0 || T(3, 1) != 0 || T(3, 2) != 0 || T(3, 3) != 1) {
      fail("projector_from_tracker", "the last row must be [0, 0, 0, 1]");
    }
    if (!((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() <= kRigidTolerance) ||
        !(R.determinant() > 0)) {
      fail("projector_from_tracker", "is not rigid (its 3×3 part must be a rotation: orthonormal, determinant +1)");
    }
    // The nearest rotation, so that six-decimal input does not leave a slightly scaled frame.
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
    m.projector_from_tracker = Eigen::Isometry3d::Identity();
    m.projector_from_tracker.linear() = svd.matrixU() * svd.matrixV().transpose();
    m.projector_from_tracker.translation() = T.topRightCorner<3, 1>();

    if (const json* v = optional("rms_px")) {
      record.rms_px = number("rms_px", *v);
      if (record.rms_px < 0) fail("rms_px", "is negative");
    }
    if (const json* v = optional("rms_mm")) {
      record.rms_mm = number("rms_mm", *v);
      if (record.rms_mm < 0) fail("rms_mm", "is negative");
    }
    if (const json* v = optional("tracker_units")) {
      if (!v->is_string()) fail("tracker_units", "expected a unit string (in, cm, mm, m, unknown)");
      try {
        record.tracker_units = parse_length_unit(v->get<std::string>());
      } catch (const InvalidInput& e) {
        fail("tracker_units", e.what());
      }
    }
    if (const json* v = optional("touches")) record.touches = count("touches", *v, 1e12);
    if (const json* v = optional("inliers")) record.inliers = count("inliers", *v, 1e12);
    if (record.inliers > record.touches) fail("inliers", "exceeds touches");
    if (const json* v = optional("warnings")) {
      if (!v->is_array()) fail("warnings", "expected an array of strings");
      for (const json& w : *v) {
        if (!w.is_string()) fail("warnings", "expected an array of strings");
        record.warnings.push_back(w.get<std::string>());
      }
    }
    return record;
  }

 private:
  const json& root_;
  const std::filesystem::path& name_;
};

}  // namespace

std::string projector_to_json(const ProjectorRecord& record) {
  const ProjectorModel& m = record.model;
  nlohmann::ordered_json root;
  root["width"] = m.width;
  root["height"] = m.height;
  root["K"] = {{m.fx, 0.0, m.cx}, {0.0, m.fy, m.cy}, {0.0, 0.0, 1.0}};
  root["distortion"] = m.distortion;
  const Eigen::Matrix4d T = m.projector_from_tracker.matrix();
  nlohmann::ordered_json rows = nlohmann::ordered_json::array();
  for (int r = 0; r < 4; ++r) rows.push_back({T(r, 0), T(r, 1), T(r, 2), T(r, 3)});
  root["projector_from_tracker"] = rows;
  root["rms_px"] = projector_number_or_null(record.rms_px);
  root["rms_mm"] = projector_number_or_null(record.rms_mm);
  root["tracker_units"] = std::string(to_string(record.tracker_units));
  root["touches"] = record.touches;
  root["inliers"] = record.inliers;
  root["warnings"] = record.warnings;
  return root.dump(2) + "\n";
}

void write_projector(const ProjectorRecord& record, const std::filesystem::path& path) {
  io::write_file_atomically(path, projector_to_json(record));
}

ProjectorRecord parse_projector_json(std::string_view text, const std::filesystem::path& name) {
  json root;
  try {
    root = json::parse(text.begin(), text.end());
  } catch (const json::parse_error& e) {
    const std::size_t end = std::min<std::size_t>(e.byte == 0 ? 0 : e.byte - 1, text.size());
    const auto line = 1 + static_cast<std::uint64_t>(
                              std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(end), '\n'));
    throw IoError(name, std::string("invalid JSON: ") + e.what(), FileLocation{line, std::nullopt});
  } catch (const json::exception& e) {
    throw IoError(name, std::string("invalid JSON: ") + e.what());
  }
  return ProjectorParser(root, name).parse();
}

ProjectorRecord read_projector(const std::filesystem::path& path) {
  const io::MappedFile file(path);
  const auto bytes = file.bytes();
  return parse_projector_json(std::string_view(bytes.data(), bytes.size()), path);
}

}  // namespace scanpaint::projector

#include "registration/registration_file.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/errors.h"
#include "core/mesh.h"
#include "support/temp_dir.h"

namespace scanpaint::registration {
namespace {

RegistrationRecord sample_record() {
  RegistrationRecord r;
  r.mesh_from_tracker.scale = 0.0254;
  r.mesh_from_tracker.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(1.1, Vec3d(1, -2, 0.5).normalized()));
  r.mesh_from_tracker.translation = Vec3d(0.1, -0.7, 1.25);
  r.rms = 0.0281;
  r.rms_mm = 0.71374;
  r.inlier_fraction = 0.98;
  r.iterations = 7;
  r.converged = true;
  r.method = "pairs+icp";
  r.timings_ms = {{"pairs", 0.012}, {"coarse", 0.0}, {"icp", 4.5}};
  r.tracker_units = LengthUnit::in;
  r.mesh_units = LengthUnit::m;
  r.confidence = 0.93;
  r.warnings = {"first", "second"};
  return r;
}

std::string with(const std::string& key, const nlohmann::json& value) {
  nlohmann::json j = nlohmann::json::parse(registration_to_json(sample_record()));
  if (value.is_discarded()) {
    j.erase(key);
  } else {
    j[key] = value;
  }
  return j.dump();
}

std::string without(const std::string& key) { return with(key, nlohmann::json(nlohmann::json::value_t::discarded)); }

void expect_error_naming(const std::string& text, const std::string& needle) {
  try {
    parse_registration_json(text, "REG.json");
    ADD_FAILURE() << "accepted; expected an error naming " << needle;
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("REG.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(RegistrationFile, RoundTripsEveryField) {
  const test::TempDir dir;
  const RegistrationRecord r = sample_record();
  write_registration(r, dir / "REG.json");
  const RegistrationRecord back = read_registration(dir / "REG.json");
  EXPECT_LT((back.mesh_from_tracker.matrix() - r.mesh_from_tracker.matrix()).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_EQ(back.rms, r.rms);
  EXPECT_EQ(back.rms_mm, r.rms_mm);
  EXPECT_EQ(back.inlier_fraction, r.inlier_fraction);
  EXPECT_EQ(back.iterations, r.iterations);
  EXPECT_EQ(back.converged, r.converged);
  EXPECT_EQ(back.method, r.method);
  EXPECT_EQ(back.timings_ms, r.timings_ms);
  EXPECT_EQ(back.tracker_units, r.tracker_units);
  EXPECT_EQ(back.mesh_units, r.mesh_units);
  EXPECT_EQ(back.confidence, r.confidence);
  EXPECT_EQ(back.warnings, r.warnings);
}

TEST(RegistrationFile, WritesTheDocumentedKeys) {
  const nlohmann::json j = nlohmann::json::parse(registration_to_json(sample_record()));
  for (const char* key : {"mesh_from_tracker", "scale", "rms", "rms_mm", "inlier_fraction", "iterations", "converged",
                          "method", "timings_ms", "tracker_units", "mesh_units", "confidence", "warnings"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  ASSERT_EQ(j["mesh_from_tracker"].size(), 4u);
  const Eigen::Matrix4d m = sample_record().mesh_from_tracker.matrix();
  for (int r = 0; r < 4; ++r) {
    ASSERT_EQ(j["mesh_from_tracker"][static_cast<std::size_t>(r)].size(), 4u);
    for (int c = 0; c < 4; ++c)
      EXPECT_EQ(j["mesh_from_tracker"][static_cast<std::size_t>(r)][static_cast<std::size_t>(c)].get<double>(),
                m(r, c));
  }
  EXPECT_DOUBLE_EQ(j["scale"].get<double>(), 0.0254);
  EXPECT_EQ(j["tracker_units"], "in");
  EXPECT_TRUE(j["timings_ms"].contains("icp"));
}

TEST(RegistrationFile, UnknownValuesAreNullAndReadBack) {
  RegistrationRecord r = sample_record();
  r.rms_mm = std::nan("");
  r.confidence.reset();
  r.mesh_units = LengthUnit::unknown;
  const std::string text = registration_to_json(r);
  const nlohmann::json j = nlohmann::json::parse(text);
  EXPECT_TRUE(j["rms_mm"].is_null());
  EXPECT_TRUE(j["confidence"].is_null());
  const RegistrationRecord back = parse_registration_json(text, "REG.json");
  EXPECT_TRUE(std::isnan(back.rms_mm));
  EXPECT_FALSE(back.confidence);
  EXPECT_EQ(back.mesh_units, LengthUnit::unknown);
}

TEST(RegistrationFile, AcceptsSixteenNumbersAndOptionalKeysMissing) {
  const Eigen::Matrix4d m = sample_record().mesh_from_tracker.matrix();
  nlohmann::json flat = nlohmann::json::array();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) flat.push_back(m(r, c));
  nlohmann::json j;
  j["mesh_from_tracker"] = flat;
  j["rms"] = 0.02;
  j["inlier_fraction"] = 1;
  j["iterations"] = 3;
  j["converged"] = false;
  j["method"] = "icp";
  const RegistrationRecord r = parse_registration_json(j.dump(), "REG.json");
  EXPECT_LT((r.mesh_from_tracker.matrix() - m).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_EQ(r.tracker_units, LengthUnit::in);
  EXPECT_TRUE(r.warnings.empty());
  EXPECT_TRUE(r.timings_ms.empty());
}

TEST(RegistrationFile, ErrorsNameTheFileAndTheKey) {
  expect_error_naming(without("mesh_from_tracker"), "missing key 'mesh_from_tracker'");
  expect_error_naming(with("mesh_from_tracker", nullptr), "mesh_from_tracker");
  expect_error_naming(with("rms", "small"), "rms");
  expect_error_naming(with("rms", -1.0), "rms");
  expect_error_naming(with("inlier_fraction", 1.5), "inlier_fraction");
  expect_error_naming(with("iterations", 2.5), "iterations");
  expect_error_naming(with("converged", 1), "converged");
  expect_error_naming(with("method", 3), "method");
  expect_error_naming(with("scale", 2.0), "scale");
  expect_error_naming(with("tracker_units", "furlong"), "tracker_units");
  expect_error_naming(with("mesh_units", 5), "mesh_units");
  expect_error_naming(with("confidence", 2.0), "confidence");
  expect_error_naming(with("warnings", nlohmann::json::array({1, 2})), "warnings");
  expect_error_naming(with("timings_ms", nlohmann::json{{"icp", "fast"}}), "timings_ms.icp");
  expect_error_naming(with("mesh_from_tracker", nlohmann::json::array({1, 2, 3})), "mesh_from_tracker");
  expect_error_naming(with("mesh_from_tracker", nlohmann::json{{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}}),
                      "mesh_from_tracker");
  // Shear, non-uniform scale, a reflection: not a similarity.
  expect_error_naming(
      with("mesh_from_tracker", nlohmann::json{{1, 0.3, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}}),
      "mesh_from_tracker");
  expect_error_naming(with("mesh_from_tracker", nlohmann::json{{2, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}}),
                      "not a similarity");
  expect_error_naming(
      with("mesh_from_tracker", nlohmann::json{{-1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}}), "reflection");
  expect_error_naming(with("mesh_from_tracker", nlohmann::json{{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 1, 1}}),
                      "last row");
  expect_error_naming("[1, 2, 3]", "object");
}

// A REG.json from another tool: the matrix and nothing else. It reads, the quality is unknown, and it
// round-trips (the unknown values are written as null and read back as unknown).
TEST(RegistrationFile, JustTheMatrixIsEnough) {
  const Similarity truth = sample_record().mesh_from_tracker;
  nlohmann::json j;
  const Eigen::Matrix4d m = truth.matrix();
  for (int r = 0; r < 4; ++r) j["mesh_from_tracker"].push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
  const RegistrationRecord r = parse_registration_json(j.dump(), "REG.json");
  EXPECT_LT((r.mesh_from_tracker.matrix() - m).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(r.mesh_from_tracker.scale, 0.0254, 1e-12);
  EXPECT_TRUE(std::isnan(r.rms));
  EXPECT_TRUE(std::isnan(r.rms_mm));
  EXPECT_TRUE(std::isnan(r.inlier_fraction));
  EXPECT_EQ(r.iterations, 0);
  EXPECT_FALSE(r.converged);
  EXPECT_EQ(r.method, "");
  EXPECT_FALSE(r.confidence);

  const RegistrationRecord back = parse_registration_json(registration_to_json(r), "again.json");
  EXPECT_LT((back.mesh_from_tracker.matrix() - m).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_TRUE(std::isnan(back.rms));
  EXPECT_TRUE(std::isnan(back.inlier_fraction));
  EXPECT_EQ(back.method, r.method);
}

TEST(RegistrationFile, EachQualityFieldIsOptional) {
  const RegistrationRecord full = sample_record();
  for (const char* key : {"rms", "rms_mm", "inlier_fraction", "iterations", "converged", "method", "scale",
                          "timings_ms", "tracker_units", "mesh_units", "confidence", "warnings"}) {
    for (const bool as_null : {false, true}) {
      const std::string text = as_null ? with(key, nullptr) : without(key);
      if (as_null && std::string(key) == "scale") continue;  // a null scale is a mistyped value
      if (as_null && (std::string(key) == "timings_ms" || std::string(key) == "tracker_units" ||
                      std::string(key) == "mesh_units" || std::string(key) == "warnings"))
        continue;  // these are typed containers and names: null is mistyped there
      RegistrationRecord r;
      ASSERT_NO_THROW(r = parse_registration_json(text, "REG.json")) << key << (as_null ? " null" : " missing");
      EXPECT_LT((r.mesh_from_tracker.matrix() - full.mesh_from_tracker.matrix()).cwiseAbs().maxCoeff(), 1e-12) << key;
    }
  }
  EXPECT_TRUE(std::isnan(parse_registration_json(without("rms"), "REG.json").rms));
  EXPECT_EQ(parse_registration_json(without("rms"), "REG.json").inlier_fraction, full.inlier_fraction);
  EXPECT_EQ(parse_registration_json(without("method"), "REG.json").method, "");
  EXPECT_EQ(parse_registration_json(without("iterations"), "REG.json").iterations, 0);
}

TEST(RegistrationFile, MalformedJsonNamesTheLine) {
  const std::string text = "{\n  \"rms\": 0.1,\n  \"method\": oops\n}\n";
  try {
    parse_registration_json(text, "REG.json");
    ADD_FAILURE() << "accepted malformed JSON";
  } catch (const IoError& e) {
    ASSERT_TRUE(e.where().line.has_value()) << e.what();
    EXPECT_EQ(*e.where().line, 3u) << e.what();
  }
  const test::TempDir dir;
  EXPECT_THROW(read_registration(dir / "missing.json"), IoError);
  std::ofstream(dir / "empty.json").close();
  EXPECT_THROW(read_registration(dir / "empty.json"), IoError);
}

TEST(RegistrationFile, WriteIsAtomicAndFailsCleanly) {
  const test::TempDir dir;
  EXPECT_THROW(write_registration(sample_record(), dir / "no-such-dir" / "REG.json"), IoError);
  write_registration(sample_record(), dir / "REG.json");
  std::size_t entries = 0;
  for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator(dir.path())) ++entries;
  EXPECT_EQ(entries, 1u) << "no temporary file left behind";
}

}  // namespace
}  // namespace scanpaint::registration

#include "paint/brush_file.h"

#include <gtest/gtest.h>

#include <fstream>

#include "core/errors.h"
#include "support/temp_dir.h"

namespace scanpaint::paint {
namespace {

Rgba8 color_of(const Brush& b) { return dynamic_cast<const SolidColor&>(*b.source).color(); }

std::string error_of(std::string_view text) {
  try {
    parse_brush_json(text, "BRUSH.json", 1.0f);
  } catch (const IoError& e) {
    return e.what();
  }
  return "";
}

TEST(BrushFile, EmptyObjectGivesTheDefaults) {
  const Brush b = parse_brush_json("{}", "BRUSH.json", 10.0f);
  EXPECT_EQ(b.shape.kind, BrushShapeKind::sphere);
  EXPECT_FLOAT_EQ(b.shape.radius, 0.2f);  // a fiftieth of the reference length
  EXPECT_FLOAT_EQ(b.shape.length, 0.4f);
  EXPECT_FLOAT_EQ(b.shape.height, 0.6f);
  EXPECT_FLOAT_EQ(b.shape.angle_deg, 30.0f);
  EXPECT_EQ(color_of(b), (Rgba8{255, 0, 0, 255}));
  EXPECT_EQ(b.filter.kind, FilterKind::over);
  EXPECT_FLOAT_EQ(b.filter.alpha, 0.5f);
  EXPECT_EQ(b.filter.falloff, Falloff::linear);
  EXPECT_EQ(b.fill, Fill::volume);
  EXPECT_EQ(b.occlusion, Occlusion::facing);
  EXPECT_FALSE(b.glue);
  EXPECT_NO_THROW(validate_brush(b));
}

TEST(BrushFile, EveryKey) {
  const Brush b = parse_brush_json(R"({"shape": "cone", "radius": 0.5, "length": 2, "angle_deg": 15.5,
      "height": 3, "color": [1, 2, 3, 4], "filter": "distance", "alpha": 0.25, "falloff": "proportional",
      "fill": "flood", "occlusion": "visible", "glue": true})",
                                   "b.json", 1.0f);
  EXPECT_EQ(b.shape.kind, BrushShapeKind::cone);
  EXPECT_FLOAT_EQ(b.shape.radius, 0.5f);
  EXPECT_FLOAT_EQ(b.shape.length, 2.0f);
  EXPECT_FLOAT_EQ(b.shape.angle_deg, 15.5f);
  EXPECT_FLOAT_EQ(b.shape.height, 3.0f);
  EXPECT_EQ(color_of(b), (Rgba8{1, 2, 3, 4}));
  EXPECT_EQ(b.filter.kind, FilterKind::distance);
  EXPECT_FLOAT_EQ(b.filter.alpha, 0.25f);
  EXPECT_EQ(b.filter.falloff, Falloff::proportional);
  EXPECT_EQ(b.fill, Fill::flood);
  EXPECT_EQ(b.occlusion, Occlusion::visible);
  EXPECT_TRUE(b.glue);
  // Sizes given in the file need no reference length; three colour components mean opaque.
  const Brush c = parse_brush_json(R"({"shape": "cylinder", "radius": 1, "length": 4, "color": [9, 8, 7]})", "c", 0.0f);
  EXPECT_FLOAT_EQ(c.shape.length, 4.0f);
  EXPECT_EQ(color_of(c), (Rgba8{9, 8, 7, 255}));
}

TEST(BrushFile, RoundTripsThroughJson) {
  Brush b = parse_brush_json(R"({"shape": "cylinder", "radius": 0.125, "color": [10, 20, 30, 40],
      "filter": "blend", "alpha": 0.75, "occlusion": "none", "fill": "flood", "glue": true})",
                             "b", 1.0f);
  const Brush again = parse_brush_json(brush_to_json(b), "again", 1.0f);
  EXPECT_EQ(again.shape.kind, b.shape.kind);
  EXPECT_EQ(again.shape.radius, b.shape.radius);
  EXPECT_EQ(again.shape.length, b.shape.length);
  EXPECT_EQ(again.filter.alpha, b.filter.alpha);
  EXPECT_EQ(again.fill, b.fill);
  EXPECT_EQ(again.occlusion, b.occlusion);
  EXPECT_EQ(again.glue, b.glue);
  EXPECT_EQ(color_of(again), color_of(b));
  b.channels.specular = true;
  EXPECT_THROW(brush_to_json(b), InvalidInput);
}

TEST(BrushFile, ErrorsNameTheKey) {
  EXPECT_NE(error_of(R"({"radius": -1})").find("\"radius\""), std::string::npos);
  EXPECT_NE(error_of(R"({"radius": "big"})").find("\"radius\""), std::string::npos);
  EXPECT_NE(error_of(R"({"length": 0})").find("\"length\""), std::string::npos);
  EXPECT_NE(error_of(R"({"height": true})").find("\"height\""), std::string::npos);
  EXPECT_NE(error_of(R"({"angle_deg": 90})").find("\"angle_deg\""), std::string::npos);
  EXPECT_NE(error_of(R"({"shape": "cube"})").find("\"shape\""), std::string::npos);
  EXPECT_NE(error_of(R"({"shape": "cube"})").find("sphere, cylinder, cone"), std::string::npos);
  EXPECT_NE(error_of(R"({"color": [1, 2]})").find("\"color\""), std::string::npos);
  EXPECT_NE(error_of(R"({"color": [1, 2, 300]})").find("\"color\""), std::string::npos);
  EXPECT_NE(error_of(R"({"color": [1, 2, 0.5]})").find("\"color\""), std::string::npos);
  EXPECT_NE(error_of(R"({"filter": "multiply"})").find("\"filter\""), std::string::npos);
  EXPECT_NE(error_of(R"({"alpha": 1.5})").find("\"alpha\""), std::string::npos);
  EXPECT_NE(error_of(R"({"falloff": "cubic"})").find("\"falloff\""), std::string::npos);
  EXPECT_NE(error_of(R"({"fill": "scanline"})").find("\"fill\""), std::string::npos);
  EXPECT_NE(error_of(R"({"occlusion": 1})").find("\"occlusion\""), std::string::npos);
  EXPECT_NE(error_of(R"({"glue": "yes"})").find("\"glue\""), std::string::npos);
  EXPECT_NE(error_of(R"({"texture": "orchid.png"})").find("\"texture\""), std::string::npos);
  EXPECT_NE(error_of(R"({"texture": "orchid.png"})").find("unknown key"), std::string::npos);
  EXPECT_NE(error_of(R"({"radius": 1e39})").find("\"radius\""), std::string::npos);
  EXPECT_NE(error_of("[1, 2]").find("object"), std::string::npos);
  for (const std::string& e : {error_of(R"({"radius": -1})"), error_of("[]")})
    EXPECT_NE(e.find("BRUSH.json"), std::string::npos) << e;
}

TEST(BrushFile, MalformedJsonGivesTheLine) {
  try {
    parse_brush_json("{\n  \"radius\": 1,\n  \"shape\" \"cone\"\n}", "broken.json", 1.0f);
    FAIL();
  } catch (const IoError& e) {
    ASSERT_TRUE(e.where().line);
    EXPECT_EQ(*e.where().line, 3u);
    EXPECT_NE(std::string(e.what()).find("broken.json"), std::string::npos);
  }
}

TEST(BrushFile, DefaultSizesNeedAReferenceLength) {
  EXPECT_THROW(parse_brush_json("{}", "b", 0.0f), InvalidInput);
  EXPECT_THROW(parse_brush_json(R"({"shape": "cone", "radius": 1})", "b", -1.0f), InvalidInput);
}

TEST(BrushFile, ReadsFiles) {
  scanpaint::test::TempDir dir;
  {
    std::ofstream out(dir / "BRUSH.json");
    out << R"({"radius": 0.01, "occlusion": "none"})";
  }
  const Brush b = read_brush_file(dir / "BRUSH.json", 1.0f);
  EXPECT_FLOAT_EQ(b.shape.radius, 0.01f);
  EXPECT_EQ(b.occlusion, Occlusion::none);
  EXPECT_THROW(read_brush_file(dir / "missing.json", 1.0f), IoError);
}

TEST(BrushFile, DisplaceAndRefine) {
  Brush b = parse_brush_json(
      R"({"displace": {"amount": 0.25, "direction": "push", "max_edge_length": 0.5}, "refine": true})", "b", 1.0f);
  ASSERT_TRUE(b.displace.has_value());
  EXPECT_EQ(b.displace->amount, 0.25f);
  EXPECT_EQ(b.displace->sign, -1);
  EXPECT_EQ(b.displace->max_edge_length, 0.5f);
  EXPECT_TRUE(b.refine);
  const Brush again = parse_brush_json(brush_to_json(b), "again", 1.0f);
  ASSERT_TRUE(again.displace.has_value());
  EXPECT_EQ(again.displace->amount, 0.25f);
  EXPECT_EQ(again.displace->sign, -1);
  EXPECT_EQ(again.displace->max_edge_length, 0.5f);
  EXPECT_TRUE(again.refine);
  const Brush pull = parse_brush_json(R"({"displace": {"amount": 1, "max_edge_length": 2}})", "b", 1.0f);
  EXPECT_EQ(pull.displace->sign, 1);
  EXPECT_FALSE(pull.refine);
  EXPECT_FALSE(parse_brush_json(brush_to_json(Brush{}), "plain", 1.0f).displace.has_value());

  EXPECT_NE(error_of(R"({"displace": 1})").find("\"displace\""), std::string::npos);
  EXPECT_NE(error_of(R"({"displace": {"max_edge_length": 1}})").find("\"displace.amount\""), std::string::npos);
  EXPECT_NE(error_of(R"({"displace": {"amount": 1}})").find("\"displace.max_edge_length\""), std::string::npos);
  EXPECT_NE(error_of(R"({"displace": {"amount": -1, "max_edge_length": 1}})").find("\"displace.amount\""),
            std::string::npos);
  EXPECT_NE(error_of(R"({"displace": {"amount": 1, "max_edge_length": 1, "direction": "up"}})")
                .find("\"displace.direction\""),
            std::string::npos);
  EXPECT_NE(error_of(R"({"displace": {"amount": 1, "max_edge_length": 1, "speed": 2}})").find("\"displace.speed\""),
            std::string::npos);
  EXPECT_NE(error_of(R"({"refine": 1})").find("\"refine\""), std::string::npos);
}

}  // namespace
}  // namespace scanpaint::paint

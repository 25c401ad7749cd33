#include "paint/brush_file.h"

#include <gtest/gtest.h>
#include <stb_image_write.h>

#include <fstream>
#include <vector>

#include "core/errors.h"
#include "io/volume_file.h"
#include "paint/image_texture.h"
#include "paint/solid_texture.h"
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
  EXPECT_EQ(again.channels, b.channels);
  b.channels = {false, false, false};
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
  EXPECT_NE(error_of(R"({"texture": "orchid.png"})").find("must be an object"), std::string::npos);
  EXPECT_NE(error_of(R"({"textures": {}})").find("unknown key"), std::string::npos);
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
// Texture and channel keys: their files live in a temporary directory beside the brush.
class BrushFileTextures : public ::testing::Test {
 protected:
  void SetUp() override {
    io::RgbaVolume v;
    v.nx = 2;
    v.ny = v.nz = 1;
    v.voxels = {{10, 20, 30, 255}, {200, 100, 0, 255}};
    io::write_volume_file(v, dir / "stone.vol");
    // A 2 x 1 PNG: red, then half-transparent blue.
    const std::uint8_t pixels[] = {255, 0, 0, 255, 0, 0, 255, 128};
    std::vector<char> png;
    stbi_write_png_to_func(
        [](void* context, void* data, int size) {
          auto* out = static_cast<std::vector<char>*>(context);
          out->insert(out->end(), static_cast<char*>(data), static_cast<char*>(data) + size);
        },
        &png, 2, 1, 4, pixels, 8);
    write_file("orchid.png", std::string(png.begin(), png.end()));
  }
  void write_file(const std::string& file, const std::string& text) {
    std::ofstream(dir / file, std::ios::binary) << text;
  }
  Brush read(const std::string& json) {
    write_file("BRUSH.json", json);
    return read_brush_file(dir / "BRUSH.json", 1.0f);
  }
  std::string error(const std::string& json) {
    try {
      read(json);
    } catch (const IoError& e) {
      return e.what();
    }
    return "no error";
  }
  scanpaint::test::TempDir dir;
};

TEST_F(BrushFileTextures, SolidTextureKeys) {
  const Brush b = read(R"({"texture": {"kind": "checker", "scale": 0.25, "offset": [1, 2, 3.5],
      "colors": [[1, 2, 3, 4], [5, 6, 7]], "seed": 4000000000}, "radius": 1})");
  const auto& t = dynamic_cast<const SolidTexture&>(*b.source);
  EXPECT_EQ(t.options().pattern, SolidPattern::checker);
  EXPECT_EQ(t.options().scale, 0.25f);
  EXPECT_EQ(t.options().offset, Vec3f(1, 2, 3.5f));
  EXPECT_EQ(t.options().colors[0], (Rgba8{1, 2, 3, 4}));
  EXPECT_EQ(t.options().colors[1], (Rgba8{5, 6, 7, 255}));
  EXPECT_EQ(t.options().seed, 4000000000u);
  for (const auto& [kind, pattern] : {std::pair{"noise", SolidPattern::value_noise},
                                      {"perlin", SolidPattern::perlin},
                                      {"marble", SolidPattern::marble}}) {
    const Brush c = read(std::string(R"({"texture": {"kind": ")") + kind + R"(", "scale": 2}})");
    const auto& s = dynamic_cast<const SolidTexture&>(*c.source);
    EXPECT_EQ(s.options().pattern, pattern);
    EXPECT_EQ(s.options().offset, Vec3f::Zero());  // defaults
    EXPECT_EQ(s.options().colors[1], (Rgba8{255, 255, 255, 255}));
    EXPECT_EQ(s.options().seed, 0u);
    EXPECT_EQ(c.channels, Channels{});
  }
}

TEST_F(BrushFileTextures, VolumeAndImageResolveAgainstTheBrushDirectory) {
  const Brush v = read(R"({"texture": {"kind": "volume", "path": "stone.vol", "scale": 0.5, "offset": [1, 0, 0],
      "wrap": "tile"}})");
  const auto& volume = dynamic_cast<const VolumeTexture&>(*v.source);
  EXPECT_EQ(volume.options().path, std::filesystem::absolute(dir / "stone.vol"));
  EXPECT_EQ(volume.options().wrap, TextureWrap::tile);
  EXPECT_EQ(volume.color_at(0, {1.5f, 0, 0}), (Rgba8{200, 100, 0, 255}));  // voxel 1
  EXPECT_EQ(volume.color_at(0, {2.5f, 0, 0}), (Rgba8{200, 100, 0, 255}));  // voxel 1 of the next tile

  const Brush i = read(R"({"texture": {"kind": "image", "path": "orchid.png",
      "plane": {"origin": [0, 0, 5], "rotation": [0.5, 0.5, 0.5, 0.5], "width": 2, "height": 1}}})");
  const auto& image = dynamic_cast<const ImageTexture&>(*i.source);
  EXPECT_EQ(image.options().wrap, TextureWrap::clamp);
  EXPECT_EQ(image.image().width, 2);
  // That rotation takes x to y and y to z: the image's right is +y, its up +z.
  EXPECT_EQ(image.color_at(0, {7, -0.5f, 5}), (Rgba8{255, 0, 0, 255}));
  EXPECT_EQ(image.color_at(0, {-3, 0.5f, 5}), (Rgba8{0, 0, 255, 128}));
  EXPECT_EQ(image.color_at(0, {0, 1.5f, 5}).a, 0);

  // The plane from a normal and an up vector (made perpendicular): right = up × normal.
  const Brush n = read(R"({"texture": {"kind": "image", "path": "orchid.png", "wrap": "tile",
      "plane": {"normal": [0, 0, -2], "up": [0, 1, 1], "width": 2, "height": 1}}})");
  const Eigen::Matrix3f r =
      dynamic_cast<const ImageTexture&>(*n.source).options().plane.rotation.normalized().toRotationMatrix();
  EXPECT_TRUE(r.col(2).isApprox(Vec3f(0, 0, -1), 1e-6f));
  EXPECT_TRUE(r.col(1).isApprox(Vec3f(0, 1, 0), 1e-6f));
  EXPECT_TRUE(r.col(0).isApprox(Vec3f(-1, 0, 0), 1e-6f));
  // A normal alone: the shortest turn from +z.
  const Brush z = read(R"({"texture": {"kind": "image", "path": "orchid.png",
      "plane": {"normal": [1, 0, 0], "width": 2, "height": 1}}})");
  EXPECT_TRUE((dynamic_cast<const ImageTexture&>(*z.source).options().plane.rotation * Vec3f::UnitZ())
                  .isApprox(Vec3f::UnitX(), 1e-6f));
}

TEST_F(BrushFileTextures, ChannelKey) {
  EXPECT_EQ(read(R"({"channel": "shininess", "radius": 1})").channels, (Channels{false, false, true}));
  EXPECT_EQ(read(R"({"channel": "specular"})").channels, (Channels{false, true, false}));
  EXPECT_EQ(read(R"({"channel": ["color", "specular"]})").channels, (Channels{true, true, false}));
  EXPECT_EQ(read(R"({"channel": ["shininess", "color", "specular"]})").channels, (Channels{true, true, true}));
  EXPECT_EQ(read(R"({"channel": "color"})").channels, Channels{});
  for (const char* bad : {R"("glow")", "[]", R"(["color", "color"])", "3", R"(["specular", 1])", "{}"}) {
    const std::string e = error(std::string(R"({"channel": )") + bad + "}");
    EXPECT_NE(e.find("BRUSH.json"), std::string::npos) << e;
    EXPECT_NE(e.find("\"channel\""), std::string::npos) << e;
  }
}

TEST_F(BrushFileTextures, EveryExpressibleBrushRoundTrips) {
  const std::vector<std::string> brushes = {
      R"({"color": [1, 2, 3, 4], "channel": ["specular", "shininess"]})",
      R"({"texture": {"kind": "checker", "scale": 0.1, "offset": [0.1, -0.2, 0.3],
          "colors": [[0, 10, 20, 30], [40, 50, 60, 70]]}, "channel": "shininess"})",
      R"({"texture": {"kind": "noise", "scale": 3, "seed": 17}})",
      R"({"texture": {"kind": "perlin", "scale": 0.7}, "channel": ["color", "specular"]})",
      R"({"texture": {"kind": "marble", "scale": 1e-3, "offset": [1e3, 0, 0]}})",
      R"({"texture": {"kind": "volume", "path": "stone.vol", "scale": 0.3, "wrap": "tile"}})",
      R"({"texture": {"kind": "image", "path": "orchid.png", "wrap": "clamp",
          "plane": {"origin": [0.1, 0.2, 0.3], "normal": [1, 2, 3], "up": [0, 0.1, 1], "width": 0.3, "height": 0.2}}})",
      R"({"texture": {"kind": "image", "path": "orchid.png",
          "plane": {"rotation": [0.3, 0.1, 0.2, 0.9], "width": 7, "height": 0.01}}})"};
  for (const std::string& json : brushes) {
    const Brush b = read(json);
    const std::string text = brush_to_json(b);
    // Written anywhere (the paths are absolute), it reads back to the same brush.
    const Brush again = parse_brush_json(text, "/elsewhere/copy.json", 1.0f);
    EXPECT_EQ(brush_to_json(again), text) << json;
    EXPECT_EQ(again.channels, b.channels);
    EXPECT_EQ(again.source->detail_length(), b.source->detail_length());
    for (const Vec3f& p : {Vec3f(0, 0, 0), Vec3f(0.1f, -0.05f, 0.2f), Vec3f(-0.3f, 0.31f, 0.07f)})
      EXPECT_EQ(again.source->color_at(0, p), b.source->color_at(0, p)) << json;
    // Relative to the brush's own directory, it reads back from there to the same brush.
    const std::string relative = brush_to_json(b, dir.path());
    EXPECT_EQ(relative.find(dir.path().string()), std::string::npos) << relative;
    write_file("copy.json", relative);
    EXPECT_EQ(brush_to_json(read_brush_file(dir / "copy.json", 1.0f)), text);
  }
  // A texture made in code without a file has no BRUSH.json form.
  Brush b;
  b.source = std::make_shared<VolumeTexture>(std::make_shared<io::RgbaVolume>(io::read_volume_file(dir / "stone.vol")),
                                             VolumeTextureOptions{});
  EXPECT_THROW(brush_to_json(b), InvalidInput);
}

TEST_F(BrushFileTextures, ErrorsNameTheFileAndTheKey) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {R"({"texture": {"scale": 1}})", "\"texture.kind\""},
      {R"({"texture": {"kind": "wood", "scale": 1}})", "\"texture.kind\""},
      {R"({"texture": {"kind": "checker"}})", "\"texture.scale\""},
      {R"({"texture": {"kind": "checker", "scale": 0}})", "\"texture.scale\""},
      {R"({"texture": {"kind": "checker", "scale": "big"}})", "\"texture.scale\""},
      {R"({"texture": {"kind": "checker", "scale": 1, "offset": [1, 2]}})", "\"texture.offset\""},
      {R"({"texture": {"kind": "checker", "scale": 1, "colors": [[1, 2, 3]]}})", "\"texture.colors\""},
      {R"({"texture": {"kind": "checker", "scale": 1, "colors": [[1, 2, 3], [1, 2, 256]]}})", "\"texture.colors\""},
      {R"({"texture": {"kind": "noise", "scale": 1, "seed": -1}})", "\"texture.seed\""},
      {R"({"texture": {"kind": "noise", "scale": 1, "seed": 1.5}})", "\"texture.seed\""},
      {R"({"texture": {"kind": "checker", "scale": 1, "path": "stone.vol"}})", "\"texture.path\""},
      {R"({"texture": {"kind": "checker", "scale": 1, "colour": [1, 2, 3]}})", "\"texture.colour\""},
      {R"({"texture": {"kind": "checker", "scale": 1}, "color": [1, 2, 3]})", "\"color\""},
      {R"({"texture": {"kind": "volume", "scale": 1}})", "\"texture.path\""},
      {R"({"texture": {"kind": "volume", "path": "stone.vol"}})", "\"texture.scale\""},
      {R"({"texture": {"kind": "volume", "path": "stone.vol", "scale": 1, "wrap": "mirror"}})", "\"texture.wrap\""},
      {R"({"texture": {"kind": "volume", "path": 7, "scale": 1}})", "\"texture.path\""},
      {R"({"texture": {"kind": "volume", "path": "", "scale": 1}})", "\"texture.path\""},
      {R"({"texture": {"kind": "image", "path": "orchid.png"}})", "\"texture.plane\""},
      {R"({"texture": {"kind": "image", "path": "orchid.png", "plane": []}})", "\"texture.plane\""},
      {R"({"texture": {"kind": "image", "path": "orchid.png", "plane": {"width": 1}}})", "\"texture.plane.height\""},
      {R"({"texture": {"kind": "image", "path": "orchid.png", "plane": {"width": 1, "height": -1}}})",
       "\"texture.plane.height\""},
      {R"({"texture": {"kind": "image", "path": "orchid.png", "plane": {"width": 1, "height": 1, "size": 2}}})",
       "\"texture.plane.size\""},
      {R"({"texture": {"kind": "image", "path": "orchid.png",
           "plane": {"width": 1, "height": 1, "rotation": [0, 0, 0, 0]}}})",
       "\"texture.plane.rotation\""},
      {R"({"texture": {"kind": "image", "path": "orchid.png",
           "plane": {"width": 1, "height": 1, "rotation": [1e30, 1e30, 0, 0]}}})",
       "\"texture.plane.rotation\""},
      {R"({"texture": {"kind": "image", "path": "orchid.png",
           "plane": {"width": 1, "height": 1, "rotation": [1, 0, 0, 0], "normal": [0, 0, 1]}}})",
       "\"texture.plane.rotation\""},
      {R"({"texture": {"kind": "image", "path": "orchid.png", "plane": {"width": 1, "height": 1, "normal": [0, 0, 0]}}})",
       "\"texture.plane.normal\""},
      {R"({"texture": {"kind": "image", "path": "orchid.png",
           "plane": {"width": 1, "height": 1, "normal": [0, 0, 1], "up": [0, 0, -3]}}})",
       "\"texture.plane.up\""},
      {R"({"texture": {"kind": "image", "path": "orchid.png", "plane": {"width": 1, "height": 1, "up": [0, 1, 0]}}})",
       "\"texture.plane.up\""},
  };
  for (const auto& [json, key] : cases) {
    const std::string e = error(json);
    EXPECT_NE(e.find("BRUSH.json"), std::string::npos) << json << " → " << e;
    EXPECT_NE(e.find(key), std::string::npos) << json << " → " << e;
  }
}

TEST_F(BrushFileTextures, UnreadableTextureFilesAreReportedWithTheirOwnError) {
  write_file("garbled.png", "this is not a PNG");
  write_file("short.vol", "SCANPAINT_VOLUME 1 2 2 2 rgba8\n1234");
  std::filesystem::create_directory(dir / "folder.png");
  const auto check = [&](const std::string& json, std::initializer_list<std::string> fragments) {
    const std::string e = error(json);
    for (const std::string& f : fragments) EXPECT_NE(e.find(f), std::string::npos) << json << " → " << e;
  };
  const std::string plane = R"(, "plane": {"width": 1, "height": 1}}})";
  check(R"({"texture": {"kind": "image", "path": "missing.png")" + plane,
        {"BRUSH.json", "\"texture.path\"", "missing.png", "not a readable regular file"});
  check(R"({"texture": {"kind": "image", "path": "folder.png")" + plane, {"\"texture.path\"", "folder.png"});
  check(R"({"texture": {"kind": "image", "path": "garbled.png")" + plane,
        {"BRUSH.json", "\"texture.path\"", "garbled.png", "cannot decode image"});
  check(R"({"texture": {"kind": "image", "path": "stone.vol")" + plane, {"stone.vol", "cannot decode image"});
  check(R"({"texture": {"kind": "volume", "path": "short.vol", "scale": 1}})",
        {"BRUSH.json", "\"texture.path\"", "short.vol", "truncated"});
  check(R"({"texture": {"kind": "volume", "path": "orchid.png", "scale": 1}})", {"orchid.png", "not a volume file"});
  check(R"({"texture": {"kind": "volume", "path": "/dev/null", "scale": 1}})",
        {"/dev/null", "not a readable regular file"});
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

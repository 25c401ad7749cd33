#include "app/input_script.h"

#include <gtest/gtest.h>

#include "core/errors.h"

namespace scanpaint::app {
namespace {

using Kind = ScriptCommand::Kind;

TEST(InputScript, ParsesEveryCommand) {
  const auto c = parse_input_script(
      "# a comment\n"
      "\n"
      "wait 3\n"
      "move 10 20.5\n"
      "press right 1 2 shift ctrl\n"
      "release right 1 2\n"
      "key z ctrl shift\n"
      "key ]\n"
      "scroll -1.5\n"
      "screenshot a.png\n"
      "screenshot-ui b.png\n"
      "save out.ply\n"
      "quit\n",
      "s.txt");
  ASSERT_EQ(c.size(), 11u);
  EXPECT_EQ(c[0].kind, Kind::wait);
  EXPECT_EQ(c[0].frames, 3);
  EXPECT_EQ(c[1].kind, Kind::move);
  EXPECT_FLOAT_EQ(c[1].y, 20.5f);
  EXPECT_EQ(c[2].kind, Kind::press);
  EXPECT_EQ(c[2].button, MouseButton::right);
  EXPECT_EQ(c[2].modifiers, modifier::kShift | modifier::kControl);
  EXPECT_EQ(c[3].kind, Kind::release);
  EXPECT_EQ(c[4].key, Key::z);
  EXPECT_EQ(c[5].key, Key::right_bracket);
  EXPECT_FLOAT_EQ(c[6].steps, -1.5f);
  EXPECT_EQ(c[7].path, "a.png");
  EXPECT_EQ(c[8].kind, Kind::screenshot_ui);
  EXPECT_EQ(c[9].kind, Kind::save);
  EXPECT_EQ(c[10].kind, Kind::quit);
}

TEST(InputScript, DragExpandsIntoPressMovesRelease) {
  const auto c = parse_input_script("drag 0 0 10 20 4\n", "s.txt");
  ASSERT_EQ(c.size(), 7u);
  EXPECT_EQ(c[0].kind, Kind::move);
  EXPECT_EQ(c[1].kind, Kind::press);
  for (int i = 1; i <= 4; ++i) {
    EXPECT_EQ(c[1 + i].kind, Kind::move);
    EXPECT_FLOAT_EQ(c[1 + i].x, 2.5f * i);
    EXPECT_FLOAT_EQ(c[1 + i].y, 5.0f * i);
  }
  EXPECT_EQ(c[6].kind, Kind::release);
}

TEST(InputScript, ErrorsNameFileAndLine) {
  for (const char* bad : {"jump 1 2", "move 1", "move a b", "press up 1 2", "key q", "press left 1 2 meta",
                          "wait -1", "drag 0 0 1 1 0", "quit now"}) {
    try {
      parse_input_script(std::string("wait 1\n") + bad + "\n", "s.txt");
      ADD_FAILURE() << "accepted: " << bad;
    } catch (const IoError& e) {
      EXPECT_EQ(e.where().line, 2u) << bad;
      EXPECT_NE(std::string(e.what()).find("s.txt"), std::string::npos);
    }
  }
  EXPECT_THROW(read_input_script("/nonexistent/script.txt"), IoError);
}

}  // namespace
}  // namespace scanpaint::app

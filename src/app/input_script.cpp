#include "app/input_script.h"

#include <charconv>
#include <fstream>
#include <iterator>
#include <sstream>

#include "app/painter.h"
#include "core/errors.h"

namespace scanpaint::app {

namespace {

struct LineReader {
  const std::filesystem::path& name;
  std::uint64_t line;
  std::vector<std::string> words;
  std::size_t next = 1;

  [[noreturn]] void fail(const std::string& message) const { throw IoError(name, message, {line, std::nullopt}); }
  bool more() const { return next < words.size(); }
  const std::string& word(const char* what) {
    if (!more()) fail(std::string("missing ") + what + " after '" + words[0] + "'");
    return words[next++];
  }
  float number(const char* what) {
    const std::string& w = word(what);
    float value = 0;
    const auto [end, ec] = std::from_chars(w.data(), w.data() + w.size(), value);
    if (ec != std::errc() || end != w.data() + w.size())
      fail(std::string("'") + w + "' is not a number (" + what + ")");
    return value;
  }
  int integer(const char* what) {
    const std::string& w = word(what);
    int value = 0;
    const auto [end, ec] = std::from_chars(w.data(), w.data() + w.size(), value);
    if (ec != std::errc() || end != w.data() + w.size() || value < 0)
      fail(std::string("'") + w + "' is not a non-negative integer (" + what + ")");
    return value;
  }
  MouseButton button() {
    const std::string& w = word("button");
    if (w == "left") return MouseButton::left;
    if (w == "right") return MouseButton::right;
    if (w == "middle") return MouseButton::middle;
    fail("unknown button '" + w + "' (left, right, middle)");
  }
  int modifiers() {
    int m = 0;
    while (more()) {
      const std::string& w = words[next++];
      if (w == "shift") {
        m |= modifier::kShift;
      } else if (w == "ctrl") {
        m |= modifier::kControl;
      } else if (w == "alt") {
        m |= modifier::kAlt;
      } else {
        fail("unknown modifier '" + w + "' (shift, ctrl, alt)");
      }
    }
    return m;
  }
  void end() const {
    if (more()) fail("unexpected '" + words[next] + "' after '" + words[0] + "'");
  }
};

Key parse_key(LineReader& r) {
  const std::string& w = r.word("key");
  if (w == "z") return Key::z;
  if (w == "y") return Key::y;
  if (w == "s") return Key::s;
  if (w == "o") return Key::o;
  if (w == "w") return Key::w;
  if (w == "f") return Key::f;
  if (w == "p") return Key::p;
  if (w == "[") return Key::left_bracket;
  if (w == "]") return Key::right_bracket;
  if (w == "escape") return Key::escape;
  r.fail("unknown key '" + w + "'");
}

}  // namespace

std::vector<ScriptCommand> parse_input_script(std::string_view text, const std::filesystem::path& name) {
  std::vector<ScriptCommand> commands;
  std::istringstream in{std::string(text)};
  std::string line_text;
  std::uint64_t line_number = 0;
  using Kind = ScriptCommand::Kind;
  while (std::getline(in, line_text)) {
    ++line_number;
    LineReader r{name, line_number, {}};
    std::istringstream words(line_text);
    for (std::string w; words >> w;) r.words.push_back(w);
    if (r.words.empty() || r.words[0][0] == '#') continue;
    const std::string& verb = r.words[0];
    ScriptCommand c;
    if (verb == "wait") {
      c.kind = Kind::wait;
      c.frames = r.integer("frame count");
    } else if (verb == "move") {
      c.kind = Kind::move;
      c.x = r.number("x");
      c.y = r.number("y");
    } else if (verb == "press" || verb == "release") {
      c.kind = verb == "press" ? Kind::press : Kind::release;
      c.button = r.button();
      c.x = r.number("x");
      c.y = r.number("y");
      c.modifiers = r.modifiers();
    } else if (verb == "drag") {
      const float x0 = r.number("x0"), y0 = r.number("y0"), x1 = r.number("x1"), y1 = r.number("y1");
      const int steps = r.integer("steps");
      if (steps < 1) r.fail("a drag needs at least one step");
      r.end();
      auto mouse = [](Kind kind, float x, float y) {
        ScriptCommand m;
        m.kind = kind;
        m.x = x;
        m.y = y;
        return m;
      };
      commands.push_back(mouse(Kind::move, x0, y0));
      commands.push_back(mouse(Kind::press, x0, y0));
      for (int i = 1; i <= steps; ++i) {
        const float s = static_cast<float>(i) / static_cast<float>(steps);
        commands.push_back(mouse(Kind::move, x0 + s * (x1 - x0), y0 + s * (y1 - y0)));
      }
      commands.push_back(mouse(Kind::release, x1, y1));
      continue;
    } else if (verb == "tracker") {
      c.kind = Kind::tracker;
      c.x = r.number("x");
      c.y = r.number("y");
      const std::string& button = r.word("down or up");
      if (button != "down" && button != "up") r.fail("expected down or up, not '" + button + "'");
      c.pressed = button == "down";
    } else if (verb == "tracker_drag") {
      const float x0 = r.number("x0"), y0 = r.number("y0"), x1 = r.number("x1"), y1 = r.number("y1");
      const int steps = r.integer("steps");
      if (steps < 1) r.fail("a tracker_drag needs at least one step");
      r.end();
      auto sample = [](float x, float y, bool pressed) {
        ScriptCommand t;
        t.kind = Kind::tracker;
        t.x = x;
        t.y = y;
        t.pressed = pressed;
        return t;
      };
      for (int i = 0; i <= steps; ++i) {
        const float s = static_cast<float>(i) / static_cast<float>(steps);
        commands.push_back(sample(x0 + s * (x1 - x0), y0 + s * (y1 - y0), true));
      }
      commands.push_back(sample(x1, y1, false));
      continue;
    } else if (verb == "registration") {
      c.kind = Kind::registration;
      const std::string& what = r.word("identity or a REG.json path");
      if (what != "identity") c.path = what;
    } else if (verb == "key") {
      c.kind = Kind::key;
      c.key = parse_key(r);
      c.modifiers = r.modifiers();
    } else if (verb == "scroll") {
      c.kind = Kind::scroll;
      c.steps = r.number("steps");
    } else if (verb == "screenshot" || verb == "screenshot-ui" || verb == "save" || verb == "stats") {
      c.kind = verb == "save"         ? Kind::save
               : verb == "stats"      ? Kind::stats
               : verb == "screenshot" ? Kind::screenshot
                                      : Kind::screenshot_ui;
      c.path = r.word("path");
    } else if (verb == "quit") {
      c.kind = Kind::quit;
    } else {
      r.fail("unknown command '" + verb + "'");
    }
    r.end();
    commands.push_back(c);
  }
  return commands;
}

std::vector<ScriptCommand> read_input_script(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path, "cannot open the input script");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return parse_input_script(text, path);
}

bool play_command(Painter& painter, const ScriptCommand& c) {
  using Kind = ScriptCommand::Kind;
  switch (c.kind) {
    case Kind::move:
      painter.tools().mouse_move(c.x, c.y);
      return true;
    case Kind::press:
      painter.tools().mouse_button(c.button, true, c.x, c.y, c.modifiers);
      return true;
    case Kind::release:
      painter.tools().mouse_button(c.button, false, c.x, c.y, c.modifiers);
      return true;
    case Kind::key:
      painter.tools().key(c.key, c.modifiers);
      return true;
    case Kind::scroll:
      painter.tools().scroll(c.steps);
      return true;
    case Kind::save:
      return painter.document().export_mesh(c.path);
    case Kind::stats:
      return painter.write_frame_stats(c.path);
    case Kind::registration:
      return c.path.empty() ? painter.document().set_registration(Similarity{}) : painter.document().wizard_load(c.path);
    case Kind::tracker: {
      if (!painter.document().wizard() || !painter.document().wizard()->has_alignment()) {
        painter.messages().error("tracker: no registration (script 'registration identity' or 'registration PATH')");
        return false;
      }
      if (const auto sample = painter.tracker_sample_at(c.x, c.y, c.pressed))
        painter.stylus().tracker_samples(std::span<const tracking::PoseSample>(&*sample, 1));
      return true;
    }
    case Kind::wait:
    case Kind::screenshot:
    case Kind::screenshot_ui:
    case Kind::quit:
      return true;
  }
  return true;
}

}  // namespace scanpaint::app

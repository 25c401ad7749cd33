#pragma once
// What the painter asks of its window: work that must happen between frames (opening a file with progress
// drawn, applying the recovery dialog's decision) or that only the window can do (its file dialog, closing).
// The painter's logic and the panels push commands; the window drains the queue once per frame, before it
// draws, in the order they were pushed. No window-side flag is polled: a command is handled once.

#include <cstddef>
#include <filesystem>
#include <variant>
#include <vector>

#include "session/session.h"

namespace scanpaint::app {

//! Open a mesh, project or volume (File > Open, a drop, the command line): a volume goes to the volume
//! dialog when the panels are shown, anything else to Document::open, with progress drawn.
struct OpenFileCommand {
  std::filesystem::path path;
  bool operator==(const OpenFileCommand&) const = default;
};
//! Make a fresh project at `project` from `mesh` (replacing one there), as the demo does.
struct CreateProjectCommand {
  std::filesystem::path mesh;
  std::filesystem::path project;
  bool operator==(const CreateProjectCommand&) const = default;
};
//! Show the file dialog to pick a mesh or project (Ctrl+O).
struct ShowOpenDialogCommand {
  bool operator==(const ShowOpenDialogCommand&) const = default;
};
//! The recovery dialog's decision about the offered journal (Document::recover).
struct RecoverCommand {
  session::Recovery choice = session::Recovery::replay;
  bool operator==(const RecoverCommand&) const = default;
};
//! Close the window (File > Quit).
struct QuitCommand {
  bool operator==(const QuitCommand&) const = default;
};

using Command = std::variant<OpenFileCommand, CreateProjectCommand, ShowOpenDialogCommand, RecoverCommand, QuitCommand>;

//! First in, first out. Single-threaded: pushed and drained on the window's thread.
class CommandQueue {
 public:
  void push(Command command) { commands_.push_back(std::move(command)); }
  //! Everything pushed so far, oldest first, and the queue emptied. A command pushed while these are
  //! handled waits for the next drain (the next frame), so that handling cannot loop.
  std::vector<Command> drain() {
    std::vector<Command> out;
    out.swap(commands_);
    return out;
  }
  bool empty() const { return commands_.empty(); }
  std::size_t size() const { return commands_.size(); }
  //! Whether a command of kind T waits (the recovery dialog stays closed once its decision is queued).
  template <typename T>
  bool pending() const {
    for (const Command& c : commands_)
      if (std::holds_alternative<T>(c)) return true;
    return false;
  }
  const std::vector<Command>& queued() const { return commands_; }

 private:
  std::vector<Command> commands_;
};

}  // namespace scanpaint::app

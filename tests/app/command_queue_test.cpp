// The commands the painter's logic and panels leave for the window: first in, first out, each handled once,
// and what the painter itself queues (Ctrl+O) against what it does at once.
#include "app/command_queue.h"

#include <gtest/gtest.h>

#include "app/painter.h"
#include "render/null_renderer.h"
#include "support/temp_dir.h"
#include "support/test_meshes.h"

namespace scanpaint::app {
namespace {

TEST(CommandQueue, DrainsInTheOrderPushedAndEmpties) {
  CommandQueue queue;
  EXPECT_TRUE(queue.empty());
  EXPECT_TRUE(queue.drain().empty());
  const std::vector<Command> pushed = {OpenFileCommand{"a.ply"},
                                       RecoverCommand{session::Recovery::discard},
                                       ShowOpenDialogCommand{},
                                       OpenFileCommand{"b.scanpaint"},
                                       CreateProjectCommand{"mesh.obj", "out/demo.scanpaint"},
                                       QuitCommand{}};
  for (const Command& c : pushed) queue.push(c);
  EXPECT_EQ(queue.size(), pushed.size());
  EXPECT_EQ(queue.drain(), pushed);
  EXPECT_TRUE(queue.empty());
  EXPECT_TRUE(queue.drain().empty()) << "a drained command is handled once";
}

// What handling a command pushes waits for the next drain (the next frame), so that handling cannot loop.
TEST(CommandQueue, CommandsPushedWhileDrainingWaitForTheNextDrain) {
  CommandQueue queue;
  queue.push(OpenFileCommand{"volume.nii"});
  int handled = 0;
  for (const Command& c : queue.drain()) {
    ++handled;
    if (std::holds_alternative<OpenFileCommand>(c)) queue.push(OpenFileCommand{"volume-mesh.ply"});
  }
  EXPECT_EQ(handled, 1);
  EXPECT_EQ(queue.drain(), std::vector<Command>{OpenFileCommand{"volume-mesh.ply"}});
}

TEST(CommandQueue, PendingTellsWhetherAKindWaits) {
  CommandQueue queue;
  EXPECT_FALSE(queue.pending<RecoverCommand>());
  queue.push(OpenFileCommand{"a.ply"});
  EXPECT_FALSE(queue.pending<RecoverCommand>());
  EXPECT_TRUE(queue.pending<OpenFileCommand>());
  queue.push(RecoverCommand{session::Recovery::replay});
  EXPECT_TRUE(queue.pending<RecoverCommand>());
  queue.drain();
  EXPECT_FALSE(queue.pending<RecoverCommand>());
  EXPECT_FALSE(queue.pending<OpenFileCommand>());
}

// The painter queues only what its window must do: Ctrl+O (the file dialog). Ctrl+S, undo and the view keys
// are done at once and queue nothing.
TEST(CommandQueue, ThePainterQueuesTheFileDialogAndDoesTheRestItself) {
  test::TempDir dir;
  render::NullRenderer renderer;
  Painter painter(renderer);
  painter.document().session_options.journal.sync = false;
  ASSERT_TRUE(painter.document().set_mesh(test::icosphere(1), dir / "ball.ply"));
  EXPECT_TRUE(painter.commands().empty()) << "opening a document queues nothing";
  painter.tools().key(Key::s, modifier::kControl);
  painter.tools().key(Key::w, 0);
  painter.tools().key(Key::z, modifier::kControl);
  painter.tools().key(Key::escape, 0);
  EXPECT_TRUE(painter.commands().empty());
  EXPECT_TRUE(painter.view().wireframe);
  painter.tools().key(Key::o, 0);
  EXPECT_TRUE(painter.commands().empty()) << "O without Ctrl is not a shortcut";
  painter.tools().key(Key::o, modifier::kControl);
  painter.tools().key(Key::o, modifier::kControl);
  EXPECT_EQ(painter.commands().drain(), (std::vector<Command>{ShowOpenDialogCommand{}, ShowOpenDialogCommand{}}));
}

}  // namespace
}  // namespace scanpaint::app

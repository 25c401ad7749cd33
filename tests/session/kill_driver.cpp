// Paints the scripted session (scripted_painting.h) into a project, reporting each sample on stdout once it
// is painted and journaled ("on screen"), so a test can SIGKILL it at any moment and compare what recovery
// gives with what had been reported.
//   session_kill_driver PROJECT SAMPLES PERIOD_MS

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <thread>

#include "scripted_painting.h"

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: session_kill_driver PROJECT SAMPLES PERIOD_MS\n");
    return 2;
  }
  try {
    scanpaint::session::Session session(argv[1]);
    const int samples = std::atoi(argv[2]);
    const auto period = std::chrono::milliseconds(std::atoi(argv[3]));
    auto next = std::chrono::steady_clock::now();
    for (int i = 0; i < samples; ++i) {
      scanpaint::session::test::script_step(session, i);
      std::printf("%d\n", i);
      std::fflush(stdout);
      next += period;
      std::this_thread::sleep_until(next);
    }
    session.end_stroke();
    std::printf("done\n");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "session_kill_driver: %s\n", e.what());
    return 1;
  }
  return 0;
}

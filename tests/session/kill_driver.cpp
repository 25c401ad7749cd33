// Paints the scripted session (scripted_painting.h) into a project, reporting each sample on stdout once it
// is painted and journaled ("on screen"), so a test can SIGKILL it at any moment and compare what recovery
// gives with what had been reported.
//   session_kill_driver PROJECT SAMPLES PERIOD_US BURST [curves]
// sleeps PERIOD_US after every BURST samples: BURST 1 paces it like a tracker; a larger BURST paints at full
// speed in bursts, with short pauses that let the test's kill catch up with it mid-session. With `curves`,
// every fifth sample is followed by a change of the curve network (scripted_curves.h, op i / 5) before it
// is reported.

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

#include "scripted_curves.h"
#include "scripted_painting.h"

int main(int argc, char** argv) {
  if (argc != 5 && !(argc == 6 && std::string(argv[5]) == "curves")) {
    std::fprintf(stderr, "usage: session_kill_driver PROJECT SAMPLES PERIOD_US BURST [curves]\n");
    return 2;
  }
  try {
    scanpaint::session::Session session(argv[1]);
    const int samples = std::atoi(argv[2]);
    const auto period = std::chrono::microseconds(std::atoi(argv[3]));
    const int burst = std::max(1, std::atoi(argv[4]));
    const bool curves = argc == 6;
    scanpaint::session::CurveHistory model;
    auto next = std::chrono::steady_clock::now();
    for (int i = 0; i < samples; ++i) {
      scanpaint::session::test::script_step(session, i);
      if (curves && i % 5 == 4) scanpaint::session::test::curve_op(session, model, i / 5);
      std::printf("%d\n", i);
      std::fflush(stdout);
      if ((i + 1) % burst == 0) {
        next = std::max(next + period, std::chrono::steady_clock::now() + period / 2);
        std::this_thread::sleep_until(next);
      }
    }
    session.end_stroke();
    std::printf("done\n");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "session_kill_driver: %s\n", e.what());
    return 1;
  }
  return 0;
}

// `scanpaint record`: any pose source into POSES.csv, so that a session is captured once and painted by
// `replay`, and so that every source can be checked from outside the program.

#include <chrono>
#include <csignal>
#include <iostream>
#include <memory>
#include <set>
#include <thread>

#include "cli/commands.h"
#include "cli/option_checks.h"
#include "core/errors.h"
#include "tracking/pose_log.h"
#include "tracking/replay_source.h"
#include "tracking/source_spec.h"

namespace scanpaint::cli {
namespace {

volatile std::sig_atomic_t g_record_stop = 0;
extern "C" void request_record_stop(int) { g_record_stop = 1; }

}  // namespace

void add_record_command(CLI::App& app) {
  struct Options {
    std::string source, output;
    double duration_s = 0;
    std::size_t samples = 0;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(
      "record",
      "Record a pose source to POSES.csv (every station, the button and the force) until interrupted, --duration "
      "or --samples. Sources:\n" +
          tracking::source_spec_help());
  cmd->add_option("--source", o->source, "The pose source, KIND[:TARGET][?KEY=VALUE&...] (see above)")->required();
  cmd->add_option("-o,--output", o->output, "The pose log to write (appears only when the recording ends)")
      ->required();
  cmd->add_option("--duration", o->duration_s, "Stop after this many seconds (0: until interrupted)")
      ->check(positive_number(true));
  cmd->add_option("--samples", o->samples, "Stop after this many samples (0: no limit)")->check(unsigned_64());
  cmd->callback([o] {
    std::unique_ptr<tracking::PoseSource> source = tracking::open_source(o->source);
    // The station column always (station 2 may turn up at any time); the force column when the source reads
    // force (its samples carry pose_status::kForce).
    tracking::PoseLogRecorder recorder(
        o->output, /*with_station_column=*/true,
        source->has_force() ? tracking::OptionalColumn::always : tracking::OptionalColumn::never);
    source->set_status_callback([name = source->name()](tracking::SourceStatus status, std::string_view message) {
      std::cerr << "record: " << name << ": " << tracking::to_string(status)
                << (message.empty() ? "" : ": " + std::string(message)) << "\n";
    });
    g_record_stop = 0;
    std::signal(SIGINT, request_record_stop);
    std::signal(SIGTERM, request_record_stop);
    std::stop_source stop;
    // The signal handler only sets a flag; this turns it into a stop request for the recording loop.
    std::jthread watcher([&stop](std::stop_token own) {
      while (!own.stop_requested() && !g_record_stop) std::this_thread::sleep_for(std::chrono::milliseconds(20));
      stop.request_stop();
    });
    tracking::RecordingLimits limits;
    limits.max_samples = o->samples;
    limits.max_duration = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(o->duration_s));
    const auto start = std::chrono::steady_clock::now();
    source->start();
    std::size_t recorded = 0;
    try {
      recorded = tracking::record_source(*source, recorder, limits, stop.get_token());
    } catch (...) {
      source->stop();
      std::signal(SIGINT, SIG_DFL);
      std::signal(SIGTERM, SIG_DFL);
      throw;
    }
    watcher.request_stop();
    watcher.join();
    const tracking::SourceStatus status = source->status();
    const std::string message = source->status_message();
    const tracking::SourceCounters counters = source->counters();
    source->stop();
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (recorded == 0) {
      // Nothing is written: an empty log would only hide that the source never delivered.
      throw InvalidInput("record: no samples from " + source->name() + " in " + std::to_string(seconds) +
                         " s (status " + std::string(tracking::to_string(status)) +
                         (message.empty() ? "" : ": " + message) + "); " + o->output + " not written");
    }
    recorder.commit();
    std::cerr << "record: " << recorded << " samples from " << source->name() << " in " << seconds << " s to "
              << o->output << " (units " << to_string(source->units()) << "; " << counters.malformed
              << " malformed, " << counters.disconnects << " disconnects, " << counters.queue_dropped
              << " dropped by the queue)\n";
  });
}

}  // namespace scanpaint::cli

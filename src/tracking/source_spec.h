#pragma once
// Pose sources named in one string, as `scanpaint record --source SPEC` and the other commands take them:
//
//   KIND[:TARGET][?KEY=VALUE[&KEY=VALUE...]]
//
//   fastrak:/dev/ttyUSB0?baud=115200&stations=1,2&units=in    a Polhemus Fastrak on a serial port
//   opentrack:4242, opentrack:0.0.0.0:4242                      OpenTrack's UDP output (default 127.0.0.1:4242)
//   replay:POSES.csv?speed=1&units=in                           a recorded log (speed 0: as fast as read)
//
// Each kind accepts only its own keys; an unknown kind or key, a missing target or a value that does not
// parse is an InvalidInput naming the spec and listing what is accepted. The devices that live in their own
// files (VRPN, ART DTrack, OpenXR) register their kinds in source_spec.cpp beside these.
//
// Stations: every source delivers the stylus as station 1 and, when it has one, the object's reference
// sensor as station 2 (the live path's default roles), so that recordings of every device replay alike.

#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "tracking/pose_source.h"

namespace scanpaint::tracking {

struct SourceSpec {
  std::string kind;
  std::string target;  //!< after the first ':' and before '?', may be empty
  std::vector<std::pair<std::string, std::string>> options;
  std::string text;  //!< the spec as given, for messages
};

//! Splits a spec into kind, target and options (no checking of the kind or keys). Throws InvalidInput for an
//! empty kind, an option without '=' or a key given twice.
SourceSpec parse_source_spec(std::string_view text);

//! The source a spec names, configured but not started. Throws InvalidInput as described above, and what the
//! source's constructor throws (e.g. IoError when a UDP port is in use).
std::unique_ptr<PoseSource> open_source(const SourceSpec& spec);
inline std::unique_ptr<PoseSource> open_source(std::string_view text) { return open_source(parse_source_spec(text)); }

//! The kinds known to this build, for messages and --help ("fastrak, opentrack, replay, ...").
std::string known_source_kinds();
//! One line per kind: its form and keys.
std::string source_spec_help();

}  // namespace scanpaint::tracking

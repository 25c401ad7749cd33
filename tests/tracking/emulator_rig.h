#pragma once
// A virtual Fastrak in the test process with the driver's view of it: the device on a real
// pseudo-terminal, every record it wrote (Emission), and helpers that collect samples with generous
// timeouts (these tests must pass on a loaded two-core machine; nothing here asserts on time).

#include <gtest/gtest.h>

#include <chrono>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "support/temp_dir.h"
#include "support/test_meshes.h"
#include "tracking/fastrak_source.h"
#include "tracking/virtual_fastrak.h"

namespace scanpaint::tracking::test_rig {

//! The unit icosphere as a 6-inch ball placed at random (mesh units unknown; 3 in per unit).
inline std::shared_ptr<VirtualWorld> sphere_world(HandScript script, WorldOptions options = {}, std::uint64_t seed = 3) {
  Mesh mesh = scanpaint::test::icosphere(2);
  const Similarity mesh_from_tracker = random_placement(mesh, 3.0, seed);
  return std::make_shared<VirtualWorld>(std::move(mesh), mesh_from_tracker, std::move(script), options);
}

class EmulatorRig {
 public:
  EmulatorRig(std::shared_ptr<const VirtualWorld> world, VirtualFastrakConfig config) {
    config.link = dir_ / "fastrak";
    device_ = std::make_unique<VirtualFastrak>(std::move(world), config);
    device_->set_emission_callback([this](const Emission& e) {
      std::lock_guard lock(mutex_);
      emissions_.push_back(e);
    });
    device_->start();
  }
  ~EmulatorRig() { device_->stop(); }

  VirtualFastrak& device() { return *device_; }
  std::filesystem::path link() const { return dir_ / "fastrak"; }
  std::vector<Emission> emissions() {
    std::lock_guard lock(mutex_);
    return emissions_;
  }
  //! A driver configuration for this device: no pauses between commands, quick reconnects.
  FastrakConfig driver_config() const {
    FastrakConfig c;
    c.port = link();
    c.command_pause = std::chrono::milliseconds(0);
    c.reconnect_initial = std::chrono::milliseconds(50);
    c.reconnect_max = std::chrono::milliseconds(400);
    c.response_timeout = std::chrono::milliseconds(3000);
    c.silence_timeout = std::chrono::milliseconds(3000);
    return c;
  }

 private:
  scanpaint::test::TempDir dir_;
  std::unique_ptr<VirtualFastrak> device_;
  std::mutex mutex_;
  std::vector<Emission> emissions_;
};

//! Takes samples from source until done(samples) or the timeout; never fails by itself.
inline std::vector<PoseSample> collect(PoseSource& source, const std::function<bool(const std::vector<PoseSample>&)>& done,
                                       std::chrono::seconds timeout = std::chrono::seconds(30)) {
  std::vector<PoseSample> samples;
  const auto give_up = std::chrono::steady_clock::now() + timeout;
  while (!done(samples) && std::chrono::steady_clock::now() < give_up) {
    if (auto s = source.pop_for(std::chrono::milliseconds(50))) samples.push_back(*s);
  }
  return samples;
}

//! Waits (polling) until pred() or the timeout; returns pred().
inline bool eventually(const std::function<bool()>& pred, std::chrono::seconds timeout = std::chrono::seconds(30)) {
  const auto give_up = std::chrono::steady_clock::now() + timeout;
  while (!pred() && std::chrono::steady_clock::now() < give_up) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  return pred();
}

}  // namespace scanpaint::tracking::test_rig

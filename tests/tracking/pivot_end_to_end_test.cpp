// Calibrating the stylus tip through the whole path: the virtual Fastrak's hand pivots a stylus with a
// hidden tip offset, the driver reads it over a pseudo-terminal, the pivot fit recovers the offset.

#include <gtest/gtest.h>

#include "emulator_rig.h"
#include "tracking/pivot_calibration.h"

namespace scanpaint::tracking {
namespace {

TEST(PivotEndToEnd, RecoversTheStylusTipWithinHalfAMillimetre) {
  HandScript pivot;
  pivot.kind = HandScript::Kind::pivot;
  pivot.pivot_s = 3.0;
  VirtualFastrakConfig device;
  device.rate_hz = 240;
  device.baud = 0;
  device.stylus_tip_offset_in = Eigen::Vector3d(5.25, 0.4, -0.2);
  device.factory_tip_offset_in = Eigen::Vector3d(1, 1, 1);  // wrong on purpose: calibration sets it to zero
  test_rig::EmulatorRig rig(test_rig::sphere_world(pivot), device);
  FastrakConfig config = rig.driver_config();
  config.format = fastrak::Format::binary;
  config.tip_offset = Eigen::Vector3d::Zero();  // report the sensor itself while calibrating
  FastrakSource driver(config);
  driver.start();
  auto samples = test_rig::collect(driver, [&](const std::vector<PoseSample>&) { return rig.device().script_finished(); });
  driver.stop();
  std::vector<PoseSample> pressed;
  for (const auto& s : samples) {
    if (s.pressed) pressed.push_back(s);
  }
  ASSERT_GE(pressed.size(), 300u);
  const PivotResult r = calibrate_pivot(pressed);
  EXPECT_LT((r.tip_offset - device.stylus_tip_offset_in).norm(), 0.5 / 25.4)
      << r.tip_offset.transpose() << " rms " << r.rms;
  EXPECT_GT(r.rotation_span_deg, 30.0);
  // The divot is where the hand holds the tip.
  EXPECT_LT((r.pivot - rig.device().world().hand(0.5).tip).norm(), 0.5 / 25.4);
}

}  // namespace
}  // namespace scanpaint::tracking

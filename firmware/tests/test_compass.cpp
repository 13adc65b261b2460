#include <gtest/gtest.h>

#include <string.h>

#include "compass.h"
#include "fake_hardware.h"

using namespace fleet;

namespace {

// A calibration block as vessels/compass.py writes it: "FLC1", 20 floats, XOR checksum.
std::vector<uint8_t> block(const float values[CALIBRATION_FLOATS]) {
  std::vector<uint8_t> b(CALIBRATION_BYTES);
  memcpy(b.data(), "FLC1", 4);
  memcpy(b.data() + 4, values, 4 * CALIBRATION_FLOATS);
  uint8_t check = 0;
  for (int i = 0; i < CALIBRATION_BYTES - 1; ++i) check ^= b[i];
  b[CALIBRATION_BYTES - 1] = check;
  return b;
}

// A level, still stick on heading 0 in a field of 210 counts north, 620 down.
void level_north(FakeHardware& hw) {
  int16_t raw[9] = {0, 0, -256, 3, -2, 1, 210, 0, 620};
  for (int a = 0; a < 3; ++a) {
    hw.imu[0][0x32 + 2 * a] = (uint8_t)(raw[a] & 0xff);  // little-endian
    hw.imu[0][0x33 + 2 * a] = (uint8_t)((raw[a] >> 8) & 0xff);
    hw.imu[1][0x1D + 2 * a] = (uint8_t)((raw[3 + a] >> 8) & 0xff);  // big-endian
    hw.imu[1][0x1E + 2 * a] = (uint8_t)(raw[3 + a] & 0xff);
    hw.imu[2][0x03 + 2 * a] = (uint8_t)((raw[6 + a] >> 8) & 0xff);
    hw.imu[2][0x04 + 2 * a] = (uint8_t)(raw[6 + a] & 0xff);
  }
}

}  // namespace

TEST(Compass, ReadsTheChipsAndFindsNorthWithTheDeclinationAdded) {
  FakeHardware hw;
  float values[CALIBRATION_FLOATS] = {0, 0, 0, 3, -2, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1,
                                      0.1f, 1};
  hw.eeprom = block(values);
  hw.eeprom.resize(4096, 0xff);
  TiltCompass c;
  ASSERT_TRUE(loadCalibration(hw, &c.calibration()));
  ASSERT_TRUE(imuBegin(hw));
  EXPECT_EQ(hw.imu[0][0x2D], 0x08);  // ADXL345 measuring
  EXPECT_EQ(hw.imu[2][0x01], 0x20);  // HMC5843 at gain 1
  level_north(hw);
  int16_t raw[9];
  ASSERT_TRUE(imuRead(hw, raw));
  EXPECT_EQ(raw[2], -256);
  EXPECT_EQ(raw[6], 210);
  EXPECT_EQ(c.update(0, true, raw, 0.0f), DROP_COUNT);
  EXPECT_EQ(c.headingDeg(), 6);  // magnetic north + 0.1 rad of declination
}

TEST(Compass, CorruptOrImplausibleBlocksLeaveTheStickUncalibrated) {
  // found by fuzz_compass: constants of 1e30 overflowed the fusion into a NaN heading
  FakeHardware hw;
  float values[CALIBRATION_FLOATS] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 1e30f, 0, 0, 0, 1, 0, 0, 0, 1,
                                      0, 1};
  hw.eeprom = block(values);
  TiltCompass c;
  EXPECT_FALSE(loadCalibration(hw, &c.calibration()));
  EXPECT_EQ(c.calibration().mag_w[0], 1.0f);  // the identity, not the block's
  hw.eeprom[10] ^= 1;  // a checksum that no longer holds
  EXPECT_FALSE(loadCalibration(hw, &c.calibration()));
}

TEST(Compass, SilentSticksRailsAndAStuckGyroAreCounted) {
  FakeHardware hw;
  TiltCompass c;
  int16_t raw[9] = {0, 0, -256, 3, -2, 1, 210, 0, 620};
  EXPECT_EQ(c.update(0, false, raw, 0.0f), DROP_UNREAD);
  raw[0] = 4095;
  EXPECT_EQ(c.update(20, true, raw, 0.0f), DROP_SATURATED);
  raw[0] = 0;
  ImuDrop last = DROP_COUNT;
  for (int k = 0; k < 60; ++k) last = c.update(40 + 20 * k, true, raw, 0.0f);
  EXPECT_EQ(last, DROP_STUCK_GYRO);  // the same gyro registers for more than 50 samples
  EXPECT_EQ(c.dropped(DROP_STUCK_GYRO), 60 - IMU_STUCK_SAMPLES);  // the 50th repeat on
  EXPECT_EQ(c.headingDeg(), 0);  // the heading went on without the gyro
}

// The IMU stick (thesis chapter 4) on the board's I2C bus and the thesis's sensor fusion: the
// calibration constants from EEPROM, the chips' registers read every IMU_PERIOD_MS, and the
// counts fused into the tilt-compensated heading. vessels/imu.py models the chips and
// vessels/compass.py is the same fusion in Python (see it for the equations); the conformance
// suite holds the two to the same headings for the same register streams. Float, not double:
// double is a float on the AVR, and the host build computes as the board does.
#ifndef FLEET_COMPASS_H
#define FLEET_COMPASS_H

#include <stdint.h>

#include "hardware.h"

namespace fleet {

enum ImuDrop : uint8_t { DROP_UNREAD, DROP_SATURATED, DROP_STUCK_GYRO, DROP_COUNT };
const char* dropName(ImuDrop reason);

// vessels.compass.CalField, in its order; the EEPROM block is "FLC1", these as little-endian
// floats, and an XOR checksum of everything before it.
struct Calibration {
  float acc_off_g[3];
  float gyro_off_counts[3];
  float mag_b_counts[3];
  float mag_w[9];
  float declination_rad;
  float centripetal;
};
const int CALIBRATION_FLOATS = 20;
const int CALIBRATION_BYTES = 4 + 4 * CALIBRATION_FLOATS + 1;

// The block at EEPROM offset 0 into cal; false (and cal uncalibrated: nothing subtracted, W
// the identity, no declination) when it is missing or corrupt.
bool loadCalibration(Hardware& hw, Calibration* cal);

// The three chips: begin() configures them (ADXL345 measuring at full resolution +-16 g,
// ITG3200 at +-2000 deg/s, HMC5843 at +-1 Ga continuous); read() takes one sample, the nine
// counts (accelerometer, gyroscope, magnetometer; x, y, z each). False: a chip did not answer.
bool imuBegin(Hardware& hw);
bool imuRead(Hardware& hw, int16_t raw[9]);

class TiltCompass {
 public:
  Calibration& calibration() { return cal_; }  // loadCalibration() fills it at start-up
  // A sample at the board's clock now_ms with the GPS speed; answered=false when the stick did
  // not answer. Returns DROP_COUNT when taken, else why it was dropped (DROP_STUCK_GYRO: the
  // gyro's rates only; roll and pitch from the accelerometer alone, the heading goes on).
  ImuDrop update(uint32_t now_ms, bool answered, const int16_t raw[9], float speed_mps);
  int16_t headingDeg() const { return heading_deg_; }  // 0..359, -1 before the first
  float roll() const { return phi_; }
  float pitch() const { return theta_; }
  uint16_t dropped(ImuDrop reason) const { return dropped_[reason]; }

 private:
  ImuDrop drop(ImuDrop reason);
  Calibration cal_ = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}, {1, 0, 0, 0, 1, 0, 0, 0, 1}, 0, 1};
  bool started_ = false;
  uint32_t last_ms_ = 0;
  float a_[3] = {0, 0, 0};
  float m_[3] = {0, 0, 0};
  float phi_ = 0, theta_ = 0;
  int16_t heading_deg_ = -1;
  int16_t prev_gyro_[3] = {0, 0, 0};
  int16_t same_run_ = 0;
  uint16_t dropped_[DROP_COUNT] = {0, 0, 0};
};

}  // namespace fleet

#endif

#include "compass.h"

#include <math.h>
#include <string.h>

#include "config.h"

namespace fleet {

namespace {
const float G = 9.80665f;
const float G_PER_COUNT = ACC_E7_G_PER_LSB * 1e-7f;
const float RAD_S_PER_COUNT = 3.14159265358979f / 180.0f / (GYRO_E3_LSB_PER_DPS * 1e-3f);
const float ALPHA = IMU_LP_ALPHA_PERMILLE / 1000.0f;
const float BETA = IMU_COMPLEMENTARY_PERMILLE / 1000.0f;
const float DEG_PER_RAD = 180.0f / 3.14159265358979f;
// What a stick's constants can be (vessels.compass.CALIBRATION_LIMITS): accelerometer offsets
// in g, gyro offsets and hard iron in counts, the soft-iron matrix, the declination in rad,
// the centripetal switch.
const float CALIBRATION_LIMIT[CALIBRATION_FLOATS] = {
    2, 2, 2, 32768, 32768, 32768, 4096, 4096, 4096, 10, 10, 10, 10, 10, 10, 10, 10, 10,
    3.15f, 1};

// Chip registers (the data sheets)
const uint8_t ADXL345_POWER_CTL = 0x2D, ADXL345_DATA_FORMAT = 0x31, ADXL345_BW_RATE = 0x2C;
const uint8_t ADXL345_DATAX0 = 0x32;
const uint8_t ITG3200_SMPLRT_DIV = 0x15, ITG3200_DLPF_FS = 0x16, ITG3200_GYRO_XOUT_H = 0x1D;
const uint8_t HMC5843_CRA = 0x00, HMC5843_CRB = 0x01, HMC5843_MODE = 0x02, HMC5843_DATA = 0x03;

int16_t bigEndian(const uint8_t* b) { return (int16_t)((uint16_t)b[0] << 8 | b[1]); }
int16_t littleEndian(const uint8_t* b) { return (int16_t)((uint16_t)b[1] << 8 | b[0]); }
}  // namespace

const char* dropName(ImuDrop reason) {
  static const char* const names[DROP_COUNT] = {"unread", "saturated", "stuck_gyro"};
  return reason < DROP_COUNT ? names[reason] : "?";
}

bool loadCalibration(Hardware& hw, Calibration* cal) {
  memset(cal, 0, sizeof *cal);
  cal->mag_w[0] = cal->mag_w[4] = cal->mag_w[8] = 1.0f;
  cal->centripetal = 1.0f;
  uint8_t block[CALIBRATION_BYTES];
  hw.eepromRead(0, block, CALIBRATION_BYTES);
  uint8_t check = 0;
  for (int i = 0; i < CALIBRATION_BYTES - 1; ++i) check ^= block[i];
  if (memcmp(block, "FLC1", 4) != 0 || check != block[CALIBRATION_BYTES - 1]) return false;
  float values[CALIBRATION_FLOATS];
  memcpy(values, block + 4, sizeof values);  // both targets are little-endian IEEE
  for (int i = 0; i < CALIBRATION_FLOATS; ++i)
    if (!(fabsf(values[i]) <= CALIBRATION_LIMIT[i])) return false;  // NaN fails too
  memcpy(cal, values, sizeof values);
  return true;
}

bool imuBegin(Hardware& hw) {
  bool ok = hw.i2cWrite(ADXL345_ADDRESS, ADXL345_POWER_CTL, 0x08);  // measure
  ok = hw.i2cWrite(ADXL345_ADDRESS, ADXL345_DATA_FORMAT, 0x0B) && ok;  // full res, +-16 g
  ok = hw.i2cWrite(ADXL345_ADDRESS, ADXL345_BW_RATE, 0x0A) && ok;      // 100 Hz
  ok = hw.i2cWrite(ITG3200_ADDRESS, ITG3200_DLPF_FS, 0x1B) && ok;      // +-2000 deg/s, 42 Hz
  ok = hw.i2cWrite(ITG3200_ADDRESS, ITG3200_SMPLRT_DIV, 0x09) && ok;   // 100 Hz
  ok = hw.i2cWrite(HMC5843_ADDRESS, HMC5843_CRA, 0x18) && ok;          // 50 Hz output
  ok = hw.i2cWrite(HMC5843_ADDRESS, HMC5843_CRB, 0x20) && ok;          // gain 1: +-1.0 Ga
  return hw.i2cWrite(HMC5843_ADDRESS, HMC5843_MODE, 0x00) && ok;       // continuous
}

bool imuRead(Hardware& hw, int16_t raw[9]) {
  uint8_t b[6];
  if (!hw.i2cRead(ADXL345_ADDRESS, ADXL345_DATAX0, b, 6)) return false;
  for (int a = 0; a < 3; ++a) raw[a] = littleEndian(b + 2 * a);  // X0 X1 Y0 Y1 Z0 Z1
  if (!hw.i2cRead(ITG3200_ADDRESS, ITG3200_GYRO_XOUT_H, b, 6)) return false;
  for (int a = 0; a < 3; ++a) raw[3 + a] = bigEndian(b + 2 * a);  // XH XL YH YL ZH ZL
  if (!hw.i2cRead(HMC5843_ADDRESS, HMC5843_DATA, b, 6)) return false;
  for (int a = 0; a < 3; ++a) raw[6 + a] = bigEndian(b + 2 * a);  // X Y Z, MSB first
  return true;
}

ImuDrop TiltCompass::drop(ImuDrop reason) {
  if (dropped_[reason] < 0xffff) ++dropped_[reason];
  return reason;
}

ImuDrop TiltCompass::update(uint32_t now_ms, bool answered, const int16_t raw[9],
                            float speed_mps) {
  if (!answered) return drop(DROP_UNREAD);
  if ((raw[0] == 0 && raw[1] == 0 && raw[2] == 0) || (raw[6] == 0 && raw[7] == 0 && raw[8] == 0))
    return drop(DROP_UNREAD);  // no conversion yet: the registers' reset value
  for (int a = 0; a < 3; ++a) {
    if (raw[a] >= ACC_MAX_COUNTS || raw[a] <= -ACC_MAX_COUNTS || raw[3 + a] >= GYRO_MAX_COUNTS ||
        raw[3 + a] <= -GYRO_MAX_COUNTS || raw[6 + a] == MAG_OVERFLOW_COUNTS)
      return drop(DROP_SATURATED);
  }
  bool same = raw[3] == prev_gyro_[0] && raw[4] == prev_gyro_[1] && raw[5] == prev_gyro_[2];
  same_run_ = same ? same_run_ + 1 : 0;
  if (same_run_ > IMU_STUCK_SAMPLES) same_run_ = IMU_STUCK_SAMPLES;
  for (int a = 0; a < 3; ++a) prev_gyro_[a] = raw[3 + a];
  bool gyro_ok = same_run_ < IMU_STUCK_SAMPLES;  // stuck: its rates dropped, the heading goes on
  if (!gyro_ok) drop(DROP_STUCK_GYRO);
  // calibration: Eqs. 4.1-4.2, 4.5, 4.13 (W (m - b))
  float ax = raw[0] * G_PER_COUNT - cal_.acc_off_g[0];
  float ay = raw[1] * G_PER_COUNT - cal_.acc_off_g[1];
  float az = raw[2] * G_PER_COUNT - cal_.acc_off_g[2];
  float p = (raw[3] - cal_.gyro_off_counts[0]) * RAD_S_PER_COUNT;
  float q = (raw[4] - cal_.gyro_off_counts[1]) * RAD_S_PER_COUNT;
  float r = (raw[5] - cal_.gyro_off_counts[2]) * RAD_S_PER_COUNT;
  float m0[3];
  for (int a = 0; a < 3; ++a) m0[a] = raw[6 + a] - cal_.mag_b_counts[a];
  const float* w = cal_.mag_w;
  float mx = w[0] * m0[0] + w[1] * m0[1] + w[2] * m0[2];
  float my = w[3] * m0[0] + w[4] * m0[1] + w[5] * m0[2];
  float mz = w[6] * m0[0] + w[7] * m0[1] + w[8] * m0[2];
  if (started_) {  // Eq. 4.15
    ax = ALPHA * ax + (1.0f - ALPHA) * a_[0];
    ay = ALPHA * ay + (1.0f - ALPHA) * a_[1];
    az = ALPHA * az + (1.0f - ALPHA) * a_[2];
    mx = ALPHA * mx + (1.0f - ALPHA) * m_[0];
    my = ALPHA * my + (1.0f - ALPHA) * m_[1];
    mz = ALPHA * mz + (1.0f - ALPHA) * m_[2];
  }
  a_[0] = ax, a_[1] = ay, a_[2] = az;
  m_[0] = mx, m_[1] = my, m_[2] = mz;
  // Eq. 4.4 on the specific force less the turn's centripetal part (in g)
  bool compensate = cal_.centripetal != 0.0f && gyro_ok;  // a stuck r is no rate
  float fy = compensate ? ay - speed_mps * r / G : ay;
  float roll_acc = atan2f(-fy, -az);
  float pitch_acc = atan2f(ax, sqrtf(fy * fy + az * az));
  if (started_ && gyro_ok) {  // Eqs. 4.16-4.17 on the Euler rates
    float dt = (now_ms - last_ms_) / 1000.0f;
    float sf = sinf(phi_), cf = cosf(phi_);
    float phi_dot = p + (q * sf + r * cf) * tanf(theta_);
    float theta_dot = q * cf - r * sf;
    phi_ = BETA * (phi_ + phi_dot * dt) + (1.0f - BETA) * roll_acc;
    theta_ = BETA * (theta_ + theta_dot * dt) + (1.0f - BETA) * pitch_acc;
  } else {
    phi_ = roll_acc;
    theta_ = pitch_acc;
  }
  // Eqs. 4.14, 4.18-4.20
  float norm = sqrtf(mx * mx + my * my + mz * mz);
  if (norm > 0.0f) {
    mx /= norm;
    my /= norm;
    mz /= norm;
  }
  float sf = sinf(phi_), cf = cosf(phi_), st = sinf(theta_), ct = cosf(theta_);
  float tcx = mx * ct + my * sf * st + mz * cf * st;
  float tcy = my * cf - mz * sf;
  float psi = atan2f(-tcy, tcx) + cal_.declination_rad;
  if (!isfinite(psi) || !isfinite(phi_) || !isfinite(theta_)) {  // overflowed: as at a rail
    started_ = false;
    return drop(DROP_SATURATED);
  }
  int32_t deg = (int32_t)floorf(psi * DEG_PER_RAD + 0.5f);
  heading_deg_ = (int16_t)(((deg % 360) + 360) % 360);
  started_ = true;
  last_ms_ = now_ms;
  return gyro_ok ? DROP_COUNT : DROP_STUCK_GYRO;
}

}  // namespace fleet

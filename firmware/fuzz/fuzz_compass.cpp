// libFuzzer: any bytes as the EEPROM's calibration block and then as the IMU stick's
// registers, sample after sample, into a Rescuerunner's compass. Invariants: no crash or
// undefined behaviour (a corrupt block, NaN or huge constants, rail values, silence), and the
// heading is always -1 (none yet) or 0..359.
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "compass.h"
#include "config.h"

namespace {

struct Bytes : fleet::Hardware {
  const uint8_t* data;
  size_t size;
  size_t at = 0;
  uint8_t next() { return at < size ? data[at++] : 0; }
  uint32_t millis() override { return 0; }
  void setRelay(fleet::Relay, bool) override {}
  void writePot(uint8_t) override {}
  void setSteeringMotor(int8_t) override {}
  uint32_t steeringPulses() override { return 0; }
  int gpsRead() override { return -1; }
  bool i2cWrite(uint8_t, uint8_t, uint8_t) override { return true; }
  bool i2cRead(uint8_t, uint8_t, uint8_t* out, uint8_t length) override {
    for (uint8_t i = 0; i < length; ++i) out[i] = next();
    return (next() & 0x0f) != 0;  // now and then the stick does not answer
  }
  void eepromRead(uint16_t, uint8_t* out, uint16_t length) override {
    for (uint16_t i = 0; i < length; ++i) out[i] = next();
  }
  void heartbeat() override {}
  int receive(char*, int) override { return -1; }
  void reply(const char*, int) override {}
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  Bytes hw;
  hw.data = data;
  hw.size = size;
  fleet::TiltCompass compass;
  fleet::loadCalibration(hw, &compass.calibration());
  uint32_t now = 0;
  while (hw.at < size) {
    int16_t raw[9];
    bool answered = fleet::imuRead(hw, raw);
    compass.update(now, answered, raw, hw.next() / 10.0f);
    now += fleet::IMU_PERIOD_MS;
    int16_t h = compass.headingDeg();
    if (h < -1 || h > 359) __builtin_trap();
  }
  return 0;
}

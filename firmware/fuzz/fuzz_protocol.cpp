// libFuzzer: any datagram into the parser and a Rescuerunner and an ego boat board. Invariants:
// no crash or undefined behaviour (ASan, UBSan), accepted commands are in range, replies fit.
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "boards.h"

namespace {

struct OneDatagram : fleet::Hardware {
  const uint8_t* data;
  size_t size;
  bool pending = true;
  uint32_t now = 0;
  uint32_t millis() override { return now; }
  void setRelay(fleet::Relay, bool) override {}
  void writePot(uint8_t) override {}
  void setSteeringMotor(int8_t) override {}
  uint32_t steeringPulses() override { return now / 7; }
  int gpsRead() override { return -1; }
  bool i2cWrite(uint8_t, uint8_t, uint8_t) override { return false; }
  bool i2cRead(uint8_t, uint8_t, uint8_t*, uint8_t) override { return false; }
  void eepromRead(uint16_t, uint8_t* out, uint16_t length) override { memset(out, 0xff, length); }
  void heartbeat() override {}
  int receive(char* buffer, int capacity) override {
    if (!pending) return -1;
    pending = false;
    int n = size < (size_t)capacity ? (int)size : capacity;
    memcpy(buffer, data, (size_t)n);
    return n;
  }
  void reply(const char*, int length) override {
    if (length <= 0 || length >= fleet::MAX_REPLY) __builtin_trap();
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  fleet::Command cmd;
  if (fleet::parse((const char*)data, (int)size, &cmd) == fleet::ACCEPTED) {
    if (size > (size_t)fleet::MAX_DATAGRAM || cmd.op >= fleet::OP_COUNT) __builtin_trap();
    if (cmd.steering_deg > fleet::STEERING_LIMIT_DEG || cmd.steering_deg < -fleet::STEERING_LIMIT_DEG ||
        cmd.throttle_pct > 100)
      __builtin_trap();
  }
  OneDatagram hw;
  hw.data = data;
  hw.size = size;
  fleet::Rescuerunner rr(hw);
  rr.begin();
  rr.loop();
  hw.now = 5000;
  hw.pending = true;
  rr.loop();
  OneDatagram hw2;
  hw2.data = data;
  hw2.size = size;
  fleet::EgoBoat eb(hw2);
  eb.loop();
  return 0;
}

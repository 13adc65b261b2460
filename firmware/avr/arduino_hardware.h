// fleet::Hardware on the Arduino Mega 2560 (Debian's arduino-core-avr). Pins follow the
// thesis's build (appendix B, table 5.1) where it names them; the rest is chosen here and
// listed in docs/firmware.md.
// The packet transport is the sketch's choice (firmware/avr/transport.h).
#ifndef FLEET_ARDUINO_HARDWARE_H
#define FLEET_ARDUINO_HARDWARE_H

#include <Arduino.h>

#include "hardware.h"
#include "transport.h"

namespace fleet {

const uint8_t PIN_STEERING_PULSE = 2;   // IR sensor on the steering motor (INT4)
const uint8_t PIN_RELAY[RELAY_COUNT] = {22, 23, 24, 25};  // ignition, starter, throttle, pulley
const uint8_t PIN_MOTOR_LEFT = 26;      // relay board: handlebar left
const uint8_t PIN_MOTOR_RIGHT = 27;     // relay board: handlebar right
const uint8_t PIN_POT_CS = 53;          // digital potentiometer (MCP41xxx) on hardware SPI
const uint8_t PIN_HEARTBEAT = 28;       // PA6: toggled every loop (a scope sees the loop time)
const uint8_t POT_WRITE_COMMAND = 0x11;  // MCP41xxx: write data, potentiometer 0

class ArduinoHardware : public Hardware {
 public:
  explicit ArduinoHardware(Transport& transport) : transport_(transport) {}
  void begin();
  uint32_t millis() override;
  void setRelay(Relay relay, bool on) override;
  void writePot(uint8_t wiper) override;
  void setSteeringMotor(int8_t direction) override;
  uint32_t steeringPulses() override;
  int gpsRead() override;
  bool i2cWrite(uint8_t address, uint8_t reg, uint8_t value) override;
  bool i2cRead(uint8_t address, uint8_t reg, uint8_t* data, uint8_t length) override;
  void eepromRead(uint16_t offset, uint8_t* data, uint16_t length) override;
  void heartbeat() override;
  int receive(char* buffer, int capacity) override;
  void reply(const char* data, int length) override;

 private:
  Transport& transport_;
};

}  // namespace fleet

#endif

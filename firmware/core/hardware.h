// The only things the firmware core touches: the board's pins and peripherals behind one
// interface, implemented by the Arduino sketches (firmware/rescuerunner, firmware/egoboat) and
// by the host process (firmware/host/sitl.cpp).
#ifndef FLEET_HARDWARE_H
#define FLEET_HARDWARE_H

#include <stdint.h>

namespace fleet {

// The Songle relay board's channels that the Rescuerunner's Arduino switches (appendix B).
enum Relay : uint8_t {
  RELAY_IGNITION = 0,       // engine enabled
  RELAY_STARTER = 1,        // the starter motor cranks
  RELAY_THROTTLE_AUTO = 2,  // the engine's throttle from the digital potentiometer
  RELAY_STEERING_AUTO = 3,  // the pulley extended: the handlebar motor steers
  RELAY_COUNT = 4
};

class Hardware {
 public:
  virtual uint32_t millis() = 0;
  // Relays and actuators (the ego boat's board uses none of them).
  virtual void setRelay(Relay relay, bool on) = 0;
  virtual void writePot(uint8_t wiper) = 0;          // the throttle potentiometer's byte
  virtual void setSteeringMotor(int8_t direction) = 0;  // -1 port, 0 stop, +1 starboard
  // IR pulses of the steering motor since power-up (counted in an interrupt; no direction).
  virtual uint32_t steeringPulses() = 0;
  // The GPS on a serial line, one character of NMEA 0183 at a time; -1 when none waits.
  virtual int gpsRead() = 0;
  // The IMU stick's chips on the I2C bus (7-bit addresses): write a register, or read length
  // bytes from reg on (the chips advance their register pointer). false: no acknowledge.
  virtual bool i2cWrite(uint8_t address, uint8_t reg, uint8_t value) = 0;
  virtual bool i2cRead(uint8_t address, uint8_t reg, uint8_t* data, uint8_t length) = 0;
  // The board's EEPROM (the IMU's calibration constants, compass.h).
  virtual void eepromRead(uint16_t offset, uint8_t* data, uint16_t length) = 0;
  // Once a loop: toggles a spare pin, so that a scope (or simavr) sees the loop's time.
  virtual void heartbeat() = 0;
  // The packet transport: one datagram in, the reply to its sender.
  virtual int receive(char* buffer, int capacity) = 0;  // length, -1 when none waits
  virtual void reply(const char* data, int length) = 0;

 protected:
  ~Hardware() {}
};

}  // namespace fleet

#endif

// What the two Arduinos do (thesis appendix B, docs/protocol.md), on the Hardware interface:
// the same code runs on the Mega 2560 and in the host process. Call begin() once, then
// loop() as often as possible: it reads the sensors, advances the timers, answers every
// waiting datagram and drives the outputs. The Python model of the same behaviour is
// vessels/onboard.py; tests/test_firmware_conformance.py holds them to the same vectors.
#ifndef FLEET_BOARDS_H
#define FLEET_BOARDS_H

#include <stdint.h>

#include "compass.h"
#include "config.h"
#include "hardware.h"
#include "nmea.h"
#include "protocol.h"

namespace fleet {

// The throttle potentiometer's byte for a throttle (config.h's POT_E4_* mapping).
uint8_t throttlePctToPotByte(uint8_t throttle_pct);

class Board {
 public:
  uint16_t rejected(Reject reason) const { return rejected_[reason]; }
  const Fix& fix() const { return fix_; }
  uint16_t nmeaDropped() const { return gps_reader_.dropped(); }

 protected:
  explicit Board(Hardware& hw) : hw_(hw) {}
  void readSensors();
  // Takes one waiting datagram: false when none waits. Calls handle() for what parses.
  bool receiveOne();
  virtual void handle(const Command& cmd) = 0;
  virtual bool accepts(Op op) const = 0;
  void reply(const char* text, int length) { hw_.reply(text, length); }

  Hardware& hw_;
  Fix fix_;
  int16_t course_deg_ = 0;  // the GPS course, held while the boat is too slow to have one
  uint16_t rejected_[REJECT_COUNT] = {0};

 private:
  NmeaReader gps_reader_;
};

class Rescuerunner : public Board {
 public:
  enum Engine : uint8_t { ENGINE_OFF, ENGINE_CRANKING, ENGINE_RUNNING };
  enum Init : uint8_t { INIT_NONE, INIT_TO_LEFT_STOP, INIT_TO_CENTRE };

  explicit Rescuerunner(Hardware& hw, uint32_t failsafe_ms = FAILSAFE_MS)
      : Board(hw), failsafe_ms_(failsafe_ms) {}
  void begin();  // relays to manual, the calibration from EEPROM, the IMU's chips set up
  void loop();

  Engine engine() const { return engine_; }
  bool throttleAuto() const { return throttle_auto_; }
  bool steeringAuto() const { return steering_auto_; }
  bool steeringInitialised() const { return initialised_; }
  bool failsafe() const { return failsafe_; }
  // Where the motor drives the handlebar (only meaningful with steeringAuto()).
  int8_t handlebarTargetDeg() const;
  int32_t handlebarMdeg() const { return handlebar_mdeg_; }  // as counted from the pulses
  Init initPhase() const { return init_; }
  uint8_t throttlePct() const;  // what reaches the engine through relays and potentiometer
  // docs/protocol.md's status flags into out (>= 7 bytes), "-" when none.
  const char* status(char* out) const;
  const TiltCompass& compass() const { return compass_; }
  bool calibrated() const { return calibrated_; }

 private:
  void handle(const Command& cmd) override;
  bool accepts(Op op) const override { return op != OP_EB_CONNECT && op != OP_EB_GET_DATA; }
  void timers(uint32_t now);
  void countPulses();
  void readImu(uint32_t now);
  void driveOutputs();

  uint32_t failsafe_ms_;
  Engine engine_ = ENGINE_OFF;
  uint32_t crank_start_ms_ = 0;
  bool throttle_auto_ = false;  // relays: false = the rider's handlebar throttle
  bool steering_auto_ = false;  // pulley: false = the rider steers
  bool initialised_ = false;
  Init init_ = INIT_NONE;
  uint32_t init_start_ms_ = 0;
  int8_t steering_deg_ = 0;
  uint8_t throttle_cmd_pct_ = 0;
  uint32_t last_set_nav_ms_ = 0;
  bool failsafe_ = false;
  int8_t motor_ = 0;
  int8_t last_motor_ = 0;  // pulses while stopped are the coast of the last direction
  uint32_t pulses_seen_ = 0;
  int32_t handlebar_mdeg_ = 0;  // counted; 0 = centre once initialised
  int16_t pot_written_ = -1;
  bool calibrated_ = false;
  TiltCompass compass_;
  bool imu_started_ = false;  // the first read whenever loop() first runs
  uint32_t next_imu_ms_ = 0;
};

class EgoBoat : public Board {
 public:
  explicit EgoBoat(Hardware& hw) : Board(hw) {}
  void begin() {}
  void loop();

 private:
  void handle(const Command& cmd) override;
  bool accepts(Op op) const override { return op == OP_EB_CONNECT || op == OP_EB_GET_DATA; }
};

}  // namespace fleet

#endif

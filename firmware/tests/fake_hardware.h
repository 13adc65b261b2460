// A Hardware whose clock, sensors and transport the tests set by hand.
#ifndef FLEET_FAKE_HARDWARE_H
#define FLEET_FAKE_HARDWARE_H

#include <string>
#include <vector>

#include "config.h"
#include "hardware.h"

struct FakeHardware : fleet::Hardware {
  uint32_t now_ms = 0;
  bool relays[fleet::RELAY_COUNT] = {false};
  int pot = -1;
  int motor = 0;
  uint32_t pulses = 0;
  std::string gps;
  bool imu_on_bus = true;
  uint8_t imu[3][64] = {{0}};  // ADXL345, ITG3200, HMC5843 registers
  std::vector<uint8_t> eeprom = std::vector<uint8_t>(4096, 0xff);
  std::vector<std::string> inbox, replies;

  uint32_t millis() override { return now_ms; }
  void setRelay(fleet::Relay r, bool on) override { relays[r] = on; }
  void writePot(uint8_t w) override { pot = w; }
  void setSteeringMotor(int8_t d) override { motor = d; }
  uint32_t steeringPulses() override { return pulses; }
  int gpsRead() override { return pop(gps); }
  static int chip(uint8_t address) {
    return address == fleet::ADXL345_ADDRESS ? 0 : address == fleet::ITG3200_ADDRESS ? 1
           : address == fleet::HMC5843_ADDRESS ? 2 : -1;
  }
  bool i2cWrite(uint8_t address, uint8_t reg, uint8_t value) override {
    if (!imu_on_bus || chip(address) < 0) return false;
    imu[chip(address)][reg & 63] = value;
    return true;
  }
  bool i2cRead(uint8_t address, uint8_t reg, uint8_t* data, uint8_t length) override {
    if (!imu_on_bus || chip(address) < 0) return false;
    for (int i = 0; i < length; ++i) data[i] = imu[chip(address)][(reg + i) & 63];
    return true;
  }
  int heartbeats = 0;
  void heartbeat() override { ++heartbeats; }
  void eepromRead(uint16_t offset, uint8_t* data, uint16_t length) override {
    for (uint16_t i = 0; i < length; ++i) data[i] = eeprom[(offset + i) % eeprom.size()];
  }
  int receive(char* buffer, int capacity) override {
    if (inbox.empty()) return -1;
    std::string d = inbox.front();
    inbox.erase(inbox.begin());
    int n = (int)d.size() < capacity ? (int)d.size() : capacity;
    d.copy(buffer, (size_t)n);
    return n;
  }
  void reply(const char* data, int length) override { replies.emplace_back(data, length); }

  static int pop(std::string& s) {
    if (s.empty()) return -1;
    int c = (unsigned char)s[0];
    s.erase(0, 1);
    return c;
  }
};

#endif

// A Hardware whose clock, sensors and transport the tests set by hand.
#ifndef FLEET_FAKE_HARDWARE_H
#define FLEET_FAKE_HARDWARE_H

#include <string>
#include <vector>

#include "hardware.h"

struct FakeHardware : fleet::Hardware {
  uint32_t now_ms = 0;
  bool relays[fleet::RELAY_COUNT] = {false};
  int pot = -1;
  int motor = 0;
  uint32_t pulses = 0;
  std::string gps, compass;
  std::vector<std::string> inbox, replies;

  uint32_t millis() override { return now_ms; }
  void setRelay(fleet::Relay r, bool on) override { relays[r] = on; }
  void writePot(uint8_t w) override { pot = w; }
  void setSteeringMotor(int8_t d) override { motor = d; }
  uint32_t steeringPulses() override { return pulses; }
  int gpsRead() override { return pop(gps); }
  int compassRead() override { return pop(compass); }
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

#include "arduino_hardware.h"

#include <SPI.h>

namespace fleet {

namespace {
volatile uint32_t g_pulses = 0;
void onPulse() { ++g_pulses; }
}  // namespace

void ArduinoHardware::begin() {
  Serial1.begin(9600);    // GPS
  Serial2.begin(9600);    // compass (NMEA HDT)
  for (int r = 0; r < RELAY_COUNT; ++r) pinMode(PIN_RELAY[r], OUTPUT);
  pinMode(PIN_MOTOR_LEFT, OUTPUT);
  pinMode(PIN_MOTOR_RIGHT, OUTPUT);
  pinMode(PIN_POT_CS, OUTPUT);
  digitalWrite(PIN_POT_CS, HIGH);
  SPI.begin();
  pinMode(PIN_STEERING_PULSE, INPUT);
  attachInterrupt(digitalPinToInterrupt(PIN_STEERING_PULSE), onPulse, RISING);
}

uint32_t ArduinoHardware::millis() { return ::millis(); }

void ArduinoHardware::setRelay(Relay relay, bool on) {
  digitalWrite(PIN_RELAY[relay], on ? HIGH : LOW);
}

void ArduinoHardware::writePot(uint8_t wiper) {  // digitalPotWrite()
  digitalWrite(PIN_POT_CS, LOW);
  SPI.transfer(POT_WRITE_COMMAND);
  SPI.transfer(wiper);
  digitalWrite(PIN_POT_CS, HIGH);
}

void ArduinoHardware::setSteeringMotor(int8_t direction) {
  digitalWrite(PIN_MOTOR_LEFT, direction < 0 ? HIGH : LOW);
  digitalWrite(PIN_MOTOR_RIGHT, direction > 0 ? HIGH : LOW);
}

uint32_t ArduinoHardware::steeringPulses() {
  noInterrupts();
  uint32_t n = g_pulses;
  interrupts();
  return n;
}

int ArduinoHardware::gpsRead() { return Serial1.read(); }
int ArduinoHardware::compassRead() { return Serial2.read(); }

int ArduinoHardware::receive(char* buffer, int capacity) {
  return transport_.receive(buffer, capacity);
}

void ArduinoHardware::reply(const char* data, int length) { transport_.reply(data, length); }

}  // namespace fleet

#include "arduino_hardware.h"

#include <SPI.h>
#include <Wire.h>
#include <avr/eeprom.h>

namespace fleet {

namespace {
volatile uint32_t g_pulses = 0;
void onPulse() { ++g_pulses; }
}  // namespace

void ArduinoHardware::begin() {
  Serial1.begin(9600);    // GPS
  Wire.begin();           // the IMU stick on SDA/SCL (pins 20, 21; thesis table 4.1)
  Wire.setWireTimeout(3000, true);  // a hung bus reads as a stick that did not answer
  for (int r = 0; r < RELAY_COUNT; ++r) pinMode(PIN_RELAY[r], OUTPUT);
  pinMode(PIN_MOTOR_LEFT, OUTPUT);
  pinMode(PIN_MOTOR_RIGHT, OUTPUT);
  pinMode(PIN_POT_CS, OUTPUT);
  pinMode(PIN_HEARTBEAT, OUTPUT);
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
bool ArduinoHardware::i2cWrite(uint8_t address, uint8_t reg, uint8_t value) {
  Wire.beginTransmission(address);
  Wire.write(reg);
  Wire.write(value);
  return Wire.endTransmission() == 0;
}

bool ArduinoHardware::i2cRead(uint8_t address, uint8_t reg, uint8_t* data, uint8_t length) {
  Wire.beginTransmission(address);  // the register pointer, then a read from it on
  Wire.write(reg);
  if (Wire.endTransmission() != 0) return false;
  if (Wire.requestFrom(address, length) != length) return false;
  for (uint8_t i = 0; i < length; ++i) data[i] = (uint8_t)Wire.read();
  return true;
}

void ArduinoHardware::heartbeat() { PORTA ^= _BV(PA6); }  // a port write: two cycles

void ArduinoHardware::eepromRead(uint16_t offset, uint8_t* data, uint16_t length) {
  eeprom_read_block(data, (const void*)(uintptr_t)offset, length);
}

int ArduinoHardware::receive(char* buffer, int capacity) {
  return transport_.receive(buffer, capacity);
}

void ArduinoHardware::reply(const char* data, int length) { transport_.reply(data, length); }

}  // namespace fleet

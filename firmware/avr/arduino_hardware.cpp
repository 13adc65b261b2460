#include "arduino_hardware.h"

#include <SPI.h>

namespace fleet {

namespace {
volatile uint32_t g_pulses = 0;
void onPulse() { ++g_pulses; }
const int MAX_FRAME = 999;
}  // namespace

void ArduinoHardware::begin() {
  Serial.begin(115200);   // the packet transport (a serial Wi-Fi module, or the simulator)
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
  while (Serial.available() > 0) {
    char c = (char)Serial.read();
    if (frame_length_ < 0) {  // "<length>:"; anything else before it resynchronises
      if (c >= '0' && c <= '9' && length_digits_ < 3) {
        frame_read_ = frame_read_ * 10 + (c - '0');
        ++length_digits_;
      } else if (c == ':' && length_digits_ > 0) {
        frame_length_ = frame_read_;
        frame_read_ = 0;
      } else {
        frame_read_ = 0;
        length_digits_ = 0;
      }
      if (frame_length_ != 0) continue;
    } else {
      if (frame_read_ < (int)sizeof frame_) frame_[frame_read_] = c;
      ++frame_read_;
      if (frame_read_ < frame_length_) continue;
    }
    // A whole frame: hand over at most `capacity` bytes (an oversized one stays oversized).
    int n = frame_length_ < capacity ? frame_length_ : capacity;
    if (n > (int)sizeof frame_) n = sizeof frame_;
    memcpy(buffer, frame_, (size_t)n);
    frame_length_ = -1;
    frame_read_ = 0;
    length_digits_ = 0;
    return n;
  }
  return -1;
}

void ArduinoHardware::reply(const char* data, int length) {
  if (length > MAX_FRAME) return;
  Serial.print(length);
  Serial.write(':');
  Serial.write((const uint8_t*)data, (size_t)length);
  Serial.write('\n');
}

}  // namespace fleet

// The ego boat's Arduino Mega 2560 (thesis appendix B.2): GPS position over the protocol.
// Build: `make firmware` (build/firmware/avr/egoboat.elf and .hex).
#include <Arduino.h>

#include "arduino_hardware.h"
#include "boards.h"

static fleet::ArduinoHardware hardware;
static fleet::EgoBoat board(hardware);

void setup() {
  hardware.begin();
  board.begin();
}

void loop() { board.loop(); }

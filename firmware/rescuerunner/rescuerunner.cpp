// The Rescuerunner's Arduino Mega 2560 (thesis appendix B.1): the firmware core on the
// board's pins. Build: `make firmware` (build/firmware/avr/rescuerunner.elf and .hex).
#include <Arduino.h>

#include "arduino_hardware.h"
#include "boards.h"

static fleet::ArduinoHardware hardware;
static fleet::Rescuerunner board(hardware);

void setup() {
  hardware.begin();
  board.begin();
}

void loop() { board.loop(); }

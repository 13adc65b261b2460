// The Rescuerunner's Arduino Mega 2560 (thesis appendix B.1): the firmware core on the
// board's pins. Build: `make firmware` (build/firmware/avr/rescuerunner.elf and .hex), with the
// serial-line transport on UART0. With -DFLEET_TRANSPORT_WIFIUDP, in an Arduino IDE that has
// the WiFi library, it speaks UDP on port 2390 through the Wi-Fi shield as in the thesis
// (network "Follow Me", 192.168.0.101; set FLEET_WIFI_SSID / FLEET_WIFI_PASS).
#include <Arduino.h>

#include "arduino_hardware.h"
#include "boards.h"

#if defined(FLEET_TRANSPORT_WIFIUDP)
#include <WiFi.h>
#include <WiFiUdp.h>
static WiFiUDP udp;
static fleet::UdpTransport transport(udp);
#else
static fleet::SerialLineTransport transport(Serial);
#endif

static fleet::ArduinoHardware hardware(transport);
static fleet::Rescuerunner board(hardware);

void setup() {
#if defined(FLEET_TRANSPORT_WIFIUDP)
  WiFi.config(IPAddress(fleet::NET_OCTET_A, fleet::NET_OCTET_B, 0, fleet::RR_HOST));
  WiFi.begin(FLEET_WIFI_SSID, FLEET_WIFI_PASS);
  udp.begin(fleet::RR_UDP_PORT);
#else
  Serial.begin(115200);
#endif
  hardware.begin();
  board.begin();
}

void loop() { board.loop(); }

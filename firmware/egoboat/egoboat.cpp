// The ego boat's Arduino Mega 2560 (thesis appendix B.2): GPS position over the protocol.
// Build: `make firmware` (build/firmware/avr/egoboat.elf and .hex), with the serial-line
// transport on UART0. With -DFLEET_TRANSPORT_ETHERNETUDP, in an Arduino IDE that has the
// Ethernet library, it speaks UDP on port 2391 through the Ethernet shield as in the thesis
// (192.168.0.100).
#include <Arduino.h>

#include "arduino_hardware.h"
#include "boards.h"

#if defined(FLEET_TRANSPORT_ETHERNETUDP)
#include <Ethernet.h>
#include <EthernetUdp.h>
static EthernetUDP udp;
static fleet::UdpTransport transport(udp);
static uint8_t mac[] = {0x02, 0x46, 0x4C, 0x45, 0x45, 0x54};  // locally administered
#else
static fleet::SerialLineTransport transport(Serial);
#endif

static fleet::ArduinoHardware hardware(transport);
static fleet::EgoBoat board(hardware);

void setup() {
#if defined(FLEET_TRANSPORT_ETHERNETUDP)
  Ethernet.begin(mac, IPAddress(fleet::NET_OCTET_A, fleet::NET_OCTET_B, 0, fleet::EB_HOST));
  udp.begin(fleet::EB_UDP_PORT);
#else
  Serial.begin(115200);
#endif
  hardware.begin();
  board.begin();
}

void loop() { board.loop(); }

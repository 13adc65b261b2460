// The packet transports of the Mega 2560 build, chosen by the sketch at build time:
//   SerialLineTransport  one datagram per "<length>:<bytes>" frame on a UART (the framing of
//                        a serial Wi-Fi module's "+IPD,<length>:"); the reply is framed the
//                        same way plus a newline. Works with Debian's Arduino core, a serial
//                        Wi-Fi module, and under simavr (firmware/avr/simavr_bridge.c).
//   UdpTransport         over the core's abstract UDP class (Udp.h): WiFiUDP of the Arduino
//                        WiFi shield or EthernetUDP of the Ethernet shield, where the user's
//                        Arduino IDE has those libraries (Debian ships neither).
#ifndef FLEET_TRANSPORT_H
#define FLEET_TRANSPORT_H

#include <Arduino.h>
#include <Udp.h>

namespace fleet {

class Transport {
 public:
  virtual int receive(char* buffer, int capacity) = 0;  // length, -1 when none waits
  virtual void reply(const char* data, int length) = 0;

 protected:
  ~Transport() {}
};

class SerialLineTransport : public Transport {
 public:
  explicit SerialLineTransport(Stream& line) : line_(line) {}
  int receive(char* buffer, int capacity) override;
  void reply(const char* data, int length) override;

 private:
  Stream& line_;
  int frame_length_ = -1;  // announced length; -1 while reading "<length>:"
  int frame_read_ = 0;
  int length_digits_ = 0;
  char frame_[32];
};

class UdpTransport : public Transport {
 public:
  explicit UdpTransport(UDP& udp) : udp_(udp) {}
  int receive(char* buffer, int capacity) override;
  void reply(const char* data, int length) override;

 private:
  UDP& udp_;
  IPAddress sender_;
  uint16_t sender_port_ = 0;
};

}  // namespace fleet

#endif

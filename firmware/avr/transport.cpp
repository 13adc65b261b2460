#include "transport.h"

namespace fleet {

namespace {
const int MAX_FRAME = 999;
}

int SerialLineTransport::receive(char* buffer, int capacity) {
  while (line_.available() > 0) {
    char c = (char)line_.read();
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

void SerialLineTransport::reply(const char* data, int length) {
  if (length > MAX_FRAME) return;
  line_.print(length);
  line_.write(':');
  line_.write((const uint8_t*)data, (size_t)length);
  line_.write('\n');
}

int UdpTransport::receive(char* buffer, int capacity) {
  int size = udp_.parsePacket();
  if (size <= 0) return -1;
  sender_ = udp_.remoteIP();
  sender_port_ = udp_.remotePort();
  int n = udp_.read(buffer, (size_t)capacity);  // a longer datagram stays oversized
  udp_.flush();
  return n < 0 ? -1 : (size > capacity ? capacity : n);
}

void UdpTransport::reply(const char* data, int length) {
  udp_.beginPacket(sender_, sender_port_);
  udp_.write((const uint8_t*)data, (size_t)length);
  udp_.endPacket();
}

}  // namespace fleet

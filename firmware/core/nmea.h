// An NMEA 0183 reader for the boards' serial GPS, one character at a time: RMC (position,
// speed, course), GGA (position, satellites, HDOP), VTG (course, speed), and HDT (a true
// heading, from a receiver that has one). Any talker ("GP", "GN", ...). A sentence counts
// only with a valid "*hh" checksum; anything else is dropped and counted. A well-formed
// sentence that says the receiver has no fix (RMC V, GGA quality 0, VTG mode N) changes
// nothing and is not counted. Integers only: positions in 1e-7 degrees.
#ifndef FLEET_NMEA_H
#define FLEET_NMEA_H

#include <stdint.h>

namespace fleet {

struct Fix {
  int32_t lat_e7 = 0;
  int32_t lon_e7 = 0;
  int32_t speed_cms = 0;     // RMC: speed over ground
  int16_t course_deg = 0;    // RMC: course over ground, 0..359
  int16_t heading_deg = -1;  // HDT: true heading 0..359, -1 until the first
  uint8_t satellites = 0;    // GGA
  uint16_t hdop_e1 = 0;      // GGA: HDOP in tenths
  bool position_valid = false;
};

enum Sentence : uint8_t {
  SENTENCE_NONE,
  SENTENCE_RMC,
  SENTENCE_GGA,
  SENTENCE_VTG,
  SENTENCE_HDT,
  SENTENCE_NO_FIX
};

class NmeaReader {
 public:
  static const int MAX_SENTENCE = 82;  // NMEA 0183's limit, "$" to "\n" inclusive

  // Feeds one character; returns which sentence it completed and applied, SENTENCE_NO_FIX
  // for one that says there is no fix, or SENTENCE_NONE.
  Sentence feed(char c, Fix* fix);
  uint16_t dropped() const { return dropped_; }  // bad checksum, malformed, overlong

 private:
  Sentence apply(Fix* fix);
  char buffer_[MAX_SENTENCE + 1];
  int length_ = -1;  // -1: waiting for '$'
  uint16_t dropped_ = 0;
};

}  // namespace fleet

#endif

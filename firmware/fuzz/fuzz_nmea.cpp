// libFuzzer: any byte stream into the NMEA reader. Invariants: no crash or undefined
// behaviour, and whatever it accepts is a position on the globe and a heading in 0..359.
#include <stddef.h>
#include <stdint.h>

#include "nmea.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  fleet::NmeaReader reader;
  fleet::Fix fix;
  for (size_t i = 0; i < size; ++i) {
    if (reader.feed((char)data[i], &fix) == fleet::SENTENCE_NONE) continue;
    if (fix.lat_e7 > 900000000 || fix.lat_e7 < -900000000 || fix.lon_e7 > 1800000000 ||
        fix.lon_e7 < -1800000000 || fix.course_deg < 0 || fix.course_deg > 359 ||
        fix.heading_deg > 359 || fix.speed_cms < 0)
      __builtin_trap();
  }
  return 0;
}

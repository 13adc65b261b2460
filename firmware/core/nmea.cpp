#include "nmea.h"

#include <string.h>

namespace fleet {

namespace {

const int MAX_FIELDS = 20;

int hexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

bool isDigit(char c) { return c >= '0' && c <= '9'; }

// An unsigned decimal "123.4567" as an integer scaled by 10^decimals (extra decimals are
// cut, missing ones are zero). False when empty or not a number.
bool parseScaled(const char* s, int decimals, int32_t* out) {
  if (!*s) return false;
  int32_t value = 0;
  int seen_decimals = -1;
  for (; *s; ++s) {
    if (*s == '.') {
      if (seen_decimals >= 0) return false;
      seen_decimals = 0;
      continue;
    }
    if (!isDigit(*s)) return false;
    if (seen_decimals >= decimals) continue;
    if (value > 200000000) return false;  // far beyond any field here
    value = value * 10 + (*s - '0');
    if (seen_decimals >= 0) ++seen_decimals;
  }
  for (int k = seen_decimals < 0 ? 0 : seen_decimals; k < decimals; ++k) {
    if (value > 200000000) return false;
    value *= 10;
  }
  *out = value;
  return true;
}

// "ddmm.mmmmmm" (degree_digits 2) or "dddmm.mmmmmm" (3) and a hemisphere letter.
bool parseAngle(const char* text, const char* hemisphere, int degree_digits, int32_t limit_deg,
                int32_t* out_e7) {
  int n = (int)strlen(text);
  if (n < degree_digits + 2) return false;
  int32_t degrees = 0;
  for (int i = 0; i < degree_digits; ++i) {
    if (!isDigit(text[i])) return false;
    degrees = degrees * 10 + (text[i] - '0');
  }
  if (degrees > limit_deg) return false;
  int32_t minutes_e6;
  if (!parseScaled(text + degree_digits, 6, &minutes_e6) || minutes_e6 >= 60000000)
    return false;
  // minutes x 1e6 -> degrees x 1e7: x 10 / 60, rounded.
  int32_t value = degrees * 10000000 + (minutes_e6 + 3) / 6;
  if (value > limit_deg * 10000000) return false;
  char h = hemisphere[0];
  if (hemisphere[1] != '\0') return false;
  if (h == 'S' || h == 'W') value = -value;
  else if (h != 'N' && h != 'E') return false;
  *out_e7 = value;
  return true;
}

// Degrees with decimals, rounded to an integer 0..359.
bool parseDegrees(const char* text, int16_t* out) {
  int32_t tenths;
  if (!parseScaled(text, 1, &tenths) || tenths >= 3600) return false;
  *out = (int16_t)(((tenths + 5) / 10) % 360);
  return true;
}

}  // namespace

Sentence NmeaReader::feed(char c, Fix* fix) {
  if (c == '$') {  // a new sentence always starts over; one cut short is dropped
    if (length_ > 0 && dropped_ < 0xffff) ++dropped_;
    length_ = 0;
    buffer_[length_++] = c;
    return SENTENCE_NONE;
  }
  if (length_ < 0) return SENTENCE_NONE;
  if (c == '\r' || c == '\n') {
    buffer_[length_] = '\0';
    Sentence s = apply(fix);
    if (s == SENTENCE_NONE && dropped_ < 0xffff) ++dropped_;
    length_ = -1;
    return s;
  }
  if (length_ >= MAX_SENTENCE - 2) {  // no room for the line end: overlong
    ++dropped_;
    length_ = -1;
    return SENTENCE_NONE;
  }
  buffer_[length_++] = c;
  return SENTENCE_NONE;
}

Sentence NmeaReader::apply(Fix* fix) {
  // "$" talker(2) type(3) ... "*hh"
  char* star = strchr(buffer_, '*');
  if (!star || star - buffer_ < 6 || strlen(star) != 3) return SENTENCE_NONE;
  int hi = hexValue(star[1]), lo = hexValue(star[2]);
  if (hi < 0 || lo < 0) return SENTENCE_NONE;
  uint8_t sum = 0;
  for (char* p = buffer_ + 1; p < star; ++p) sum ^= (uint8_t)*p;
  if (sum != (uint8_t)(hi * 16 + lo)) return SENTENCE_NONE;
  *star = '\0';

  const char* fields[MAX_FIELDS];
  int count = 0;
  fields[count++] = buffer_ + 3;  // the sentence type, after "$" and the talker
  for (char* p = buffer_; *p; ++p) {
    if (*p != ',') continue;
    *p = '\0';
    if (count == MAX_FIELDS) return SENTENCE_NONE;
    fields[count++] = p + 1;
  }
  const char* type = fields[0];
  if (strcmp(type, "RMC") == 0 && count >= 9) {
    if (strcmp(fields[2], "V") == 0) return SENTENCE_NO_FIX;
    if (strcmp(fields[2], "A") != 0) return SENTENCE_NONE;
    Fix f = *fix;
    int32_t knots_e2;
    if (!parseAngle(fields[3], fields[4], 2, 90, &f.lat_e7) ||
        !parseAngle(fields[5], fields[6], 3, 180, &f.lon_e7) ||
        !parseScaled(fields[7], 2, &knots_e2) || knots_e2 > 99999)
      return SENTENCE_NONE;
    f.speed_cms = (knots_e2 * 5144 + 5000) / 10000;  // 1 knot = 51.44 cm/s
    if (*fields[8] && !parseDegrees(fields[8], &f.course_deg)) return SENTENCE_NONE;
    f.position_valid = true;
    *fix = f;
    return SENTENCE_RMC;
  }
  if (strcmp(type, "GGA") == 0 && count >= 9) {
    if (strcmp(fields[6], "0") == 0) return SENTENCE_NO_FIX;
    Fix f = *fix;
    int32_t satellites, hdop_e1;
    if (!*fields[6] || !parseAngle(fields[2], fields[3], 2, 90, &f.lat_e7) ||
        !parseAngle(fields[4], fields[5], 3, 180, &f.lon_e7) ||
        !parseScaled(fields[7], 0, &satellites) || satellites > 99 ||
        !parseScaled(fields[8], 1, &hdop_e1) || hdop_e1 > 999)
      return SENTENCE_NONE;
    f.satellites = (uint8_t)satellites;
    f.hdop_e1 = (uint16_t)hdop_e1;
    f.position_valid = true;
    *fix = f;
    return SENTENCE_GGA;
  }
  if (strcmp(type, "VTG") == 0 && count >= 9) {  // course T, -, M, knots N, km/h K, mode
    if (count >= 10 && strcmp(fields[9], "N") == 0) return SENTENCE_NO_FIX;
    Fix f = *fix;
    int32_t knots_e2;
    if (strcmp(fields[2], "T") != 0 || strcmp(fields[6], "N") != 0 ||
        !parseScaled(fields[5], 2, &knots_e2) || knots_e2 > 99999)
      return SENTENCE_NONE;
    if (*fields[1] && !parseDegrees(fields[1], &f.course_deg)) return SENTENCE_NONE;
    f.speed_cms = (knots_e2 * 5144 + 5000) / 10000;
    *fix = f;
    return SENTENCE_VTG;
  }
  if (strcmp(type, "HDT") == 0 && count >= 3) {
    int16_t heading;
    if (strcmp(fields[2], "T") != 0 || !parseDegrees(fields[1], &heading))
      return SENTENCE_NONE;
    fix->heading_deg = heading;
    return SENTENCE_HDT;
  }
  return SENTENCE_NONE;
}

}  // namespace fleet

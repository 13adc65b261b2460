#include "protocol.h"

#include <string.h>

#include "config.h"

namespace fleet {

namespace {

const char* const OP_NAMES[OP_COUNT] = {
    "RRconnect",  "RRstart",    "RRstop",     "RR_getData", "RRinit",    "setNav",
    "RR_Man2Aut", "RR_Aut2Man", "RRrelayMan", "RRrelayAut", "EBconnect", "EB_getData"};

const char* const REJECT_NAMES[REJECT_COUNT] = {"accepted",  "oversized", "not_ascii",
                                                "unknown",   "malformed", "out_of_range"};

bool isDigit(char c) { return c >= '0' && c <= '9'; }
int digit(char c) { return c - '0'; }

// setNav + (-DD | DDD) + '/' + DDD, exactly 13 bytes.
Reject parseSetNav(const char* d, int length, Command* out) {
  if (length != 13 || d[9] != '/') return REJECT_MALFORMED;
  int steering;
  if (d[6] == '-') {
    if (!isDigit(d[7]) || !isDigit(d[8])) return REJECT_MALFORMED;
    steering = -(10 * digit(d[7]) + digit(d[8]));
  } else {
    if (!isDigit(d[6]) || !isDigit(d[7]) || !isDigit(d[8])) return REJECT_MALFORMED;
    steering = 100 * digit(d[6]) + 10 * digit(d[7]) + digit(d[8]);
  }
  if (!isDigit(d[10]) || !isDigit(d[11]) || !isDigit(d[12])) return REJECT_MALFORMED;
  int throttle = 100 * digit(d[10]) + 10 * digit(d[11]) + digit(d[12]);
  if (steering > STEERING_LIMIT_DEG || steering < -STEERING_LIMIT_DEG || throttle > 100)
    return REJECT_OUT_OF_RANGE;
  out->op = OP_SET_NAV;
  out->steering_deg = (int8_t)steering;
  out->throttle_pct = (uint8_t)throttle;
  return ACCEPTED;
}

// Appends text to out at position n; returns the new length.
int put(char* out, int n, const char* text) {
  while (*text) out[n++] = *text++;
  out[n] = '\0';
  return n;
}

int putUnsigned(char* out, int n, uint32_t value, int min_digits) {
  char digits[10];
  int k = 0;
  do {
    digits[k++] = (char)('0' + value % 10);
    value /= 10;
  } while (value != 0);
  while (k < min_digits) digits[k++] = '0';
  while (k > 0) out[n++] = digits[--k];
  out[n] = '\0';
  return n;
}

// A 1e-7 degree integer as fixed point with seven decimals, '-' when negative.
int putFixed7(char* out, int n, int32_t value_e7) {
  uint32_t magnitude;
  if (value_e7 < 0) {
    out[n++] = '-';
    magnitude = (uint32_t)(-(value_e7 + 1)) + 1u;
  } else {
    magnitude = (uint32_t)value_e7;
  }
  n = putUnsigned(out, n, magnitude / 10000000u, 1);
  out[n++] = '.';
  return putUnsigned(out, n, magnitude % 10000000u, 7);
}

uint32_t wrap360(int32_t deg) { return (uint32_t)(((deg % 360) + 360) % 360); }

}  // namespace

Reject parse(const char* d, int length, Command* out) {
  if (length > MAX_DATAGRAM) return REJECT_OVERSIZED;
  for (int i = 0; i < length; ++i)
    if ((unsigned char)d[i] > 0x7f) return REJECT_NOT_ASCII;
  for (int op = 0; op < OP_COUNT; ++op) {
    if (op == OP_SET_NAV) continue;
    const char* name = OP_NAMES[op];
    if ((int)strlen(name) == length && memcmp(name, d, length) == 0) {
      out->op = (Op)op;
      out->steering_deg = 0;
      out->throttle_pct = 0;
      return ACCEPTED;
    }
  }
  if (length < 6 || memcmp(d, "setNav", 6) != 0) return REJECT_UNKNOWN;
  return parseSetNav(d, length, out);
}

const char* opName(Op op) { return op < OP_COUNT ? OP_NAMES[op] : ""; }

const char* rejectName(Reject reason) {
  return reason < REJECT_COUNT ? REJECT_NAMES[reason] : "";
}

bool acknowledged(Op op) {
  return op == OP_RR_START || op == OP_RR_STOP || op == OP_RR_INIT || op == OP_RR_MAN2AUT ||
         op == OP_RR_AUT2MAN || op == OP_RR_RELAY_MAN || op == OP_RR_RELAY_AUT;
}

int formatAck(Op op, char* out) { return put(out, put(out, 0, "ACK "), opName(op)); }

int formatConnected(Op op, char* out) {
  return put(out, 0, op == OP_EB_CONNECT ? "EBconnected" : "RRconnected");
}

int formatData(const BoatData& d, char* out) {
  int n = putFixed7(out, 0, d.lon_e7);
  out[n++] = '/';
  n = putFixed7(out, n, d.lat_e7);
  out[n++] = '/';
  uint32_t speed = d.speed_cms < 0 ? 0u : (uint32_t)d.speed_cms;
  n = putUnsigned(out, n, speed / 100u, 1);
  out[n++] = '.';
  n = putUnsigned(out, n, speed % 100u, 2);
  out[n++] = '/';
  n = putUnsigned(out, n, wrap360(d.heading_deg), 1);
  if (d.heading_imu_deg >= 0) {
    out[n++] = '/';
    n = putUnsigned(out, n, wrap360(d.heading_imu_deg), 1);
    out[n++] = '/';
    n = put(out, n, d.status && *d.status ? d.status : "-");
  }
  return n;
}

}  // namespace fleet

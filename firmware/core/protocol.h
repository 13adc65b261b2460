// The thesis's plain-text UDP protocol (docs/protocol.md): parsing a datagram into a command,
// formatting the answers. Byte-identical to links/arduino.py; integers only.
#ifndef FLEET_PROTOCOL_H
#define FLEET_PROTOCOL_H

#include <stdint.h>

namespace fleet {

enum Op : uint8_t {
  OP_RR_CONNECT, OP_RR_START, OP_RR_STOP, OP_RR_GET_DATA, OP_RR_INIT, OP_SET_NAV,
  OP_RR_MAN2AUT, OP_RR_AUT2MAN, OP_RR_RELAY_MAN, OP_RR_RELAY_AUT, OP_EB_CONNECT,
  OP_EB_GET_DATA, OP_COUNT
};

enum Reject : uint8_t {
  ACCEPTED = 0, REJECT_OVERSIZED, REJECT_NOT_ASCII, REJECT_UNKNOWN, REJECT_MALFORMED,
  REJECT_OUT_OF_RANGE, REJECT_COUNT
};

struct Command {
  Op op;
  int8_t steering_deg;  // setNav only, + = starboard
  uint8_t throttle_pct;
};

// Parses one datagram of `length` bytes (not NUL-terminated). ACCEPTED fills `out`.
Reject parse(const char* datagram, int length, Command* out);

// The command's text (no terminator), e.g. "RRstart".
const char* opName(Op op);
// The reject reason's name as docs/protocol.md spells it, e.g. "out_of_range".
const char* rejectName(Reject reason);
bool acknowledged(Op op);  // the commands that change state answer "ACK <command>"

// Writers: each returns the reply's length; `out` holds at least MAX_REPLY bytes and gets a
// terminating NUL after the reply.
int formatAck(Op op, char* out);
int formatConnected(Op op, char* out);  // "RRconnected" / "EBconnected"

struct BoatData {
  int32_t lon_e7;
  int32_t lat_e7;        // degrees x 1e7
  int32_t speed_cms;     // speed over ground
  int16_t heading_deg;   // GPS course 0..359
  int16_t heading_imu_deg;  // compass 0..359; < 0: not reported (ego boat)
  const char* status;    // RR only: the flags of docs/protocol.md, "-" when none
};
int formatData(const BoatData& data, char* out);

}  // namespace fleet

#endif

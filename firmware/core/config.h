// Constants of both boards (thesis appendix B, docs/protocol.md). Times in milliseconds,
// angles in degrees: the board has no floating point to spare.
#ifndef FLEET_CONFIG_H
#define FLEET_CONFIG_H

#include <stdint.h>

namespace fleet {

const int MAX_DATAGRAM = 24;           // UDP_TX_PACKET_MAX_SIZE of the Arduino libraries
const int MAX_REPLY = 64;              // longest answer: RR_getData's
const int STEERING_LIMIT_DEG = 30;     // the handlebar's mechanical stop
const uint32_t CRANK_MS = 4000;        // RR_start(): the starter runs for four seconds
const uint32_t FAILSAFE_MS = 1500;     // no setNav for this long in automatic: idle, centre
const int32_t HANDLEBAR_RATE_MDEG_S = 45000;  // the handlebar motor's slew rate
const int32_t MDEG_PER_PULSE = 660;    // thesis 6.2.1: 0.66 degrees of handlebar per IR count
const int32_t COURSE_MIN_SPEED_CMS = 100;  // GPS course is kept below this speed (chapter 4)

// The steering initialisation (initCounter): drive to the left stop for two half sweeps
// (enough from anywhere), then count pulses back to the centre.
const uint32_t INIT_LEFT_MS =
    (uint32_t)(2L * 1000L * 1000L * STEERING_LIMIT_DEG / HANDLEBAR_RATE_MDEG_S);

}  // namespace fleet

#endif

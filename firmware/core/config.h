// Constants of both boards (thesis appendix B, docs/protocol.md): the one source. The Python
// side (links/board_config.py) mirrors every constant here under the same name, and
// tests/test_board_config.py parses this file to hold it to that. Times in milliseconds,
// angles in millidegrees or degrees: the board has no floating point to spare.
#ifndef FLEET_CONFIG_H
#define FLEET_CONFIG_H

#include <stdint.h>

namespace fleet {

const int MAX_DATAGRAM = 24;           // UDP_TX_PACKET_MAX_SIZE of the Arduino libraries
const int MAX_REPLY = 64;              // longest answer: RR_getData's
const uint16_t RR_UDP_PORT = 2390;     // the Rescuerunner's Wi-Fi shield listens here
const uint16_t EB_UDP_PORT = 2391;     // the ego boat's Ethernet shield listens here
// The boats' network (thesis 6.2: the router "Follow Me" on the ego boat): 192.168.0.x, the
// controller host (the ego boat's laptop) at .10, the ego boat's Ethernet shield at .100, the
// Rescuerunner's Wi-Fi shield at .101. A simulated fleet numbers board k from .101 on, a
// hundred boards to a subnet: 192.168.(k / 100).(101 + k % 100).
const uint8_t NET_OCTET_A = 192;
const uint8_t NET_OCTET_B = 168;
const uint8_t CONTROLLER_HOST = 10;
const uint8_t EB_HOST = 100;
const uint8_t RR_HOST = 101;
const int BOARDS_PER_SUBNET = 100;
const int STEERING_LIMIT_DEG = 30;     // the handlebar's mechanical stop
const uint32_t CRANK_MS = 4000;        // RR_start(): the starter runs for four seconds
const uint32_t FAILSAFE_MS = 1500;     // no setNav for this long in automatic: idle, centre
const int32_t HANDLEBAR_RATE_MDEG_S = 45000;  // the handlebar motor's slew rate
const int32_t MDEG_PER_PULSE = 660;    // thesis 6.2.1: 0.66 degrees of handlebar per IR count
const int32_t COURSE_MIN_SPEED_CMS = 100;  // GPS course is kept below this speed (chapter 4)

// potentiometerDefine.h: percToOhm = 0.036 pct + 0.9, ohmToByte = (ohm - 0.0957) / 0.0308
// truncated, in 1e-4 ohm so that it needs no floating point.
const int32_t POT_E4_OHM_PER_PCT = 360;
const int32_t POT_E4_OHM_IDLE = 9000;   // the idle resistance at which the engine can start
const int32_t POT_E4_OHM_OFFSET = 957;
const int32_t POT_E4_OHM_PER_BYTE = 308;

// The steering initialisation (initCounter): drive to the left stop for two half sweeps
// (enough from anywhere), then count pulses back to the centre.
const uint32_t INIT_LEFT_MS =
    (uint32_t)(2L * 1000L * 1000L * STEERING_LIMIT_DEG / HANDLEBAR_RATE_MDEG_S);

// The IMU stick (thesis chapter 4): read over I2C every IMU_PERIOD_MS, its chips' scales, and
// the constants of the processing (vessels/compass.py mirrors firmware/core/compass.cpp).
const uint32_t IMU_PERIOD_MS = 20;            // the stick read at 50 Hz
const uint8_t ADXL345_ADDRESS = 0x53;         // the accelerometer (ALT ADDRESS low)
const uint8_t ITG3200_ADDRESS = 0x68;         // the gyroscope (AD0 low)
const uint8_t HMC5843_ADDRESS = 0x1E;         // the magnetometer
const int32_t ACC_E7_G_PER_LSB = 39063;       // Eq. 4.1's gamma = 0.0039063 g per LSB
const int16_t ACC_MAX_COUNTS = 4095;          // full resolution at +-16 g: 13 bits
const int32_t GYRO_E3_LSB_PER_DPS = 14375;    // ITG3200: 14.375 LSB per deg/s, +-2000 deg/s
const int16_t GYRO_MAX_COUNTS = 32767;
const int16_t MAG_LSB_PER_GAUSS = 1300;       // HMC5843 at gain 1 (+-1.0 Ga)
const int16_t MAG_MAX_COUNTS = 2047;          // its output -2048..2047
const int16_t MAG_OVERFLOW_COUNTS = -4096;    // what it reads when the field overflows
const int32_t IMU_LP_ALPHA_PERMILLE = 500;    // Eq. 4.15's alpha (the thesis's 0.5)
const int32_t IMU_COMPLEMENTARY_PERMILLE = 980;  // Eqs. 4.16-4.17's beta and zeta
const int16_t IMU_STUCK_SAMPLES = 50;         // gyro registers unchanged this long: stuck

}  // namespace fleet

#endif

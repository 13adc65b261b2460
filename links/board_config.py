"""The boards' constants, mirrored from firmware/core/config.h (the one source) under the
same names; tests/test_board_config.py parses config.h and holds every constant here to it.
Everything Python that models the boards, codes their protocol or drives their firmware takes
these (and derives its SI values from them)."""

MAX_DATAGRAM = 24  # bytes: UDP_TX_PACKET_MAX_SIZE of the Arduino WiFi and Ethernet libraries
MAX_REPLY = 64  # bytes: the longest answer, a Rescuerunner's data line, is 46
RR_UDP_PORT = 2390  # the Rescuerunner's Wi-Fi shield
EB_UDP_PORT = 2391  # the ego boat's Ethernet shield
# The boats' network, 192.168.0.x: the controller host .10, the ego boat .100, the
# Rescuerunner .101; a simulated fleet's board k at 192.168.(k // 100).(101 + k % 100).
NET_OCTET_A = 192
NET_OCTET_B = 168
CONTROLLER_HOST = 10
EB_HOST = 100
RR_HOST = 101
BOARDS_PER_SUBNET = 100
STEERING_LIMIT_DEG = 30  # the handlebar's mechanical stop
CRANK_MS = 4000  # RR_start(): the starter runs for four seconds
FAILSAFE_MS = 1500  # no setNav for this long in automatic: idle, centre
HANDLEBAR_RATE_MDEG_S = 45000  # the handlebar motor's slew rate
MDEG_PER_PULSE = 660  # thesis 6.2.1: 0.66 degrees of handlebar per IR count
COURSE_MIN_SPEED_CMS = 100  # GPS course is kept below this speed (chapter 4)
# potentiometerDefine.h in 1e-4 ohm: percToOhm = 0.036 pct + 0.9, ohmToByte = (ohm - 0.0957)
# / 0.0308, truncated.
POT_E4_OHM_PER_PCT = 360
POT_E4_OHM_IDLE = 9000
POT_E4_OHM_OFFSET = 957
POT_E4_OHM_PER_BYTE = 308
# The steering initialisation: to the left stop for two half sweeps, then count back.
INIT_LEFT_MS = 2 * 1000 * 1000 * STEERING_LIMIT_DEG // HANDLEBAR_RATE_MDEG_S
# The IMU stick (thesis chapter 4): read every IMU_PERIOD_MS; its chips' I2C addresses and
# scales; the processing's constants (vessels.compass, firmware/core/compass.cpp).
IMU_PERIOD_MS = 20
ADXL345_ADDRESS = 0x53
ITG3200_ADDRESS = 0x68
HMC5843_ADDRESS = 0x1E
ACC_E7_G_PER_LSB = 39063  # thesis Eq. 4.1: gamma = 0.0039063 g per LSB
ACC_MAX_COUNTS = 4095  # ADXL345 at full resolution, +-16 g
GYRO_E3_LSB_PER_DPS = 14375  # ITG3200: 14.375 LSB per deg/s
GYRO_MAX_COUNTS = 32767
MAG_LSB_PER_GAUSS = 1300  # HMC5843 at gain 1 (+-1.0 Ga)
MAG_MAX_COUNTS = 2047
MAG_OVERFLOW_COUNTS = -4096
IMU_LP_ALPHA_PERMILLE = 500  # Eq. 4.15's alpha
IMU_COMPLEMENTARY_PERMILLE = 980  # Eqs. 4.16-4.17's beta and zeta
IMU_STUCK_SAMPLES = 50  # gyro registers unchanged this many samples: stuck

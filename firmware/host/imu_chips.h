/* The IMU stick's three chips as register files on an I2C bus, for the host SITL process and
 * the simavr bridge alike (C and C++): the ADXL345 (0x53), ITG3200 (0x68) and HMC5843 (0x1E)
 * answer their addresses, take register writes, and are read from a register on with the
 * pointer advancing; the simulator sets a sample's nine counts (sim line "I ax ay az gx gy gz
 * mx my mz", docs/firmware.md) into each chip's data registers in its own byte order, or
 * takes the stick off the bus ("I off": nothing answers). */
#ifndef FLEET_IMU_CHIPS_H
#define FLEET_IMU_CHIPS_H

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

enum { IMU_ADXL345, IMU_ITG3200, IMU_HMC5843, IMU_CHIPS };
static const uint8_t imu_chip_address[IMU_CHIPS] = {0x53, 0x68, 0x1E};

typedef struct {
  uint8_t reg[IMU_CHIPS][64];
  int on_bus;
} imu_chips_t;

static inline void imu_chips_init(imu_chips_t* c) {
  memset(c, 0, sizeof *c);
  c->reg[IMU_ADXL345][0x00] = 0xE5; /* DEVID */
  c->reg[IMU_ITG3200][0x00] = 0x68; /* WHO_AM_I */
  c->reg[IMU_HMC5843][0x0A] = 'H';  /* identification A..C */
  c->reg[IMU_HMC5843][0x0B] = '4';
  c->reg[IMU_HMC5843][0x0C] = '3';
  c->on_bus = 1;
}

/* The chip at a 7-bit address, or -1 when none answers it. */
static inline int imu_chip_at(const imu_chips_t* c, uint8_t address) {
  for (int k = 0; c->on_bus && k < IMU_CHIPS; ++k)
    if (imu_chip_address[k] == address) return k;
  return -1;
}

static inline uint8_t imu_chip_read(const imu_chips_t* c, int chip, uint8_t reg) {
  return c->reg[chip][reg & 63];
}

static inline void imu_chip_write(imu_chips_t* c, int chip, uint8_t reg, uint8_t value) {
  c->reg[chip][reg & 63] = value;
}

static inline void put_be(uint8_t* at, int v) { at[0] = (uint8_t)((v >> 8) & 0xff); at[1] = (uint8_t)(v & 0xff); }
static inline void put_le(uint8_t* at, int v) { at[0] = (uint8_t)(v & 0xff); at[1] = (uint8_t)((v >> 8) & 0xff); }

/* An "I" sim line's argument: nine integers, or "off". 0 when it is neither. */
static inline int imu_chips_set(imu_chips_t* c, const char* arg) {
  if (!strncmp(arg, "off", 3)) {
    c->on_bus = 0;
    return 1;
  }
  long v[9];
  char* end = (char*)arg;
  for (int a = 0; a < 9; ++a) {
    const char* from = end;
    v[a] = strtol(from, &end, 10);
    if (end == from || v[a] < -32768 || v[a] > 32767) return 0;
  }
  c->on_bus = 1;
  for (int a = 0; a < 3; ++a) {
    put_le(&c->reg[IMU_ADXL345][0x32 + 2 * a], (int)v[a]);     /* DATAX0.. little-endian */
    put_be(&c->reg[IMU_ITG3200][0x1D + 2 * a], (int)v[3 + a]); /* GYRO_XOUT_H.. */
    put_be(&c->reg[IMU_HMC5843][0x03 + 2 * a], (int)v[6 + a]); /* X, Y, Z MSB first */
  }
  return 1;
}

#endif

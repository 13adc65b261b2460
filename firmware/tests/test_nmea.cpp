#include <gtest/gtest.h>

#include <string>

#include "nmea.h"

using namespace fleet;

static Sentence feed(NmeaReader& r, const std::string& s, Fix* f) {
  Sentence last = SENTENCE_NONE;
  for (char c : s) {
    Sentence got = r.feed(c, f);
    if (got != SENTENCE_NONE) last = got;
  }
  return last;
}

TEST(Nmea, RmcGivesPositionSpeedAndCourse) {
  NmeaReader r;
  Fix f;
  ASSERT_EQ(feed(r, "$GPRMC,120000.00,A,5740.452000,N,01150.310000,E,9.72,123.4,131226,,,A*62\r\n", &f),
            SENTENCE_RMC);
  EXPECT_EQ(f.lat_e7, 576742000);
  EXPECT_EQ(f.lon_e7, 118385000);
  EXPECT_EQ(f.speed_cms, 500);  // 9.72 kn
  EXPECT_EQ(f.course_deg, 123);
  EXPECT_TRUE(f.position_valid);
}

TEST(Nmea, BadChecksumNoFixAndJunkAreDropped) {
  NmeaReader r;
  Fix f;
  EXPECT_EQ(feed(r, "$GPRMC,120000.00,A,5740.452000,N,01150.310000,E,9.72,123.4,131226,,,A*63\r\n", &f),
            SENTENCE_NONE);
  EXPECT_EQ(feed(r, "$GPRMC,120000.00,V,,,,,,,131226,,,N*7B\r\n", &f), SENTENCE_NO_FIX);
  EXPECT_EQ(feed(r, "garbage\r\n$GP" + std::string(200, 'x') + "\r\n", &f), SENTENCE_NONE);
  EXPECT_EQ(r.dropped(), 2);
  EXPECT_FALSE(f.position_valid);
  EXPECT_EQ(feed(r, "$GPRMC,120000.00,A,5740.452000,N,0115", &f), SENTENCE_NONE);  // cut off
  EXPECT_EQ(feed(r, "$GPGGA,120000,5740.452000,N,01150.310000,E,1,10,0.9,0.0,M,0.0,M,,*7B\r\n",
                 &f), SENTENCE_GGA);  // ... by the next sentence: the cut one is dropped
  EXPECT_EQ(r.dropped(), 3);
}

TEST(Nmea, GgaSouthWestAndHdt) {
  NmeaReader r;
  Fix f;
  ASSERT_EQ(feed(r, "$GPGGA,120000,3354.000006,S,01830.000000,W,1,08,0.9,1.0,M,0.0,M,,*73\r\n", &f),
            SENTENCE_GGA);
  EXPECT_EQ(f.lat_e7, -339000001);
  EXPECT_EQ(f.lon_e7, -185000000);
  ASSERT_EQ(feed(r, "$HCHDT,359.6,T*20\r\n", &f), SENTENCE_HDT);
  EXPECT_EQ(f.heading_deg, 0);
}

TEST(Nmea, GgaSatellitesHdopAndVtgCourseSpeed) {
  NmeaReader r;
  Fix f;
  ASSERT_EQ(feed(r, "$GPGGA,120000,5740.452000,N,01150.310000,E,1,10,0.9,0.0,M,0.0,M,,*7B\r\n",
                 &f), SENTENCE_GGA);
  EXPECT_EQ(f.satellites, 10);
  EXPECT_EQ(f.hdop_e1, 9);
  ASSERT_EQ(feed(r, "$GPVTG,123.4,T,,M,9.72,N,18.00,K,A*3C\r\n", &f), SENTENCE_VTG);
  EXPECT_EQ(f.course_deg, 123);
  EXPECT_EQ(f.speed_cms, 500);
  EXPECT_EQ(feed(r, "$GPVTG,,T,,M,,N,,K,N*2C\r\n", &f), SENTENCE_NO_FIX);
  EXPECT_EQ(feed(r, "$GPGGA,120000,,,,,0,00,99.9,,M,,M,,*72\r\n", &f), SENTENCE_NO_FIX);
  EXPECT_EQ(r.dropped(), 0);
}

TEST(Nmea, DegreesBeyondTheGlobeAreRejected) {  // found by fuzz_nmea: 501 degrees overflowed
  NmeaReader r;
  Fix f;
  EXPECT_EQ(feed(r, "$GPGGA,120000,3354.000006,S,50130.000000,W,1,08,0.9,1.0,M,0.0,M,,*7E\r\n", &f),
            SENTENCE_NONE);
  EXPECT_FALSE(f.position_valid);
}

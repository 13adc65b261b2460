#include <gtest/gtest.h>

#include <string>

#include "config.h"
#include "protocol.h"

using namespace fleet;

static Reject parseText(const std::string& s, Command* c) { return parse(s.data(), (int)s.size(), c); }

TEST(Protocol, EveryPlainCommandParsesExactly) {
  for (int op = 0; op < OP_COUNT; ++op) {
    if (op == OP_SET_NAV) continue;
    Command c;
    ASSERT_EQ(parseText(opName((Op)op), &c), ACCEPTED) << opName((Op)op);
    EXPECT_EQ(c.op, op);
    EXPECT_EQ(parseText(std::string(opName((Op)op)) + "X", &c), REJECT_UNKNOWN);
  }
}

TEST(Protocol, SetNavSignedSteeringAndThrottle) {
  Command c;
  ASSERT_EQ(parseText("setNav-20/030", &c), ACCEPTED);
  EXPECT_EQ(c.steering_deg, -20);
  EXPECT_EQ(c.throttle_pct, 30);
  ASSERT_EQ(parseText("setNav030/100", &c), ACCEPTED);
  EXPECT_EQ(c.steering_deg, 30);
  EXPECT_EQ(parseText("setNav031/050", &c), REJECT_OUT_OF_RANGE);
  EXPECT_EQ(parseText("setNav-31/050", &c), REJECT_OUT_OF_RANGE);
  EXPECT_EQ(parseText("setNav010/101", &c), REJECT_OUT_OF_RANGE);
  EXPECT_EQ(parseText("setNav25/050", &c), REJECT_MALFORMED);
  EXPECT_EQ(parseText("setNav+25/050", &c), REJECT_MALFORMED);
  EXPECT_EQ(parseText("setNav-20/030\n", &c), REJECT_MALFORMED);
  EXPECT_EQ(parseText("setNav", &c), REJECT_MALFORMED);
}

TEST(Protocol, OversizedAndNonAsciiAreRejected) {
  Command c;
  EXPECT_EQ(parseText(std::string(25, 'A'), &c), REJECT_OVERSIZED);
  EXPECT_EQ(parseText(std::string(24, 'A'), &c), REJECT_UNKNOWN);
  EXPECT_EQ(parseText("RRstart\xff", &c), REJECT_NOT_ASCII);
  EXPECT_EQ(parseText("", &c), REJECT_UNKNOWN);
}

TEST(Protocol, RepliesAreByteIdenticalToThePythonCodec) {
  char out[MAX_REPLY];
  BoatData rr = {118385000, 576742000, 535, 123, 125, "EAS"};
  formatData(rr, out);
  EXPECT_STREQ(out, "11.8385000/57.6742000/5.35/123/125/EAS");
  BoatData south = {-705, -339000001, 7, 0, 359, "-"};
  formatData(south, out);
  EXPECT_STREQ(out, "-0.0000705/-33.9000001/0.07/0/359/-");
  BoatData eb = {118385000, 576742000, 1234, 359, -1, 0};
  EXPECT_EQ(formatData(eb, out), 31);
  EXPECT_STREQ(out, "11.8385000/57.6742000/12.34/359");
  formatAck(OP_RR_RELAY_AUT, out);
  EXPECT_STREQ(out, "ACK RRrelayAut");
  formatConnected(OP_EB_CONNECT, out);
  EXPECT_STREQ(out, "EBconnected");
}

#include <gtest/gtest.h>

#include "boards.h"
#include "fake_hardware.h"

using namespace fleet;

TEST(Boards, PotentiometerMappingOfAppendixB) {
  EXPECT_EQ(throttlePctToPotByte(0), 26);  // 0.9 ohm: idle, the engine can start
  EXPECT_EQ(throttlePctToPotByte(50), 84);
  EXPECT_EQ(throttlePctToPotByte(100), 142);
}

TEST(Boards, EngineCranksFourSecondsThenRuns) {
  FakeHardware hw;
  Rescuerunner rr(hw);
  rr.begin();
  hw.inbox.push_back("RRstart");
  rr.loop();
  EXPECT_EQ(hw.replies.back(), "ACK RRstart");
  EXPECT_TRUE(hw.relays[RELAY_STARTER]);
  hw.now_ms = 3999;
  rr.loop();
  EXPECT_EQ(rr.engine(), Rescuerunner::ENGINE_CRANKING);
  hw.now_ms = 4000;
  rr.loop();
  EXPECT_EQ(rr.engine(), Rescuerunner::ENGINE_RUNNING);
  EXPECT_FALSE(hw.relays[RELAY_STARTER]);
  EXPECT_TRUE(hw.relays[RELAY_IGNITION]);
}

TEST(Boards, FailsafeIdlesAndCentresWhenSetNavStops) {
  FakeHardware hw;
  Rescuerunner rr(hw);
  rr.begin();
  hw.inbox = {"RRstart"};
  rr.loop();
  hw.now_ms = 4000;
  hw.inbox = {"RRrelayAut", "RR_Man2Aut", "setNav010/040"};
  rr.loop();
  EXPECT_EQ(hw.pot, throttlePctToPotByte(40));
  EXPECT_EQ(hw.motor, 1);  // chasing +10 degrees from the centre
  hw.now_ms = 4000 + FAILSAFE_MS + 1;
  rr.loop();
  EXPECT_TRUE(rr.failsafe());
  EXPECT_EQ(hw.pot, throttlePctToPotByte(0));
  hw.inbox = {"setNav010/040"};
  rr.loop();
  EXPECT_FALSE(rr.failsafe());
}

TEST(Boards, SteeringInitSweepsLeftThenCountsToCentre) {
  FakeHardware hw;
  Rescuerunner rr(hw);
  rr.begin();
  hw.inbox = {"RRinit"};
  rr.loop();
  EXPECT_EQ(hw.motor, -1);
  hw.now_ms = INIT_LEFT_MS;
  rr.loop();
  EXPECT_EQ(hw.motor, 1);
  hw.pulses += 44;  // 29.04 degrees: not yet at the centre
  rr.loop();
  EXPECT_FALSE(rr.steeringInitialised());
  hw.pulses += 1;  // 29.7: within half a pulse of it
  rr.loop();
  EXPECT_TRUE(rr.steeringInitialised());
  EXPECT_EQ(hw.motor, 0);  // steering is manual: the motor stops at the centre
}

TEST(Boards, RejectedDatagramsAreCountedNotAnswered) {
  FakeHardware hw;
  EgoBoat eb(hw);
  hw.inbox = {"RRstart", "setNav031/050", std::string(30, 'A'), "EBconnect"};
  eb.loop();
  EXPECT_EQ(eb.rejected(REJECT_UNKNOWN), 1);
  EXPECT_EQ(eb.rejected(REJECT_OUT_OF_RANGE), 1);
  EXPECT_EQ(eb.rejected(REJECT_OVERSIZED), 1);
  ASSERT_EQ(hw.replies.size(), 1u);
  EXPECT_EQ(hw.replies[0], "EBconnected");
}

#include "boards.h"

namespace fleet {

namespace {
const int MAX_DATAGRAMS_PER_LOOP = 8;  // bounds one loop() pass under a flood
const int32_t DEADBAND_MDEG = MDEG_PER_PULSE / 2;
}  // namespace

uint8_t throttlePctToPotByte(uint8_t throttle_pct) {
  int32_t ohm_e4 = POT_E4_OHM_PER_PCT * (int32_t)throttle_pct + POT_E4_OHM_IDLE;
  return (uint8_t)((ohm_e4 - POT_E4_OHM_OFFSET) / POT_E4_OHM_PER_BYTE);
}

void Board::readSensors() {
  for (int c = hw_.gpsRead(); c >= 0; c = hw_.gpsRead()) {
    Sentence s = gps_reader_.feed((char)c, &fix_);
    if ((s == SENTENCE_RMC || s == SENTENCE_VTG) && fix_.speed_cms >= COURSE_MIN_SPEED_CMS)
      course_deg_ = fix_.course_deg;
  }
}

bool Board::receiveOne() {
  char datagram[MAX_DATAGRAM + 1];
  int length = hw_.receive(datagram, sizeof datagram);
  if (length < 0) return false;
  Command cmd;
  // A datagram longer than the buffer arrives cut to it: MAX_DATAGRAM + 1 bytes say oversized.
  Reject why = parse(datagram, length, &cmd);
  if (why == ACCEPTED && !accepts(cmd.op)) why = REJECT_UNKNOWN;
  if (why != ACCEPTED) {
    if (rejected_[why] < 0xffff) ++rejected_[why];
    return true;
  }
  handle(cmd);
  return true;
}

// -- Rescuerunner --------------------------------------------------------------------------

void Rescuerunner::begin() {  // initRealy(): every relay to manual, throttle to minimum
  calibrated_ = loadCalibration(hw_, &compass_.calibration());
  imuBegin(hw_);  // a stick that does not answer shows as dropped samples
  for (int r = 0; r < RELAY_COUNT; ++r) hw_.setRelay((Relay)r, false);
  hw_.setSteeringMotor(0);
  pulses_seen_ = hw_.steeringPulses();
  driveOutputs();
}

void Rescuerunner::loop() {
  hw_.heartbeat();
  readSensors();
  uint32_t now = hw_.millis();
  readImu(now);
  countPulses();
  timers(now);
  for (int k = 0; k < MAX_DATAGRAMS_PER_LOOP && receiveOne(); ++k) {
  }
  driveOutputs();
}

void Rescuerunner::timers(uint32_t now) {
  if (engine_ == ENGINE_CRANKING && now - crank_start_ms_ >= CRANK_MS) {
    engine_ = ENGINE_RUNNING;
    hw_.setRelay(RELAY_STARTER, false);
  }
  if (init_ == INIT_TO_LEFT_STOP && now - init_start_ms_ >= INIT_LEFT_MS) {
    init_ = INIT_TO_CENTRE;  // at the stop: from here the pulses count the angle
    handlebar_mdeg_ = -1000L * STEERING_LIMIT_DEG;
  }
  if (init_ == INIT_TO_CENTRE && handlebar_mdeg_ >= -DEADBAND_MDEG) {  // within half a pulse
    init_ = INIT_NONE;
    initialised_ = true;
  }
  if (throttle_auto_ && !failsafe_ && now - last_set_nav_ms_ > failsafe_ms_) failsafe_ = true;
}

// On a fixed schedule every IMU_PERIOD_MS from the first read (a period missed whole restarts
// it from now), the fusion's dt taken on the schedule: a loop's jitter does not enter it.
void Rescuerunner::readImu(uint32_t now) {
  if (imu_started_ && (int32_t)(now - next_imu_ms_) < 0) return;
  uint32_t sample = !imu_started_ || now - next_imu_ms_ >= IMU_PERIOD_MS ? now : next_imu_ms_;
  imu_started_ = true;
  next_imu_ms_ = sample + IMU_PERIOD_MS;
  int16_t raw[9];
  bool answered = imuRead(hw_, raw);
  compass_.update(sample, answered, raw, fix_.speed_cms / 100.0f);
}

void Rescuerunner::countPulses() {
  uint32_t pulses = hw_.steeringPulses();
  int32_t fresh = (int32_t)(pulses - pulses_seen_);
  pulses_seen_ = pulses;
  int8_t direction = motor_ != 0 ? motor_ : last_motor_;
  handlebar_mdeg_ += direction * fresh * MDEG_PER_PULSE;
}

void Rescuerunner::handle(const Command& cmd) {
  char out[MAX_REPLY];
  uint32_t now = hw_.millis();
  switch (cmd.op) {
    case OP_RR_CONNECT:
      reply(out, formatConnected(cmd.op, out));
      return;
    case OP_RR_GET_DATA: {
      char flags[8];
      int16_t heading = compass_.headingDeg();
      BoatData d = {fix_.lon_e7, fix_.lat_e7, fix_.speed_cms, course_deg_,
                    (int16_t)(heading < 0 ? 0 : heading), status(flags)};
      reply(out, formatData(d, out));
      return;
    }
    case OP_SET_NAV:  // unacknowledged, as in the thesis
      steering_deg_ = cmd.steering_deg;
      throttle_cmd_pct_ = cmd.throttle_pct;
      last_set_nav_ms_ = now;
      failsafe_ = false;
      return;
    case OP_RR_START:
      if (engine_ == ENGINE_OFF) {
        engine_ = ENGINE_CRANKING;
        crank_start_ms_ = now;
        hw_.setRelay(RELAY_IGNITION, true);
        hw_.setRelay(RELAY_STARTER, true);
      }
      break;
    case OP_RR_STOP:
      engine_ = ENGINE_OFF;
      hw_.setRelay(RELAY_STARTER, false);
      hw_.setRelay(RELAY_IGNITION, false);
      break;
    case OP_RR_INIT:
      initialised_ = false;
      init_ = INIT_TO_LEFT_STOP;
      init_start_ms_ = now;
      break;
    case OP_RR_MAN2AUT:
    case OP_RR_AUT2MAN:
      steering_auto_ = cmd.op == OP_RR_MAN2AUT;
      hw_.setRelay(RELAY_STEERING_AUTO, steering_auto_);
      break;
    case OP_RR_RELAY_AUT:
    case OP_RR_RELAY_MAN:
      throttle_cmd_pct_ = 0;  // "set minimum throttle" before switching the relays
      driveOutputs();
      throttle_auto_ = cmd.op == OP_RR_RELAY_AUT;
      hw_.setRelay(RELAY_THROTTLE_AUTO, throttle_auto_);
      last_set_nav_ms_ = now;
      break;
    default:
      return;
  }
  reply(out, formatAck(cmd.op, out));
}

int8_t Rescuerunner::handlebarTargetDeg() const {
  if (init_ == INIT_TO_LEFT_STOP) return -STEERING_LIMIT_DEG;
  if (init_ == INIT_TO_CENTRE) return 0;
  return failsafe_ ? 0 : steering_deg_;
}

uint8_t Rescuerunner::throttlePct() const {
  if (!throttle_auto_ || failsafe_ || engine_ != ENGINE_RUNNING) return 0;
  return throttle_cmd_pct_;
}

void Rescuerunner::driveOutputs() {
  int16_t pot = throttlePctToPotByte(throttlePct());
  if (pot != pot_written_) {
    hw_.writePot((uint8_t)pot);
    pot_written_ = pot;
  }
  int8_t motor = 0;
  if (init_ == INIT_TO_LEFT_STOP) {
    motor = -1;
  } else if (init_ == INIT_TO_CENTRE) {
    motor = 1;
  } else if (steering_auto_) {  // chase the target, within half a pulse
    int32_t error = 1000L * handlebarTargetDeg() - handlebar_mdeg_;
    motor = error > DEADBAND_MDEG ? 1 : (error < -DEADBAND_MDEG ? -1 : 0);
  }
  if (motor != motor_) {
    if (motor_ != 0) last_motor_ = motor_;
    motor_ = motor;
    hw_.setSteeringMotor(motor);
  }
}

const char* Rescuerunner::status(char* out) const {
  int n = 0;
  if (engine_ == ENGINE_CRANKING) out[n++] = 'K';
  if (engine_ == ENGINE_RUNNING) out[n++] = 'E';
  if (throttle_auto_) out[n++] = 'A';
  if (steering_auto_) out[n++] = 'S';
  if (initialised_) out[n++] = 'I';
  if (failsafe_) out[n++] = 'F';
  if (n == 0) out[n++] = '-';
  out[n] = '\0';
  return out;
}

// -- EgoBoat -------------------------------------------------------------------------------

void EgoBoat::loop() {
  hw_.heartbeat();
  readSensors();
  for (int k = 0; k < MAX_DATAGRAMS_PER_LOOP && receiveOne(); ++k) {
  }
}

void EgoBoat::handle(const Command& cmd) {
  char out[MAX_REPLY];
  if (cmd.op == OP_EB_CONNECT) {
    reply(out, formatConnected(cmd.op, out));
    return;
  }
  BoatData d = {fix_.lon_e7, fix_.lat_e7, fix_.speed_cms, course_deg_, -1, 0};
  reply(out, formatData(d, out));
}

}  // namespace fleet

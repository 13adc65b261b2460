// The boards' firmware as a host process (software in the loop): the same core as the
// Mega 2560 build, with the packet transport on a real UDP socket and the pins, pulses and
// serial sensors behind a second "sim" socket through which a simulator feeds sensor data
// and reads the actuator outputs. See docs/firmware.md for the sim interface.
//
//   sitl --role rr|eb [--port P] [--sim-port S] [--clock wall|sim] [--failsafe-ms N]
//        [--eeprom HEX]
//
// --eeprom: the EEPROM's first bytes, in hex (the IMU's calibration block, compass.h).
// Port 0 takes any free port; the first line on stdout names the ports bound.
//
// Both sockets bind 127.0.0.1. With --clock sim the firmware's millis() is whatever the last
// "T <ms>" said, and loop() runs once per "T": runs are reproducible step for step.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "boards.h"
#include "imu_chips.h"
#include "sim_lines.h"

namespace {

volatile sig_atomic_t g_stop = 0;
void onSignal(int) { g_stop = 1; }

const int QUEUE = 4096;  // serial receive buffers, as a UART's ring buffer

struct Queue {
  char data[QUEUE];
  int head = 0, tail = 0;
  void push(const char* s, int n) {
    for (int i = 0; i < n; ++i) {
      int next = (tail + 1) % QUEUE;
      if (next == head) return;  // full: characters are lost, as on a real UART
      data[tail] = s[i];
      tail = next;
    }
  }
  int pop() {
    if (head == tail) return -1;
    int c = (unsigned char)data[head];
    head = (head + 1) % QUEUE;
    return c;
  }
};

int bindUdp(int port) {
  int fd = socket(AF_INET, SOCK_DGRAM, 0);
  if (fd < 0) return -1;
  sockaddr_in a;
  memset(&a, 0, sizeof a);
  a.sin_family = AF_INET;
  a.sin_port = htons((uint16_t)port);
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (bind(fd, (sockaddr*)&a, sizeof a) != 0) {
    close(fd);
    return -1;
  }
  return fd;
}

int boundPort(int fd) {
  sockaddr_in a;
  socklen_t len = sizeof a;
  getsockname(fd, (sockaddr*)&a, &len);
  return ntohs(a.sin_port);
}

uint32_t wallMillis() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (uint32_t)(ts.tv_sec * 1000u + ts.tv_nsec / 1000000);
}

class HostHardware : public fleet::Hardware {
 public:
  HostHardware(int protocol_fd, bool sim_clock) : fd_(protocol_fd), sim_clock_(sim_clock) {
    start_ms_ = wallMillis();
    imu_chips_init(&imu_);
    memset(eeprom_, 0xff, sizeof eeprom_);  // an erased EEPROM
  }
  uint32_t millis() override { return now(); }
  uint32_t now() const { return sim_clock_ ? sim_ms_ : wallMillis() - start_ms_; }
  void setRelay(fleet::Relay r, bool on) override { relays_[r] = on; }
  void writePot(uint8_t wiper) override { pot_ = wiper; }
  void setSteeringMotor(int8_t d) override { motor_ = d; }
  uint32_t steeringPulses() override { return pulses_; }
  int gpsRead() override { return gps_.pop(); }
  bool i2cWrite(uint8_t address, uint8_t reg, uint8_t value) override {
    int chip = imu_chip_at(&imu_, address);
    if (chip >= 0) imu_chip_write(&imu_, chip, reg, value);
    return chip >= 0;
  }
  bool i2cRead(uint8_t address, uint8_t reg, uint8_t* data, uint8_t length) override {
    int chip = imu_chip_at(&imu_, address);
    for (int i = 0; chip >= 0 && i < length; ++i) data[i] = imu_chip_read(&imu_, chip, reg + i);
    return chip >= 0;
  }
  void heartbeat() override { ++loops_; }
  void eepromRead(uint16_t offset, uint8_t* data, uint16_t length) override {
    for (uint16_t i = 0; i < length; ++i) data[i] = eeprom_[(offset + i) % sizeof eeprom_];
  }
  int receive(char* buffer, int capacity) override {
    sender_len_ = sizeof sender_;
    ssize_t n = recvfrom(fd_, buffer, (size_t)capacity, MSG_DONTWAIT, (sockaddr*)&sender_,
                         &sender_len_);
    return n < 0 ? -1 : (int)n;
  }
  void reply(const char* data, int length) override {
    sendto(fd_, data, (size_t)length, 0, (sockaddr*)&sender_, sender_len_);
  }

  int fd_;
  bool sim_clock_;
  uint32_t start_ms_ = 0, sim_ms_ = 0, pulses_ = 0, loops_ = 0;
  bool relays_[fleet::RELAY_COUNT] = {false};
  uint8_t pot_ = 0;
  int8_t motor_ = 0;
  Queue gps_;
  imu_chips_t imu_;
  uint8_t eeprom_[4096];  // the Mega 2560's
  sockaddr_in sender_;
  socklen_t sender_len_ = sizeof sender_;
};

int rejectedText(const fleet::Board& b, char* out, int cap) {
  int n = 0;
  for (int r = fleet::REJECT_OVERSIZED; r < fleet::REJECT_COUNT; ++r)
    n += snprintf(out + n, (size_t)(cap - n), " rejected_%s=%u", fleet::rejectName((fleet::Reject)r),
                  (unsigned)b.rejected((fleet::Reject)r));
  return n;
}

// The outputs line answered to every "T": key=value pairs, see docs/firmware.md.
int outputs(const HostHardware& hw, const fleet::Board& b, const fleet::Rescuerunner* rr,
            char* out, int cap) {
  int n = snprintf(out, (size_t)cap, "t=%u loops=%u", (unsigned)hw.now(), (unsigned)hw.loops_);
  if (rr) {
    char flags[8];
    n += snprintf(out + n, (size_t)(cap - n),
                  " ignition=%d starter=%d throttle_auto=%d steering_auto=%d pot=%u motor=%d"
                  " target_deg=%d handlebar_mdeg=%ld init=%d status=%s",
                  hw.relays_[fleet::RELAY_IGNITION], hw.relays_[fleet::RELAY_STARTER],
                  hw.relays_[fleet::RELAY_THROTTLE_AUTO], hw.relays_[fleet::RELAY_STEERING_AUTO],
                  (unsigned)hw.pot_, hw.motor_, rr->handlebarTargetDeg(),
                  (long)rr->handlebarMdeg(), (int)rr->initPhase(), rr->status(flags));
  }
  n += rejectedText(b, out + n, cap - n);
  if (rr) {
    const fleet::TiltCompass& c = rr->compass();
    n += snprintf(out + n, (size_t)(cap - n), " heading_deg=%d calibrated=%d", c.headingDeg(),
                  rr->calibrated());
    for (int r = 0; r < fleet::DROP_COUNT; ++r)
      n += snprintf(out + n, (size_t)(cap - n), " imu_dropped_%s=%u",
                    fleet::dropName((fleet::ImuDrop)r), (unsigned)c.dropped((fleet::ImuDrop)r));
  }
  n += snprintf(out + n, (size_t)(cap - n), " nmea_dropped=%u\n", (unsigned)b.nmeaDropped());
  return n;
}

int usage() {
  fprintf(stderr,
          "usage: sitl --role rr|eb [--port P] [--sim-port S] [--clock wall|sim] "
          "[--failsafe-ms N] [--eeprom HEX]\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  const char* role = 0;
  const char* clock = "wall";
  int port = -1, sim_port = -1;
  long failsafe_ms = fleet::FAILSAFE_MS;
  const char* eeprom = "";
  for (int i = 1; i < argc; ++i) {
    const char* a = argv[i];
    const char* v = i + 1 < argc ? argv[i + 1] : 0;
    if (!v) return usage();
    if (!strcmp(a, "--role")) role = v;
    else if (!strcmp(a, "--port")) port = atoi(v);
    else if (!strcmp(a, "--sim-port")) sim_port = atoi(v);
    else if (!strcmp(a, "--clock")) clock = v;
    else if (!strcmp(a, "--failsafe-ms")) failsafe_ms = atol(v);
    else if (!strcmp(a, "--eeprom")) eeprom = v;
    else return usage();
    ++i;
  }
  bool is_rr = role && !strcmp(role, "rr");
  if (!role || (!is_rr && strcmp(role, "eb")) || (strcmp(clock, "wall") && strcmp(clock, "sim")) ||
      failsafe_ms <= 0)
    return usage();
  if (port < 0) port = is_rr ? fleet::RR_UDP_PORT : fleet::EB_UDP_PORT;
  if (sim_port < 0) sim_port = port == 0 ? 0 : port + 1000;  // 0: any free port
  if (port < 0 || port > 65535 || sim_port < 0 || sim_port > 65535) return usage();

  int fd = bindUdp(port), sim_fd = bindUdp(sim_port);
  if (fd < 0 || sim_fd < 0) {
    fprintf(stderr, "sitl: cannot bind 127.0.0.1:%d and :%d\n", port, sim_port);
    return 1;
  }
  signal(SIGINT, onSignal);
  signal(SIGTERM, onSignal);
  bool sim_clock = !strcmp(clock, "sim");
  HostHardware hw(fd, sim_clock);
  size_t hex = strlen(eeprom);
  if (hex % 2 || hex / 2 > sizeof hw.eeprom_ || strspn(eeprom, "0123456789abcdefABCDEF") != hex)
    return usage();
  for (size_t i = 0; i < hex / 2; ++i) {
    char byte[3] = {eeprom[2 * i], eeprom[2 * i + 1], 0};
    hw.eeprom_[i] = (uint8_t)strtoul(byte, 0, 16);
  }
  fleet::Rescuerunner rr(hw, (uint32_t)failsafe_ms);
  fleet::EgoBoat eb(hw);
  fleet::Board& board = is_rr ? (fleet::Board&)rr : (fleet::Board&)eb;
  if (is_rr) rr.begin();
  printf("sitl %s: protocol 127.0.0.1:%d, sim 127.0.0.1:%d, clock %s\n", role, boundPort(fd),
         boundPort(sim_fd), clock);
  fflush(stdout);

  pollfd fds[2] = {{sim_fd, POLLIN, 0}, {fd, POLLIN, 0}};
  while (!g_stop) {
    // With the sim clock only the sim socket wakes the loop: protocol datagrams wait in the
    // socket until the next "T" runs loop().
    int ready = poll(fds, sim_clock ? 1 : 2, sim_clock ? 200 : 1);
    if (ready < 0) continue;
    if (!sim_clock) {
      if (is_rr) rr.loop(); else eb.loop();
    }
    if (!(fds[0].revents & POLLIN)) continue;
    char msg[2048];
    sockaddr_in from;
    socklen_t from_len;
    if (!recv_sim_datagram(sim_fd, msg, sizeof msg, &from, &from_len)) continue;
    char* cursor = msg;
    char kind;
    const char* arg;
    while (next_sim_line(&cursor, &kind, &arg)) {
      if (kind == 'G') {
        hw.gps_.push(arg, (int)strlen(arg));
        hw.gps_.push("\r\n", 2);
      } else if (kind == 'I') {
        imu_chips_set(&hw.imu_, arg);
      } else if (kind == 'P') {
        hw.pulses_ += (uint32_t)strtoul(arg, 0, 10);
      } else if (kind == 'T' || kind == 'O') {  // O: the outputs, time unchanged
        if (kind == 'T' && sim_clock) {
          hw.sim_ms_ = (uint32_t)strtoul(arg, 0, 10);
          if (is_rr) rr.loop(); else eb.loop();
        }
        char out[768];
        int len = outputs(hw, board, is_rr ? &rr : 0, out, sizeof out);
        sendto(sim_fd, out, (size_t)len, 0, (sockaddr*)&from, from_len);
      }
    }
  }
  close(fd);
  close(sim_fd);
  return 0;
}

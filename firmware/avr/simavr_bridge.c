/* The AVR build of the firmware under simavr, behind the same two UDP sockets as the host
 * SITL process (docs/firmware.md): the protocol port carries datagrams, framed onto UART0 as
 * the serial-line transport does ("<length>:<bytes>"), each reply frame sent back to the
 * datagram's sender; the sim port takes the same lines as the SITL's (G, I, P, T, O) and
 * answers T and O with the outputs read off the pins and the SPI bus. The IMU stick's chips
 * answer on the AVR's TWI (I2C) bus (host/imu_chips.h); --eeprom loads the EEPROM's first
 * bytes (the IMU's calibration block) before the AVR starts.
 *
 *   simavr_bridge ELF --port P [--sim-port S] [--eeprom HEX]   (port 0: any free port)
 *
 * Simulated time runs only on "T <ms>" (cycle-exact: millis() follows the AVR's clock),
 * so a run is reproducible. Binds 127.0.0.1 only. */
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include "avr_eeprom.h"
#include "avr_ioport.h"
#include "avr_twi.h"
#include "avr_spi.h"
#include "avr_uart.h"
#include "sim_avr.h"
#include "sim_elf.h"
#include "imu_chips.h"
#include "sim_lines.h"

#define F_CPU 16000000u
#define PORTA_ADDR 0x22 /* data-space address of PORTA on the ATmega2560 */
#define PENDING 4096
#define PULSE_HALF_CYCLES 400u

/* Mega 2560 pins of avr/arduino_hardware.h: relays on PA0..PA3, motor left PA4, right PA5;
 * the steering pulse input is digital pin 2 = PE4. */
enum { RELAY_IGNITION, RELAY_STARTER, RELAY_THROTTLE, RELAY_PULLEY, MOTOR_LEFT, MOTOR_RIGHT,
       HEARTBEAT };

typedef struct {
  unsigned char data[PENDING];
  int head, tail;
  int xoff;
  avr_irq_t* input;
} uart_feed_t;

static volatile sig_atomic_t g_stop = 0;
static void on_signal(int s) { (void)s; g_stop = 1; }

static avr_t* g_avr;
static uart_feed_t g_uart[2];          /* 0: protocol, 1: GPS */
static int g_fd, g_sim_fd;
static struct sockaddr_in g_sender;
static socklen_t g_sender_len;
static int g_have_sender;
static char g_frame[1100];             /* the reply frame being read off UART0 */
static int g_frame_len;
static int g_pot = -1, g_spi_last = -1;
static imu_chips_t g_imu;
static unsigned long g_loops; /* heartbeat toggles: loop() passes */
static avr_irq_t* g_twi_in; /* the AVR's TWI input: the slaves' ACKs and data */
static int g_twi_chip = -1, g_twi_index; /* the addressed chip; bytes into its transfer */
static uint8_t g_twi_reg;

static void push(uart_feed_t* u, const char* s, int n) {
  for (int i = 0; i < n; ++i) {
    int next = (u->tail + 1) % PENDING;
    if (next == u->head) return;
    u->data[u->tail] = (unsigned char)s[i];
    u->tail = next;
  }
}

static void on_xon(struct avr_irq_t* irq, uint32_t value, void* param) {
  (void)irq; (void)value;
  ((uart_feed_t*)param)->xoff = 0;
}
static void on_xoff(struct avr_irq_t* irq, uint32_t value, void* param) {
  (void)irq; (void)value;
  ((uart_feed_t*)param)->xoff = 1;
}

/* UART0 output: "<length>:<bytes>\n" frames; each whole frame goes back as one datagram. */
static void on_uart0(struct avr_irq_t* irq, uint32_t value, void* param) {
  (void)irq; (void)param;
  if (g_frame_len < (int)sizeof g_frame) g_frame[g_frame_len++] = (char)value;
  char* colon = memchr(g_frame, ':', (size_t)g_frame_len);
  if (!colon) {
    if (g_frame_len > 4) g_frame_len = 0; /* not a frame: resynchronise */
    return;
  }
  int length = atoi(g_frame);
  int have = g_frame_len - (int)(colon + 1 - g_frame);
  if (have < length + 1) return; /* the bytes and the newline */
  if (g_have_sender)
    sendto(g_fd, colon + 1, (size_t)length, 0, (struct sockaddr*)&g_sender, g_sender_len);
  g_frame_len = 0;
}

static void on_heartbeat(struct avr_irq_t* irq, uint32_t value, void* param) {
  (void)irq; (void)value; (void)param;
  ++g_loops;
}

/* SPI: the potentiometer's byte follows its write command (0x11). */
static void on_spi(struct avr_irq_t* irq, uint32_t value, void* param) {
  (void)irq; (void)param;
  if (g_spi_last == 0x11) {
    g_pot = (int)(value & 0xff);
    g_spi_last = -1;
  } else {
    g_spi_last = (int)(value & 0xff);
  }
}

/* The TWI bus as the chips' side sees it: a START with an address selects a chip (ACK), the
 * first byte written sets its register pointer and the next are written to it, a read
 * answers the register at the pointer and advances it. Nothing answers a chip not there. */
static void on_twi(struct avr_irq_t* irq, uint32_t value, void* param) {
  (void)irq; (void)param;
  avr_twi_msg_irq_t v;
  v.u.v = value;
  if (v.u.twi.msg & TWI_COND_STOP) g_twi_chip = -1;
  if (v.u.twi.msg & TWI_COND_START) {
    g_twi_chip = imu_chip_at(&g_imu, (uint8_t)(v.u.twi.addr >> 1));
    g_twi_index = 0;
    if (g_twi_chip >= 0) avr_raise_irq(g_twi_in, avr_twi_irq_msg(TWI_COND_ACK, v.u.twi.addr, 1));
  }
  if (g_twi_chip < 0) return;
  if (v.u.twi.msg & TWI_COND_WRITE) {
    avr_raise_irq(g_twi_in, avr_twi_irq_msg(TWI_COND_ACK, v.u.twi.addr, 1));
    if (g_twi_index++ == 0) g_twi_reg = v.u.twi.data;
    else imu_chip_write(&g_imu, g_twi_chip, g_twi_reg++, v.u.twi.data);
  }
  if (v.u.twi.msg & TWI_COND_READ)
    avr_raise_irq(g_twi_in, avr_twi_irq_msg(TWI_COND_READ, v.u.twi.addr,
                                            imu_chip_read(&g_imu, g_twi_chip, g_twi_reg++)));
}

static void feed_uarts(void) {
  for (int u = 0; u < 2; ++u) {
    uart_feed_t* f = &g_uart[u];
    if (!f->xoff && f->head != f->tail) {
      avr_raise_irq(f->input, f->data[f->head]);
      f->head = (f->head + 1) % PENDING;
    }
  }
}

static int run_until(avr_cycle_count_t cycle) {
  while (g_avr->cycle < cycle) {
    feed_uarts();
    int state = avr_run(g_avr);
    if (state == cpu_Done || state == cpu_Crashed) return -1;
  }
  return 0;
}

static int bind_udp(int port) {
  int fd = socket(AF_INET, SOCK_DGRAM, 0);
  struct sockaddr_in a;
  memset(&a, 0, sizeof a);
  a.sin_family = AF_INET;
  a.sin_port = htons((uint16_t)port);
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (fd < 0 || bind(fd, (struct sockaddr*)&a, sizeof a) != 0) return -1;
  return fd;
}

static int bound_port(int fd) {
  struct sockaddr_in a;
  socklen_t len = sizeof a;
  getsockname(fd, (struct sockaddr*)&a, &len);
  return ntohs(a.sin_port);
}

static int outputs(char* out, int cap) {
  uint8_t porta = g_avr->data[PORTA_ADDR];
  int bit[6];
  for (int k = 0; k < 6; ++k) bit[k] = (porta >> k) & 1;
  int motor = bit[MOTOR_LEFT] ? -1 : (bit[MOTOR_RIGHT] ? 1 : 0);
  return snprintf(out, (size_t)cap,
                  "t=%llu cycles=%llu loops=%lu ignition=%d starter=%d throttle_auto=%d "
                  "steering_auto=%d pot=%d motor=%d\n",
                  (unsigned long long)(g_avr->cycle * 1000ull / F_CPU),
                  (unsigned long long)g_avr->cycle, g_loops, bit[RELAY_IGNITION],
                  bit[RELAY_STARTER], bit[RELAY_THROTTLE], bit[RELAY_PULLEY], g_pot, motor);
}

int main(int argc, char** argv) {
  const char* elf = NULL;
  const char* eeprom = "";
  int port = -1, sim_port = -1;
  for (int i = 1; i < argc; ++i) {
    if (!strcmp(argv[i], "--port") && i + 1 < argc) port = atoi(argv[++i]);
    else if (!strcmp(argv[i], "--sim-port") && i + 1 < argc) sim_port = atoi(argv[++i]);
    else if (!strcmp(argv[i], "--eeprom") && i + 1 < argc) eeprom = argv[++i];
    else if (argv[i][0] != '-' && !elf) elf = argv[i];
    else elf = NULL, i = argc;
  }
  size_t hex = strlen(eeprom);
  if (!elf || port < 0 || port > 65535 || hex % 2 || hex > 2 * 4096 ||
      strspn(eeprom, "0123456789abcdefABCDEF") != hex) {
    fprintf(stderr, "usage: simavr_bridge ELF --port P [--sim-port S] [--eeprom HEX]\n");
    return 2;
  }
  if (sim_port < 0) sim_port = port == 0 ? 0 : port + 1000; /* 0: any free port */
  elf_firmware_t fw;
  memset(&fw, 0, sizeof fw);
  if (elf_read_firmware(elf, &fw) != 0) {
    fprintf(stderr, "simavr_bridge: cannot read %s\n", elf);
    return 1;
  }
  strcpy(fw.mmcu, "atmega2560");
  fw.frequency = F_CPU;
  g_avr = avr_make_mcu_by_name(fw.mmcu);
  if (!g_avr || avr_init(g_avr) != 0) return 1;
  avr_load_firmware(g_avr, &fw);
  g_avr->gdb_port = 0; /* never wait for a debugger on a crash */

  for (int u = 0; u < 2; ++u) {
    char name = (char)('0' + u);
    uint32_t flags = 0;
    avr_ioctl(g_avr, AVR_IOCTL_UART_GET_FLAGS(name), &flags);
    flags &= ~(uint32_t)(AVR_UART_FLAG_STDIO | AVR_UART_FLAG_POLL_SLEEP);
    avr_ioctl(g_avr, AVR_IOCTL_UART_SET_FLAGS(name), &flags);
    g_uart[u].input = avr_io_getirq(g_avr, AVR_IOCTL_UART_GETIRQ(name), UART_IRQ_INPUT);
    avr_irq_register_notify(avr_io_getirq(g_avr, AVR_IOCTL_UART_GETIRQ(name), UART_IRQ_OUT_XON),
                            on_xon, &g_uart[u]);
    avr_irq_register_notify(avr_io_getirq(g_avr, AVR_IOCTL_UART_GETIRQ(name), UART_IRQ_OUT_XOFF),
                            on_xoff, &g_uart[u]);
  }
  avr_irq_register_notify(avr_io_getirq(g_avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT),
                          on_uart0, NULL);
  avr_irq_register_notify(avr_io_getirq(g_avr, AVR_IOCTL_SPI_GETIRQ(0), SPI_IRQ_OUTPUT), on_spi,
                          NULL);
  avr_irq_t* pulse = avr_io_getirq(g_avr, AVR_IOCTL_IOPORT_GETIRQ('E'), 4);
  avr_irq_register_notify(avr_io_getirq(g_avr, AVR_IOCTL_IOPORT_GETIRQ('A'), HEARTBEAT),
                          on_heartbeat, NULL);
  imu_chips_init(&g_imu);
  g_twi_in = avr_io_getirq(g_avr, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_INPUT);
  avr_irq_register_notify(avr_io_getirq(g_avr, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_OUTPUT), on_twi,
                          NULL);
  if (hex) {
    static uint8_t bytes[4096];
    for (size_t i = 0; i < hex / 2; ++i) {
      char byte[3] = {eeprom[2 * i], eeprom[2 * i + 1], 0};
      bytes[i] = (uint8_t)strtoul(byte, NULL, 16);
    }
    avr_eeprom_desc_t desc = {bytes, 0, (uint32_t)(hex / 2)};
    avr_ioctl(g_avr, AVR_IOCTL_EEPROM_SET, &desc);
  }

  g_fd = bind_udp(port);
  g_sim_fd = bind_udp(sim_port);
  if (g_fd < 0 || g_sim_fd < 0) {
    fprintf(stderr, "simavr_bridge: cannot bind 127.0.0.1:%d and :%d\n", port, sim_port);
    return 1;
  }
  signal(SIGINT, on_signal);
  signal(SIGTERM, on_signal);
  printf("simavr_bridge %s: protocol 127.0.0.1:%d, sim 127.0.0.1:%d\n", elf, bound_port(g_fd),
         bound_port(g_sim_fd));
  fflush(stdout);

  struct pollfd fds[2] = {{g_sim_fd, POLLIN, 0}, {g_fd, POLLIN, 0}};
  while (!g_stop) {
    if (poll(fds, 2, 200) <= 0) continue;
    if (fds[1].revents & POLLIN) { /* a datagram: onto UART0 as one frame */
      char d[1024], head[8];
      g_sender_len = sizeof g_sender;
      ssize_t n = recvfrom(g_fd, d, sizeof d, 0, (struct sockaddr*)&g_sender, &g_sender_len);
      if (n >= 0 && n <= 999) {
        g_have_sender = 1;
        int h = snprintf(head, sizeof head, "%d:", (int)n);
        push(&g_uart[0], head, h);
        push(&g_uart[0], d, (int)n);
      }
    }
    if (!(fds[0].revents & POLLIN)) continue;
    char msg[2048];
    struct sockaddr_in from;
    socklen_t from_len;
    if (!recv_sim_datagram(g_sim_fd, msg, sizeof msg, &from, &from_len)) continue;
    char* cursor = msg;
    char kind;
    const char* arg;
    while (next_sim_line(&cursor, &kind, &arg)) {
      if (kind == 'G') {
        push(&g_uart[1], arg, (int)strlen(arg));
        push(&g_uart[1], "\r\n", 2);
      } else if (kind == 'I') {
        imu_chips_set(&g_imu, arg);
      } else if (kind == 'P') {
        for (long k = strtol(arg, NULL, 10); k > 0; --k) {
          avr_raise_irq(pulse, 1);
          run_until(g_avr->cycle + PULSE_HALF_CYCLES);
          avr_raise_irq(pulse, 0);
          run_until(g_avr->cycle + PULSE_HALF_CYCLES);
        }
      } else if (kind == 'T' || kind == 'O') {
        if (kind == 'T' &&
            run_until((avr_cycle_count_t)strtoull(arg, NULL, 10) * (F_CPU / 1000u)) != 0) {
          fprintf(stderr, "simavr_bridge: the AVR stopped\n");
          return 1;
        }
        char out[256];
        int len = outputs(out, sizeof out);
        sendto(g_sim_fd, out, (size_t)len, 0, (struct sockaddr*)&from, from_len);
      }
    }
  }
  return 0;
}

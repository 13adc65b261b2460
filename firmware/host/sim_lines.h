/* The sim socket's datagrams (docs/firmware.md), read alike by the SITL process and the
 * simavr bridge: newline-separated lines "K arg", K one letter (G, I, P, T, O).
 * recv_sim_datagram() reads the next one into a buffer, NUL-terminated, with its sender;
 * next_sim_line() yields the next well-formed line of the buffer at *cursor (writing NULs
 * into it), or returns 0 when none is left. C and C++. */
#ifndef FLEET_SIM_LINES_H
#define FLEET_SIM_LINES_H

#include <netinet/in.h>
#include <string.h>
#include <sys/socket.h>

/* One datagram of fd into buf (at most size - 1 bytes and a NUL), its sender into *from:
 * 1, or 0 when there was none. */
static inline int recv_sim_datagram(int fd, char* buf, size_t size, struct sockaddr_in* from,
                                    socklen_t* from_len) {
  *from_len = sizeof *from;
  ssize_t n = recvfrom(fd, buf, size - 1, 0, (struct sockaddr*)from, from_len);
  if (n <= 0) return 0;
  buf[n] = '\0';
  return 1;
}

static inline int next_sim_line(char** cursor, char* kind, const char** arg) {
  while (*cursor && **cursor) {
    char* line = *cursor;
    char* end = strchr(line, '\n');
    if (end) *end = '\0';
    *cursor = end ? end + 1 : 0;
    if (line[0] && (line[1] == ' ' || line[1] == '\0')) {
      *kind = line[0];
      *arg = line[1] ? line + 2 : "";
      return 1;
    }
  }
  return 0;
}

#endif

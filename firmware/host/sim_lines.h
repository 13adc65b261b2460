/* The sim socket's datagrams (docs/firmware.md), read alike by the SITL process and the
 * simavr bridge: newline-separated lines "K arg", K one letter (G, I, P, T, O).
 * next_sim_line() yields the next well-formed line of the NUL-terminated buffer at *cursor
 * (writing NULs into it), or returns 0 when none is left. C and C++. */
#ifndef FLEET_SIM_LINES_H
#define FLEET_SIM_LINES_H

#include <string.h>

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

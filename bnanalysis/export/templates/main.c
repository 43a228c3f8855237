/* @@TITLE@@ -- a filter: one control step per input line.
 *
 * Input:  one line per control step, "SOUND SECTOR" (SOUND 0 or 1, SECTOR 1..8); blank lines and
 *         lines starting with '#' are skipped.
 * Output: after each step's update, the network state as BN_N characters 0/1 (node 0 first), one line.
 * Usage:  bn_filter [START]   -- START: BN_N characters 0/1 replacing the start state (optional).
 * Exit status 2 with one line on stderr on bad input.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bn_controller.h"

int main(int argc, char **argv) {
  bn_state s;
  char line[256];
  char out[BN_N + 2];
  long lineno = 0;
  int i;
  bn_reset(&s);
  if (argc > 2) {
    fprintf(stderr, "usage: %s [START]  (START: %d characters 0/1)\n", argv[0], BN_N);
    return 2;
  }
  if (argc == 2) {
    if ((int)strlen(argv[1]) != BN_N || strspn(argv[1], "01") != (size_t)BN_N) {
      fprintf(stderr, "error: the START argument must be %d characters 0/1; got '%s'\n", BN_N, argv[1]);
      return 2;
    }
    for (i = 0; i < BN_N; ++i) s.x[i] = (unsigned char)(argv[1][i] - '0');
  }
  out[BN_N] = '\n';
  out[BN_N + 1] = '\0';
  while (fgets(line, sizeof line, stdin) != NULL) {
    int sound, sector;
    char extra;
    ++lineno;
    if (line[0] == '#' || strspn(line, " \t\r\n") == strlen(line)) continue;
    if (sscanf(line, "%d %d %c", &sound, &sector, &extra) != 2 || (sound != 0 && sound != 1) || sector < 1 || sector > 8) {
      fprintf(stderr, "error: line %ld must be 'SOUND SECTOR' with SOUND 0 or 1 and SECTOR 1..8; got '%.*s'\n",
              lineno, (int)strcspn(line, "\r\n"), line);
      return 2;
    }
    bn_control_step(&s, sound, sector);
    for (i = 0; i < BN_N; ++i) out[i] = (char)('0' + s.x[i]);
    fputs(out, stdout);
  }
  return 0;
}

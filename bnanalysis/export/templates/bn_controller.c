/* @@TITLE@@ -- see bn_controller.h.  Exported by bnrobotics @@VERSION@@; do not edit by hand. */
#include "bn_controller.h"

#include <math.h>

/* Regulators of node i: BN_REGS[BN_REG_START[i] .. BN_REG_START[i + 1] - 1], first = most
 * significant bit of the truth-table row.  Truth table of node i: BN_TABLE[BN_TABLE_START[i] + row]. */
static const uint16_t BN_REG_START[BN_N + 1] = {@@REG_START@@};
static const uint16_t BN_REGS[@@N_REGS@@] = {@@REGS@@};
static const uint32_t BN_TABLE_START[BN_N + 1] = {@@TABLE_START@@};
static const uint8_t BN_TABLE[@@N_TABLE@@] = {
@@TABLES@@
};
/* 1 for the input nodes (clamped by the sensors, never updated). */
static const uint8_t BN_IS_INPUT[BN_N] = {@@IS_INPUT@@};
static const uint8_t BN_START[BN_N] = {@@START_STATE@@};
static const uint8_t BN_LIGHT_NODES[4] = {@@LIGHT@@};
/* Light code of sector k (1..8) at index k - 1, 4 bits, the most significant on BN_LIGHT_NODES[0]. */
static const uint8_t BN_CODE[8] = {@@CODE_TABLE@@};

const float BN_EPUCK_SENSOR_BEARING[8] = {
  0.3008f, 0.8008f, 1.5708f, 2.6440f, 3.6440f, 4.7124f, 5.4840f, 5.9840f
};

void bn_reset(bn_state *s) {
  int i;
  for (i = 0; i < BN_N; ++i) s->x[i] = BN_START[i];
  s->step = 0;
}

void bn_light_code(int sector, uint8_t bits[4]) {
  int b;
  uint8_t c;
  if (sector < 1 || sector > 8) sector = 1;
  c = BN_CODE[sector - 1];
  for (b = 0; b < 4; ++b) bits[b] = (uint8_t)((c >> (3 - b)) & 1u);
}

bn_wheels bn_control_step(bn_state *s, int sound, int sector) {
  uint8_t bits[4];
  uint8_t next[BN_N];
  int i, j, b;
  bn_wheels w;
  /* 1. clamp the input nodes to the sensor word */
  bn_light_code(sector, bits);
  s->x[BN_SOUND_NODE] = (uint8_t)(sound ? 1 : 0);
  for (b = 0; b < 4; ++b) s->x[BN_LIGHT_NODES[b]] = bits[b];
  /* 2. synchronous update of every other node from the clamped state */
  for (i = 0; i < BN_N; ++i) {
    uint32_t row = 0;
    if (BN_IS_INPUT[i]) {
      next[i] = s->x[i];
      continue;
    }
    for (j = BN_REG_START[i]; j < BN_REG_START[i + 1]; ++j) row = (row << 1) | s->x[BN_REGS[j]];
    next[i] = BN_TABLE[BN_TABLE_START[i] + row];
  }
  for (i = 0; i < BN_N; ++i) s->x[i] = next[i];
  s->step += 1;
  /* 3. the wheel nodes of the new state */
  w.left = s->x[BN_LEFT_NODE];
  w.right = s->x[BN_RIGHT_NODE];
  return w;
}

int bn_sector_of_bearing(float bearing_cw) {
  const float two_pi = 6.28318530718f;
  float a = fmodf(bearing_cw + 0.39269908170f, two_pi); /* + pi/8: sector 1 is centred ahead */
  int k;
  if (a < 0.0f) a += two_pi;
  k = (int)(a / 0.78539816340f); /* pi/4 */
  if (k > 7) k = 7;
  return k + 1;
}

int bn_sector_of_light(const float *intensity, const float *bearing_cw, int n, float min_total, int previous) {
  float fwd = 0.0f, right = 0.0f, total = 0.0f;
  int i;
  for (i = 0; i < n; ++i) {
    float v = intensity[i] > 0.0f ? intensity[i] : 0.0f;
    fwd += v * cosf(bearing_cw[i]);
    right += v * sinf(bearing_cw[i]);
    total += v;
  }
  if (total < min_total || (fwd == 0.0f && right == 0.0f)) return (previous >= 1 && previous <= 8) ? previous : 1;
  return bn_sector_of_bearing(atan2f(right, fwd));
}

/* @@TITLE@@
 *
 * A Boolean-network controller exported by bnrobotics @@VERSION@@ (`bnrobot export`).
 * Self-contained C99: no dependency on bnrobotics, no dynamic memory, no floating point in the
 * network step (the sensor helpers below use float).  Usable from the e-puck2 firmware, from a
 * Webots controller, or from any C program.
 *
 * Network: @@N@@ nodes (@@NAMES_SUMMARY@@); provenance: @@PROVENANCE@@.
 * Coupling (0-based node indices; the paper's x1 is index 0):
 *   sound  -> node @@SOUND@@ (@@SOUND_NAME@@): 1 only at the control step of a clap
 *   light  -> nodes @@LIGHT@@ (@@LIGHT_NAMES@@): the @@CODE@@ code of the light sector, most significant bit first
 *   wheels <- node @@LEFT@@ (@@LEFT_NAME@@) = left, node @@RIGHT@@ (@@RIGHT_NAME@@) = right: 1 = on at @@SPEED@@ m/s, 0 = stopped
 * Light sector: 1..8, each pi/4 wide, 1 = light straight ahead, numbered clockwise
 *   (3 = light on the right, 5 = behind, 7 = on the left).
 * Update: @@UPDATE@@.
 * One control step (every @@DT@@ s): read the sensors, clamp the input nodes, update every other node
 * synchronously from the clamped state, read the wheel nodes of the new state, drive.
 * Start state (bn_reset): @@START@@.
 */
#ifndef BN_CONTROLLER_H
#define BN_CONTROLLER_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define BN_N @@N@@                 /* number of nodes */
#define BN_SOUND_NODE @@SOUND@@
#define BN_LEFT_NODE @@LEFT@@
#define BN_RIGHT_NODE @@RIGHT@@
#define BN_CONTROL_STEP_S @@DT@@    /* control period the network was designed for (s) */
#define BN_WHEEL_SPEED_MPS @@SPEED@@ /* speed of a wheel that is on (m/s) */

/* The network's state: one byte per node, 0 or 1. */
typedef struct {
  uint8_t x[BN_N];
  uint32_t step; /* control steps taken since bn_reset */
} bn_state;

/* Wheel commands of one control step: 1 = on at BN_WHEEL_SPEED_MPS, 0 = stopped. */
typedef struct {
  uint8_t left;
  uint8_t right;
} bn_wheels;

/* Put the network in its start state. */
void bn_reset(bn_state *s);

/* One control step: clamp the inputs from the sensors (sound 0/1, sector 1..8), update the network,
 * return the wheel commands read from the new state.  A sector outside 1..8 is treated as 1. */
bn_wheels bn_control_step(bn_state *s, int sound, int sector);

/* The 4 light bits of a sector (most significant first) in bits[0..3]. */
void bn_light_code(int sector, uint8_t bits[4]);

/* The sector 1..8 of a bearing measured clockwise from straight ahead, in radians (any value). */
int bn_sector_of_bearing(float bearing_cw);

/* The light's sector from n light readings: intensity[i] >= 0 (larger = brighter) seen by a sensor
 * pointing bearing_cw[i] radians clockwise from straight ahead.  The bearing is the direction of the
 * intensity-weighted vector sum.  When the sum of the intensities is below min_total (no light
 * seen) or the vector is null, `previous` is returned (the last sector seen; 1 at start). */
int bn_sector_of_light(const float *intensity, const float *bearing_cw, int n, float min_total, int previous);

/* The e-puck's 8 infra-red/ambient-light sensors (ls0..ls7 in Webots, prox 0..7 on the robot):
 * their bearings clockwise from straight ahead, radians (e-puck documentation / Webots model). */
extern const float BN_EPUCK_SENSOR_BEARING[8];

#ifdef __cplusplus
}
#endif

#endif /* BN_CONTROLLER_H */

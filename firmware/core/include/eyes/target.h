/* The moving target told from the background (TRACK_TARGET = 1): derotated frame differencing.
 *
 * The IMU knows how far the platform turned between two frames, so the background's motion
 * through the lens model is known: the previous frame, shifted by that ego-motion (bilinear, in
 * 1/256 px) and brought to the current frame's brightness, predicts the current frame wherever
 * nothing moved. What differs by more than the sensor's noise plus what a small derotation error
 * makes of the local gradient is the target, at its old and new places: the centroid of that
 * difference is its bearing at the middle of the two exposures. docs/tracking.md gives the
 * integer algorithm step by step. Pure state: no port calls. */
#ifndef EYES_TARGET_H
#define EYES_TARGET_H

#include <stdint.h>

#include "eyes/config.h"

#define EYES_TARGET_NOISE_Q8 (3 * 256)     /* the sensor's noise allowance, 1/256 level */
#define EYES_TARGET_SLOPE_Q8 32            /* allowance per level of gradient (1/8)  */
#define EYES_TARGET_MIN_WEIGHT_Q8 (10 * 256) /* evidence below this is no target */
#define EYES_TARGET_GATE_PX 5              /* columns searched either side of the prediction */
#define EYES_TARGET_FULL_SCALE 63           /* a 6-bit pixel at this is saturated (at 0 black) */
#define EYES_TARGET_TOE_CDEG 400           /* each camera's toe-out from the platform's axis */
#define EYES_TARGET_ANCHOR_US 1000000      /* an anchor older than this is renewed, */
#define EYES_TARGET_ANCHOR_SHIFT_Q 64      /* ... and one the platform turned 1/4 px away from */
#define EYES_TARGET_ANCHOR_WEIGHT_Q8 (30 * 256) /* a fix against the anchor needs this much */

/* The attitude when each row was read (the readout takes the whole frame: rows read while the
 * platform turns see the scene turned by different amounts). */
typedef struct {
    uint8_t ok; /* every row of the frame has one */
    int32_t yaw_cdeg[EYES_MAX_HEIGHT], pitch_cdeg[EYES_MAX_HEIGHT];
} eyes_target_rows;

/* A frame kept to compare with: both sensors' pixels, its exposure, its attitudes. */
typedef struct {
    uint8_t valid;
    uint8_t pixels[EYES_SENSORS][EYES_MAX_PIXELS];
    uint8_t pixels_ok[EYES_SENSORS];
    int64_t t_us, yaw_cdeg, pitch_cdeg; /* its exposure and attitude */
    eyes_target_rows rows;              /* and its rows' */
} eyes_target_shot;

/* The previous frame, and the anchor: the first frame since the last fix (a target too slow to
 * show between two frames shows against it, once it has moved enough). */
typedef struct {
    eyes_target_shot previous, anchor;
} eyes_target_memory;

/* One frame's view of the target. */
typedef struct {
    uint8_t valid;
    int64_t t_us;                 /* the middle of the two exposures */
    int64_t yaw_cdeg, pitch_cdeg; /* the moving region's bearing then */
    int64_t weight_q8;            /* the evidence: summed excess difference, 1/256 level */
} eyes_target_fix;

/* What the search needs besides the frames. */
typedef struct {
    int64_t t_us, yaw_cdeg, pitch_cdeg; /* this frame's exposure and attitude */
    const eyes_target_rows *rows; /* each row's attitude, or NULL: the exposure's for all */
    int64_t fov_cdeg;
    unsigned width, height;
    uint8_t gated;            /* search only around the bearing the law expects */
    int64_t gate_yaw_cdeg;    /* that bearing at the fix's time */
} eyes_target_frame;

void eyes_target_reset(eyes_target_memory *memory);
/* The time a fix found in a frame exposed at t_us stands for: the middle of the two exposures. */
int64_t eyes_target_fix_time(const eyes_target_memory *memory, int64_t t_us);
/* The moving region between the previous frame and `pixels` (one per sensor, NULL for a
 * sensor that did not answer), or, when nothing moved between them, between the anchor and
 * `pixels`; no fix without a remembered frame. */
void eyes_target_find(const eyes_target_memory *memory,
                      const uint8_t *const pixels[EYES_SENSORS], const eyes_target_frame *frame,
                      eyes_target_fix *fix);
/* This frame becomes the one the next is compared with; and the anchor too when it gave a fix
 * (`found`), or the anchor is missing, older than EYES_TARGET_ANCHOR_US or turned from. */
void eyes_target_remember(eyes_target_memory *memory,
                          const uint8_t *const pixels[EYES_SENSORS], unsigned count,
                          const eyes_target_frame *frame, int found);

#endif

/* The predictive tracking law (TRACK_CONTROL = 1), in integers (docs/tracking.md).
 *
 * Per axis the target's bearing is measured once per frame at its exposure time (the attitude
 * then plus the target's image offset through the lens model), an alpha-beta filter with
 * confirmed rate increments estimates bearing (cdeg) and rate (cdeg/s), and every 50 Hz RC
 * frame gets the bearing extrapolated to that instant plus TRACK_LEAD_MS. Every division rounds
 * half away from zero. Pure state: no port calls. */
#ifndef EYES_TRACKING_H
#define EYES_TRACKING_H

#include <stdint.h>

#include "eyes/target.h"

#define EYES_TRACK_MAX_RATE_CDEG_S 60000
#define EYES_TRACK_COAST_FRAMES 3
#define EYES_TRACK_ROLL_LEVER_PERMILLE 140
#define EYES_TRACK_MAX_SHIFT_PX 3
/* TRACK_TARGET 1: an alpha-beta-gamma filter on the moving region's yaw bearing (1/1000) */
#define EYES_TRACK_REGION_ALPHA 900
#define EYES_TRACK_REGION_BETA 600
#define EYES_TRACK_REGION_GAMMA 150
#define EYES_TRACK_MAX_ACCEL_CDEG_S2 50000   /* 500 deg/s^2 */
#define EYES_TRACK_ACCEL_HORIZON_US 600000   /* the acceleration is extrapolated this far at most */

typedef struct {
    int64_t alpha_permille, beta_permille, lead_us, renew_permille, roll_permille, fov_cdeg;
    int64_t width;
    int64_t pitch_limit_cdeg, yaw_limit_cdeg; /* the gimbal's stops: no bearing beyond them */
} eyes_tracking_gains;

typedef struct {
    int64_t t_exposure_us;
    int64_t pitch_cdeg, roll_cdeg, yaw_cdeg; /* the attitude at exposure, rounded */
    int64_t fused_dx_q, fused_dy_q, rotation_q;
    uint8_t fused_valid, rotation_valid;
    int64_t range_q; /* the method's accurate range, 1/256 px */
} eyes_measurement;

typedef struct {
    int64_t bearing_cdeg, rate_cdeg_s, t_us, pending_cdeg_s, residual_cdeg;
    int64_t accel_cdeg_s2; /* TRACK_TARGET 1 only; 0 otherwise */
    uint8_t ready;
} eyes_axis_filter;

typedef struct {
    eyes_axis_filter pitch, yaw, roll;
    int64_t offset_dx_q, offset_dy_q, offset_rotation_q;
    uint32_t invalid_frames;
    uint8_t has_position; /* where the target was in the last frame with a flow */
    int64_t position_dx_q, position_dy_q;
    int64_t motion_dx_q, motion_dy_q; /* how far it moved between the last two such frames */
    uint8_t has_next_offsets;
    int64_t next_dx_q, next_dy_q;
    uint8_t restart; /* TRACK_TARGET 1: the next fix starts the yaw filter afresh */
} eyes_predictive;

/* lens.py: a displacement in 1/256 px as cdeg, and back. */
int64_t eyes_flow_q_to_cdeg(int64_t flow_q, int64_t fov_cdeg, int64_t width);
int64_t eyes_cdeg_to_flow_q(int64_t angle_cdeg, int64_t fov_cdeg, int64_t width);

void eyes_predictive_reset(eyes_predictive *law);
/* One frame: 1 when the reference should be renewed to this frame. */
int eyes_predictive_measure(eyes_predictive *law, const eyes_measurement *frame,
                            const eyes_tracking_gains *gains);
/* One frame with TRACK_TARGET 1: the moving region's bearing (or none) instead of the flow, in
 * yaw; pitch holds the attitude of the first frame with a fix; roll holds. */
void eyes_predictive_observe(eyes_predictive *law, const eyes_target_fix *fix,
                             const eyes_measurement *frame, const eyes_tracking_gains *gains);
/* The yaw bearing the law expects at t_us; 0 when it has measured nothing yet. */
int eyes_predictive_expected_yaw(const eyes_predictive *law, int64_t t_us, int64_t *yaw_cdeg);
/* The frame just measured became the reference. */
void eyes_predictive_rebase(eyes_predictive *law, const eyes_measurement *frame);
/* The whole-pixel shift to measure the next frame around (the paper's method, while
 * tracking): where the target will be against the reference if it keeps moving as between the
 * last two frames, rounded, within +-EYES_TRACK_MAX_SHIFT_PX; (0, 0) without a position. */
void eyes_predictive_shift(const eyes_predictive *law, int *kx, int *ky);
/* Set-points (cdeg) for an RC frame at t_us: 0 when nothing was measured yet; *has_roll 0
 * when the roll filter has no measurement. */
int eyes_predictive_setpoints(const eyes_predictive *law, int64_t t_us,
                              const eyes_tracking_gains *gains, int64_t *pitch, int64_t *roll,
                              int *has_roll, int64_t *yaw);
/* The green arrow for a frame: the image shift of turning to the set-point of t_us. */
void eyes_predictive_image_correction(const eyes_predictive *law,
                                      const eyes_measurement *frame, int64_t t_us,
                                      const eyes_tracking_gains *gains, int64_t *dx_q,
                                      int64_t *dy_q);

#endif

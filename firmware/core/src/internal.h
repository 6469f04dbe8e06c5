/* What the core's modules share; not part of the public interface. */
#ifndef EYES_INTERNAL_H
#define EYES_INTERNAL_H

#include "eyes/eyes.h"
#include "eyes/messages.h"
#include "eyes/params.h"
#include "eyes/protocol.h"
#include "params_table.h"

#define NS_PER_US 1000u
#define NS_PER_MS 1000000u
#define PARAM(core, NAME) ((core)->params[EYES_PX_##NAME])

/* device.c */
eyes_writer eyes_tx_writer(eyes_core *core);
/* Frames the payload written through eyes_tx_writer with the next seq and queues it; a
 * droppable (stream) message that would find more than the stream budget queued with it is
 * not sent (0). */
int eyes_tx_send(eyes_core *core, uint8_t type, const eyes_writer *payload, int droppable);
void eyes_send_status(eyes_core *core);
/* A STATUS when the mode, the flags or an error bit (OVERRUN aside) changed since the last. */
void eyes_status_on_change(eyes_core *core);
void eyes_start(eyes_core *core);
void eyes_stop(eyes_core *core);
void eyes_arm_reference(eyes_core *core);
/* A value already checked against the parameter's range; the STorM32's settings follow. */
void eyes_set_param(eyes_core *core, unsigned index, int32_t value);
void eyes_set_pid(eyes_core *core, unsigned axis, eyes_pid pid);
/* Tracking on or off: the predictive law starts afresh
 * when it goes on, and takes over the RC frames. */
void eyes_set_tracking(eyes_core *core, int on);
extern const eyes_pid eyes_default_pid[3];

/* commands.c */
void eyes_commands_receive(eyes_core *core, const uint8_t *data, size_t length);
void eyes_commands_reset(eyes_core *core);

/* control.c: the RC line and the tracking law */
void eyes_rc_reset(eyes_rc_line *rc);
double eyes_rc_commanded_deg(eyes_core *core, unsigned axis);
void eyes_rc_command(eyes_core *core, uint64_t t_ns, unsigned axis, double angle_deg);
void eyes_rc_send(eyes_core *core);
/* The predictive law's set-points for the RC frame going out now (roll when has_roll). */
void eyes_rc_send_now(eyes_core *core, double pitch_deg, double yaw_deg, int has_roll,
                      double roll_deg);
uint64_t eyes_next_rc_frame_ns(uint64_t t_ns);
/* The green arrow: minus the gain times the fused flow, 1/256 px. */
void eyes_image_correction(int32_t fused_dx_q, int32_t fused_dy_q, int32_t gain_permille,
                           int32_t *dx_q, int32_t *dy_q);
/* The tracking law for one frame with a valid fused flow: commands the new setpoints and
 * gives the (pitch, yaw) changes made, cdeg. */
void eyes_track(eyes_core *core, int32_t fused_dx_q, int32_t fused_dy_q, int32_t *d_pitch_cdeg,
                int32_t *d_yaw_cdeg);

#define EYES_TARGET_REGION 1 /* TRACK_TARGET of the moving region (0: the window's flow) */
/* TRACK_TARGET 1: the predictive law fed by this frame's moving region against the last frame. */
void eyes_track_region(eyes_core *core, const eyes_measurement *frame,
                       const eyes_tracking_gains *gains);
/* The readout reached the first pixel of `row` at t_ns: the attitude then, for the region (read
 * for the first and the last row; the rows between are interpolated through the middle's). */
void eyes_target_sample_row(eyes_core *core, unsigned row, uint64_t t_ns);
/* The frame just read becomes the one the next is compared with (every frame). */
void eyes_target_keep(eyes_core *core);

/* storage.c: the parameter flash record */
/* 0, or the NAK code (STORAGE_ERROR) */
int eyes_storage(eyes_core *core, unsigned action);
/* Power-on: put the stored values in force, if any. */
void eyes_storage_boot(eyes_core *core);

#endif

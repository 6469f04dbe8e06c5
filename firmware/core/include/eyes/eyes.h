/* The Eyes OF firmware core: the device side of protocol 1.1, the acquisition state machine,
 * the pipelined flow and the tracking law, on top of the port interface (eyes/port.h).
 *
 * One eyes_core holds everything the device knows; it is allocated by the caller (statically
 * on a board) and never allocates. The core is event-driven with explicit times:
 *
 *     eyes_init(&core, &config, port);           power-on: parameters (flash), power-on mode
 *     eyes_handle_events(&core, 0);
 *     loop:
 *         eyes_receive(&core, now, bytes, n);    bytes from the host (UART receive)
 *         if (eyes_next_event_ns(&core) <= now)
 *             eyes_handle_events(&core, eyes_next_event_ns(&core));
 *
 * eyes_poll() does the last two lines with the port's clock. A simulator calls
 * eyes_handle_events at each eyes_next_event_ns with its own clock (and may let the physics run
 * ahead up to eyes_gimbal_horizon_ns, when nothing the core does can change the gimbal's
 * inputs). Pixels are read from the port as the readout reaches them: at the latest when the
 * frame ends, and whenever the core runs past their latch time.
 */
#ifndef EYES_EYES_H
#define EYES_EYES_H

#include <stdint.h>
#include <string.h>

#include "eyes/codec.h"
#include "eyes/config.h"
#include "eyes/flow.h"
#include "eyes/port.h"
#include "eyes/tracking.h"

#define EYES_NEVER_NS ((uint64_t)1 << 62)
#define EYES_RC_PERIOD_NS 20000000u /* 50 Hz PWM to the STorM32's RC inputs */

typedef struct {
    uint16_t width, height;       /* sensor geometry (at most EYES_MAX_WIDTH x HEIGHT) */
    uint32_t t1_ns, t2_ns, t3_ns; /* readout timing (paper Table I: 50 us, 600 us, 700 us) */
    uint8_t protocol_minor;       /* 1, or 0 to answer as a protocol 1.0 device */
    uint8_t power_on_mode;        /* DeviceMode at power-on (EYES_MODE_STREAMING: the paper's) */
    const char *firmware_version; /* at most 64 bytes of UTF-8; copied */
    const char *device_name;
} eyes_config;

/* One answer sent to a command, kept to send again for a retransmission (rule D-1). */
typedef struct {
    uint8_t type; /* EYES_ACK, EYES_NAK, or the reply's type */
    uint8_t code; /* NAK code; PID axis */
    uint16_t id;  /* parameter id; PARAM_INFO index */
    int32_t value;
    uint16_t kp, ki, kd;
} eyes_answer;

typedef struct {
    uint16_t seq;
    uint8_t type;
    uint8_t count;
    eyes_answer answers[2]; /* a reply (or none) then the ACK, or the NAK */
} eyes_dup_entry;

typedef struct {
    uint16_t kp_centi, ki, kd_tenthousandths;
} eyes_pid;

typedef struct {
    double pending[3];
    uint8_t order[3]; /* the pending axes, in the order they were first commanded */
    uint8_t count;
    uint8_t scheduled;
    uint64_t next_ns; /* the RC frame that carries them */
} eyes_rc_line;

typedef struct eyes_core {
    eyes_port *port;
    eyes_config config;
    char firmware_version[EYES_MAX_TEXT + 1];
    char device_name[EYES_MAX_TEXT + 1];
    uint64_t t_ns;     /* time of the event being handled */
    uint64_t frame_ns; /* t_acq = (t1 + t2) W H + t3 */
    /* modes and flags (protocol.md section 8) */
    uint8_t running, flow_on, tracking, reference_set, calibrated;
    uint8_t reference_armed;    /* the next frame to start becomes the reference */
    uint8_t frame_is_reference; /* the frame being read becomes the reference */
    uint8_t feeding;            /* the frame being read is measured: its pixels are pushed */
    uint8_t overrun;
    uint8_t at_limit_axes; /* bit per axis: its last set-point was clamped at its stop */
    uint8_t sensor_dead[EYES_SENSORS];
    /* counters */
    uint32_t frame_id, frames_captured, frames_dropped, commands_received;
    /* parameters in force (by index of eyes_params) and the gimbal's PID gains */
    int32_t params[EYES_MAX_PARAMS];
    eyes_pid pid[3];
    /* schedules */
    uint64_t next_attitude_ns, next_status_ns;
    uint32_t stream_budget; /* bytes a stream frame may find queued with it (config.h) */
    /* what the last STATUS said (a change of any of them sends one at once, section 9) */
    uint8_t reported_mode, reported_flags;
    uint16_t reported_errors;
    eyes_rc_line rc;
    /* the readout of the frame in progress */
    uint64_t frame_start_ns;
    uint32_t pixels_read;
    uint8_t pixels[EYES_SENSORS][EYES_MAX_PIXELS];
    uint8_t sof_seen[EYES_SENSORS], all_valid[EYES_SENSORS], timed_out[EYES_SENSORS];
    uint8_t mid_sampled;
    int mid_status;
    uint64_t mid_ns;
    eyes_attitude mid_attitude; /* the attitude at the middle pixel (the frame's exposure) */
    /* flow: the references (in the accumulators) and the frame's sums */
    uint8_t has_reference;
    uint8_t reference_dref;
    eyes_flow flow[EYES_SENSORS];
    eyes_refined_work refined;
    /* the predictive tracking law (TRACK_CONTROL 1) */
    eyes_predictive predictive;
    eyes_target_memory target; /* the last frame, for the moving region (TRACK_TARGET 1) */
    eyes_target_rows target_rows; /* the frame being read: each row's attitude */
    uint8_t target_found;         /* ... and whether it gave a fix */
    uint8_t track_rc_scheduled; /* it sets the set-points on every RC frame */
    uint64_t next_track_rc_ns;
    uint8_t reported_valid; /* the (pitch, yaw) set-points the last FLOW report gave */
    int64_t reported_pitch_cdeg, reported_yaw_cdeg;
    uint8_t last_measurement_valid;
    eyes_measurement last_measurement;
    /* the last FLOW report (for inspection) */
    uint8_t last_flow_valid;
    uint8_t last_flow[64];
    /* protocol */
    eyes_decoder decoder;
    uint8_t host_refused; /* the last HELLO had another major version */
    eyes_dup_entry dup[EYES_DUP_MEMORY];
    uint8_t dup_count;
    uint16_t tx_seq;
    uint8_t tx_body[EYES_TX_MAX_BODY];
    uint8_t tx_wire[EYES_TX_MAX_WIRE];
} eyes_core;

/* Power-on: parameters from the flash (or the defaults), the power-on mode. */
void eyes_init(eyes_core *core, const eyes_config *config, eyes_port *port);
/* When the core next has something to do on its own (EYES_NEVER_NS: nothing). */
uint64_t eyes_next_event_ns(const eyes_core *core);
/* Until when nothing the core does can change the gimbal's inputs (setpoints, gains). */
uint64_t eyes_gimbal_horizon_ns(const eyes_core *core);
/* Everything due at t_ns: a frame's end, an RC frame, ATTITUDE, STATUS. */
void eyes_handle_events(eyes_core *core, uint64_t t_ns);
/* Bytes from the host, received at t_ns: every complete command is carried out and answered. */
void eyes_receive(eyes_core *core, uint64_t t_ns, const uint8_t *data, size_t length);
/* Asks the port whether each sensor answers; a sensor that stops (or starts) answering
 * changes STATUS.error_bits, and a STATUS goes out at once. */
void eyes_check_sensors(eyes_core *core, uint64_t t_ns);
/* The board's main loop: everything due by the port's clock now. */
void eyes_poll(eyes_core *core);

/* Inspection */
uint8_t eyes_mode(const eyes_core *core);
uint8_t eyes_status_flags(const eyes_core *core);
uint16_t eyes_error_bits(const eyes_core *core);
/* The value in force of parameter `id`; 0 when there is none. */
int32_t eyes_param(const eyes_core *core, unsigned id);

#endif

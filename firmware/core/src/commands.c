/* Commands: every intact frame from the host answered (protocol.md sections 6-8, 12).
 *
 * A command is carried out by its handler, which returns 0 (with at most one reply message) or
 * the NAK code of its refusal; answer() is the one place that sends the reply and the ACK, or
 * the NAK. The answers of the last EYES_DUP_MEMORY commands are remembered: a frame with the
 * RETRANSMIT flag whose (seq, type) is among them gets the same answers again, field for field,
 * without running the command twice (D-1, D-2); HELLO empties the memory (H-5). After a HELLO of
 * another major version every command is refused with VERSION_MISMATCH until a HELLO that
 * matches (H-3). With protocol_minor 0 the device answers as a 1.0 device. */
#include "internal.h"

#define MAX_MOVE_DIRECTIONS_1_0 4
#define MAX_MOVE_DIRECTIONS 6

static int minor(const eyes_core *core)
{
    return core->config.protocol_minor;
}

void eyes_commands_reset(eyes_core *core)
{
    core->dup_count = 0;
}

/* ---------------------------------------------------------------- sending answers */

static uint32_t capabilities(const eyes_core *core)
{
    uint32_t caps = EYES_CAP_STEREO_FRAMES | EYES_CAP_FLOW | EYES_CAP_ATTITUDE | EYES_CAP_TRACKING
                    | EYES_CAP_PID | EYES_CAP_PARAMS | EYES_CAP_REFINED_FLOW;
    if (minor(core) >= 1) {
        caps |= EYES_CAP_PARAM_INFO | EYES_CAP_PARAM_STORAGE | EYES_CAP_ROLL_MOVE;
    }
    return caps;
}

static void send_answer(eyes_core *core, uint16_t seq, uint8_t command_type,
                        const eyes_answer *a)
{
    eyes_writer w = eyes_tx_writer(core);
    uint16_t named = seq;
    switch (a->type) {
    case EYES_ACK:
        eyes_encode_ack(&w, seq, command_type);
        break;
    case EYES_NAK:
        eyes_encode_nak(&w, seq, command_type, a->code, minor(core));
        break;
    case EYES_HELLO_REPLY: {
        eyes_hello_reply r;
        unsigned payload = EYES_STEREO_PAYLOAD(core->config.width, core->config.height);
        r.protocol_major = EYES_PROTOCOL_MAJOR;
        r.protocol_minor = (uint8_t)minor(core);
        r.firmware_version = core->firmware_version;
        r.sensor_width = (uint8_t)core->config.width;
        r.sensor_height = (uint8_t)core->config.height;
        r.sensor_bits = 6;
        r.sensor_count = EYES_SENSORS;
        r.capabilities = capabilities(core);
        r.max_payload = (uint16_t)(payload > EYES_DEFAULT_MAX_PAYLOAD ? payload
                                                                     : EYES_DEFAULT_MAX_PAYLOAD);
        r.device_name = core->device_name;
        r.command_seq = named;
        eyes_encode_hello_reply(&w, &r, minor(core));
        break;
    }
    case EYES_PID_VALUES:
        eyes_encode_pid_values(&w, a->code, a->kp, a->ki, a->kd, named, minor(core));
        break;
    case EYES_PARAM_VALUE:
        eyes_encode_param_value(&w, a->id, a->value, named, minor(core));
        break;
    case EYES_PARAM_INFO: {
        const eyes_param_spec *p = &eyes_params[a->id];
        eyes_param_info info;
        info.command_seq = named;
        info.index = a->id;
        info.count = (uint16_t)eyes_param_count;
        info.param_id = p->id;
        info.kind = p->kind;
        info.minimum = p->minimum;
        info.maximum = p->maximum;
        info.default_value = p->default_value;
        info.value = a->value;
        info.name = p->name;
        info.unit = p->unit;
        info.description = p->description;
        eyes_encode_param_info(&w, &info);
        break;
    }
    default:
        return;
    }
    eyes_tx_send(core, a->type, &w, 0);
}

static void nak(eyes_core *core, uint16_t seq, uint8_t type, uint8_t code)
{
    eyes_answer a;
    memset(&a, 0, sizeof(a));
    a.type = EYES_NAK;
    a.code = code;
    send_answer(core, seq, type, &a);
}

/* ---------------------------------------------------------------- the duplicate memory */

static eyes_dup_entry *remembered(eyes_core *core, uint16_t seq, uint8_t type)
{
    for (unsigned i = 0; i < core->dup_count; i++) {
        if (core->dup[i].seq == seq && core->dup[i].type == type) {
            return &core->dup[i];
        }
    }
    return NULL;
}

static void remember(eyes_core *core, const eyes_dup_entry *entry)
{
    /* Newest last; a key answered again moves to the end; the oldest goes when full. */
    eyes_dup_entry *old = remembered(core, entry->seq, entry->type);
    if (old != NULL) {
        size_t at = (size_t)(old - core->dup);
        memmove(old, old + 1, (core->dup_count - at - 1) * sizeof(*old));
        core->dup_count--;
    }
    if (core->dup_count == EYES_DUP_MEMORY) {
        memmove(core->dup, core->dup + 1, (EYES_DUP_MEMORY - 1) * sizeof(core->dup[0]));
        core->dup_count--;
    }
    core->dup[core->dup_count++] = *entry;
}

/* ---------------------------------------------------------------- handlers */

static int require_running(const eyes_core *core)
{
    return core->running ? 0 : EYES_NAK_BAD_STATE;
}

static int hello(eyes_core *core, const eyes_command *c, eyes_answer *reply)
{
    /* Another major version gets NAK VERSION_MISMATCH instead of the reply. */
    core->host_refused = c->u.hello.protocol_major != EYES_PROTOCOL_MAJOR;
    if (core->host_refused) {
        return EYES_NAK_VERSION_MISMATCH;
    }
    reply->type = EYES_HELLO_REPLY;
    return 0;
}

static int move(eyes_core *core, const eyes_command *c)
{
    unsigned directions = minor(core) >= 1 ? MAX_MOVE_DIRECTIONS : MAX_MOVE_DIRECTIONS_1_0;
    if (c->u.move.direction >= directions || c->u.move.step_cdeg > EYES_MOVE_MAX_STEP_CDEG) {
        return EYES_NAK_OUT_OF_RANGE;
    }
    if (eyes_mode(core) == EYES_MODE_TRACKING) {
        return EYES_NAK_BAD_STATE; /* the tracking law owns the setpoints (M-7) */
    }
    static const uint8_t axis_of[MAX_MOVE_DIRECTIONS] = {
        EYES_AXIS_PITCH, EYES_AXIS_PITCH, EYES_AXIS_YAW, EYES_AXIS_YAW, EYES_AXIS_ROLL,
        EYES_AXIS_ROLL};
    unsigned axis = axis_of[c->u.move.direction];
    double sign = (c->u.move.direction & 1u) ? -1.0 : 1.0;
    double angle = eyes_rc_commanded_deg(core, axis) + sign * c->u.move.step_cdeg / 100.0;
    eyes_rc_command(core, core->t_ns, axis, angle);
    return 0;
}

static void pid_reply(const eyes_core *core, unsigned axis, eyes_answer *reply)
{
    reply->type = EYES_PID_VALUES;
    reply->code = (uint8_t)axis;
    reply->kp = core->pid[axis].kp_centi;
    reply->ki = core->pid[axis].ki;
    reply->kd = core->pid[axis].kd_tenthousandths;
}

/* Index of a parameter this device (and protocol version) has, or -1. */
static int param_index(const eyes_core *core, unsigned id)
{
    if (minor(core) == 0 && id > EYES_P_STATUS_PERIOD_MS) {
        return -1; /* the parameters of 1.1 are unknown to a 1.0 device */
    }
    return eyes_param_index(id);
}

static int execute(eyes_core *core, const eyes_command *c, eyes_answer *reply)
{
    int code;
    int index;
    uint16_t id;
    switch (c->type) {
    case EYES_HELLO:
        return hello(core, c, reply);
    case EYES_PING:
        return 0;
    case EYES_START:
        if (!core->running) {
            eyes_start(core);
        }
        return 0;
    case EYES_STOP:
        eyes_stop(core);
        return 0;
    case EYES_SET_REFERENCE:
        if ((code = require_running(core)) != 0) {
            return code;
        }
        core->flow_on = 1;
        eyes_arm_reference(core);
        return 0;
    case EYES_CALIBRATE:
        if ((code = require_running(core)) != 0) {
            return code;
        }
        eyes_port_imu_calibrate(core->port);
        core->calibrated = 1;
        eyes_arm_reference(core);
        return 0;
    case EYES_MOVE:
        return move(core, c);
    case EYES_SET_TRACKING:
        if (eyes_mode(core) != EYES_MODE_FLOW && eyes_mode(core) != EYES_MODE_TRACKING) {
            return EYES_NAK_BAD_STATE;
        }
        eyes_set_tracking(core, c->u.set_tracking.enabled);
        return 0;
    case EYES_SET_PID: {
        eyes_pid pid = {c->u.set_pid.kp_centi, c->u.set_pid.ki, c->u.set_pid.kd_tenthousandths};
        if (c->u.set_pid.axis > EYES_AXIS_YAW || pid.kp_centi > EYES_PID_KP_MAX
            || pid.ki > EYES_PID_KI_MAX || pid.kd_tenthousandths > EYES_PID_KD_MAX) {
            return EYES_NAK_OUT_OF_RANGE;
        }
        eyes_set_pid(core, c->u.set_pid.axis, pid);
        pid_reply(core, c->u.set_pid.axis, reply);
        return 0;
    }
    case EYES_GET_PID:
        if (c->u.get_pid.axis > EYES_AXIS_YAW) {
            return EYES_NAK_OUT_OF_RANGE;
        }
        pid_reply(core, c->u.get_pid.axis, reply);
        return 0;
    case EYES_GET_PARAM:
    case EYES_SET_PARAM:
        id = c->type == EYES_SET_PARAM ? c->u.set_param.param_id : c->u.get_param.param_id;
        index = param_index(core, id);
        if (index < 0) {
            return EYES_NAK_UNKNOWN_PARAM;
        }
        if (c->type == EYES_SET_PARAM) {
            int32_t value = c->u.set_param.value;
            if (value < eyes_params[index].minimum || value > eyes_params[index].maximum) {
                return EYES_NAK_OUT_OF_RANGE;
            }
            eyes_set_param(core, (unsigned)index, value);
        }
        reply->type = EYES_PARAM_VALUE;
        reply->id = id;
        reply->value = core->params[index];
        return 0;
    case EYES_GET_PARAM_INFO:
        if (c->u.get_param_info.index >= eyes_param_count) {
            return EYES_NAK_OUT_OF_RANGE;
        }
        reply->type = EYES_PARAM_INFO;
        reply->id = c->u.get_param_info.index;
        reply->value = core->params[c->u.get_param_info.index];
        return 0;
    case EYES_PARAM_STORAGE:
        if (c->u.param_storage.action > EYES_STORAGE_DEFAULTS) {
            return EYES_NAK_OUT_OF_RANGE;
        }
        return eyes_storage(core, c->u.param_storage.action);
    default:
        return EYES_NAK_UNKNOWN_COMMAND;
    }
}

/* ---------------------------------------------------------------- dispatch */

static void dispatch(eyes_core *core, const eyes_frame *frame)
{
    uint16_t seq = frame->seq;
    uint8_t type = frame->type;
    eyes_command command;
    core->commands_received++; /* every intact frame answered, duplicates included */
    if (core->host_refused && type != EYES_HELLO) {
        /* a refused host gets VERSION_MISMATCH first of all NAKs, unknown types and
         * payloads cut short included */
        nak(core, seq, type, EYES_NAK_VERSION_MISMATCH);
        return;
    }
    int decoded = eyes_decode_command(type, frame->payload, frame->length, &command);
    if (decoded == EYES_DECODE_NOT_COMMAND) {
        nak(core, seq, type, EYES_NAK_UNKNOWN_COMMAND); /* an unknown or device -> host type */
        return;
    }
    int unknown_here = eyes_command_since(type) > minor(core); /* a type newer than ours */
    if (decoded == EYES_DECODE_BAD_PAYLOAD) {
        nak(core, seq, type, unknown_here ? EYES_NAK_UNKNOWN_COMMAND : EYES_NAK_BAD_PAYLOAD);
        return;
    }
    if (frame->ver_flags & EYES_FLAG_RETRANSMIT) {
        const eyes_dup_entry *entry = remembered(core, seq, type);
        if (entry != NULL) {
            eyes_dup_entry copy = *entry; /* the memory may move while answering */
            for (unsigned i = 0; i < copy.count; i++) {
                send_answer(core, seq, type, &copy.answers[i]);
            }
            return;
        }
    }
    if (unknown_here) {
        nak(core, seq, type, EYES_NAK_UNKNOWN_COMMAND);
        return;
    }
    if (type == EYES_HELLO) {
        core->dup_count = 0;
    }
    eyes_dup_entry entry;
    memset(&entry, 0, sizeof(entry));
    entry.seq = seq;
    entry.type = type;
    eyes_answer reply;
    memset(&reply, 0, sizeof(reply));
    int code = execute(core, &command, &reply);
    if (code != 0) {
        entry.answers[0].type = EYES_NAK;
        entry.answers[0].code = (uint8_t)code;
        entry.count = 1;
    } else {
        if (reply.type != 0) {
            entry.answers[entry.count++] = reply;
        }
        entry.answers[entry.count++].type = EYES_ACK;
    }
    for (unsigned i = 0; i < entry.count; i++) {
        send_answer(core, seq, type, &entry.answers[i]);
    }
    remember(core, &entry);
    eyes_status_on_change(core); /* the mode or flags it changed, at once (section 9) */
}

void eyes_commands_receive(eyes_core *core, const uint8_t *data, size_t length)
{
    eyes_frame frame;
    for (size_t i = 0; i < length; i++) {
        if (eyes_decoder_byte(&core->decoder, data[i], &frame)) {
            dispatch(core, &frame);
        }
    }
}

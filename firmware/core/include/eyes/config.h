/* Compile-time sizes of the Eyes OF firmware core.
 *
 * Every buffer of the core is sized here; nothing is allocated at run time. Override with -D
 * on the compiler's command line: the Cortex-M4 build of the ADNS-2610 platform uses
 * -DEYES_MAX_WIDTH=18 -DEYES_MAX_HEIGHT=18; the host build (tests, emulator) keeps the defaults
 * so that the emulator's fast profiles with larger sensors run on it too.
 */
#ifndef EYES_CONFIG_H
#define EYES_CONFIG_H

#ifndef EYES_MAX_WIDTH
#define EYES_MAX_WIDTH 64
#endif
#ifndef EYES_MAX_HEIGHT
#define EYES_MAX_HEIGHT 64
#endif
#define EYES_MAX_PIXELS (EYES_MAX_WIDTH * EYES_MAX_HEIGHT)
#define EYES_SENSORS 2

/* Largest payload of a received frame (protocol.md section 4: the host may send up to the
 * device's declared max_payload, which is at least 2048 here). */
#ifndef EYES_RX_MAX_PAYLOAD
#define EYES_RX_MAX_PAYLOAD 2048
#endif
/* Answered commands remembered to answer retransmissions (protocol.md section 7: >= 8). */
#ifndef EYES_DUP_MEMORY
#define EYES_DUP_MEMORY 32
#endif
/* Streams the line can't carry are thinned, not queued (protocol.md section 9): a STEREO_FRAME
 * or an ATTITUDE is sent only when, with it, at most one STEREO_FRAME of the sensors and this
 * many bytes wait in the transmit queue; so an answer, which is never dropped, waits behind
 * at most that much (T-5), and a period too short for the line never stalls the device. */
#ifndef EYES_TX_STREAM_SLACK_BYTES
#define EYES_TX_STREAM_SLACK_BYTES 192
#endif
/* Parameters the device can hold (the table has 15 in protocol 1.1). */
#ifndef EYES_MAX_PARAMS
#define EYES_MAX_PARAMS 32
#endif

#define EYES_MAX_TEXT 64
#define EYES_HEADER_BYTES 4
#define EYES_CRC_BYTES 4
#define EYES_MAX_ENCODED(body) ((body) + (body) / 254 + 1)
/* STEREO_FRAME payload for W x H sensors: 22 + 2 * (4 + W * H). */
#define EYES_STEREO_PAYLOAD(w, h) (22u + 2u * (4u + (unsigned)(w) * (unsigned)(h)))
#define EYES_TX_MAX_PAYLOAD EYES_STEREO_PAYLOAD(EYES_MAX_WIDTH, EYES_MAX_HEIGHT)
#define EYES_TX_MAX_BODY (EYES_TX_MAX_PAYLOAD + EYES_HEADER_BYTES + EYES_CRC_BYTES)
/* Whole wire frame: both delimiters plus the COBS of the body. */
#define EYES_TX_MAX_WIRE (EYES_MAX_ENCODED(EYES_TX_MAX_BODY) + 2)
#define EYES_RX_MAX_ENCODED \
    EYES_MAX_ENCODED(EYES_RX_MAX_PAYLOAD + EYES_HEADER_BYTES + EYES_CRC_BYTES)
/* Transmit buffer: a STEREO_FRAME that does not fit behind what is queued is dropped. Sized
 * from the geometry: 4 KiB, or one STEREO_FRAME of the largest sensors the build takes on the
 * wire plus 1 KiB for the answers and reports queued with it, whichever is larger (18x18:
 * 4 KiB; 64x64: 9 KiB), so that a frame of any size the build takes can be sent. */
#ifndef EYES_TX_BUFFER_BYTES
#define EYES_TX_BUFFER_BYTES (EYES_TX_MAX_WIRE + 1024u > 4096u ? EYES_TX_MAX_WIRE + 1024u : 4096u)
#endif
/* An EYES_TX_BUFFER_BYTES given smaller than one such frame does not compile. */
typedef char eyes_tx_buffer_holds_a_stereo_frame[EYES_TX_BUFFER_BYTES >= EYES_TX_MAX_WIRE ? 1
                                                                                       : -1];
/* Flash record: magic, version, count, (id, value) per parameter, 3 PIDs, CRC. */
#define EYES_FLASH_RECORD_MAX (8 + 6 * EYES_MAX_PARAMS + 18 + 4)

#endif

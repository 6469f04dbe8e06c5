/* The core's differential vectors on the Cortex-M4 (run under qemu-system-arm, mps2-an386):
 *
 * 1. CRC-32 check value, and every golden frame of tests/data/golden.json through the stream
 *    decoder and back through eyes_frame_finish: the same bytes the host's encoder wrote;
 * 2. the flow of every vector pair (generated from eyes_of_gui.flow.estimate_flow_fixed by
 *    firmware/tools/gen_m4_vectors.py), pushed pixel by pixel as the readout delivers them and
 *    solved, and in one call: bit for bit eyes_of_gui.flow's integer method;
 * 3. instruction counts of one pixel push, one solve and one refined solve (double precision,
 *    in software on the M4F's single-precision FPU), from SysTick under QEMU's -icount
 *    (one instruction per virtual ns; SysTick counts the 25 MHz system clock, so one tick is
 *    40 instructions), calibrated on a loop of known length.
 *
 * Prints one line per part and "m4 vectors: passed"; the exit status is the failure count.
 */
#include <inttypes.h>
#include <stdio.h>
#include <string.h>

#include "eyes/codec.h"
#include "eyes/flow.h"
#include "eyes/target.h"
#include "m4_vectors.h"

#define COUNT(array) (sizeof(array) / sizeof((array)[0]))

static int failures;

static void fail(const char *what, unsigned long index)
{
    if (failures++ < 10) {
        printf("m4 vectors: %s (%lu)\n", what, index);
    }
}

static void check_frames(void)
{
    if (eyes_crc32(0, (const uint8_t *)"123456789", 9) != 0xCBF43926u) {
        fail("CRC-32 check value", 0);
    }
    static uint8_t body[EYES_TX_MAX_BODY];
    static uint8_t wire[EYES_TX_MAX_WIRE];
    static eyes_decoder decoder;
    for (size_t i = 0; i < COUNT(GOLDEN_FRAMES); i++) {
        const golden_frame *g = &GOLDEN_FRAMES[i];
        eyes_decoder_init(&decoder);
        eyes_frame frame;
        int delivered = 0;
        size_t payload_length = 0;
        for (size_t j = 0; j < g->length; j++) {
            if (eyes_decoder_byte(&decoder, g->wire[j], &frame)) {
                delivered++;
                payload_length = frame.length;
                memcpy(body + EYES_HEADER_BYTES, frame.payload, frame.length);
                if (frame.type != g->type || frame.seq != g->seq) {
                    fail("golden frame header", i);
                }
            }
        }
        if (delivered != 1) {
            fail("golden frame not delivered once", i);
            continue;
        }
        size_t length = eyes_frame_finish(body, payload_length, g->type, g->seq, 0, wire);
        if (length != g->length || memcmp(wire, g->wire, length) != 0) {
            fail("golden frame re-encoded differently", i);
        }
    }
    printf("frames: CRC-32 check value, %u golden frames decoded and re-encoded byte for byte\n",
           (unsigned)COUNT(GOLDEN_FRAMES));
}

static eyes_flow flow, work;
static eyes_refined_work refined_work;

static void check_flow(void)
{
    unsigned valid = 0;
    for (size_t i = 0; i < COUNT(FLOW_VECTORS); i++) {
        const flow_vector *v = &FLOW_VECTORS[i];
        eyes_flow_result pushed, whole;
        eyes_flow_set_reference(&flow, v->ref, 18, 18, v->dref);
        eyes_flow_reset(&flow);
        for (unsigned p = 0; p < 324; p++) {
            eyes_flow_push(&flow, v->cur[p]);
        }
        eyes_flow_solve(&flow, v->k, &pushed);
        eyes_flow_fixed(&work, v->ref, v->cur, 18, 18, v->dref, v->k, &whole);
        if (pushed.dx_q != v->dx_q || pushed.dy_q != v->dy_q || pushed.code != v->code) {
            fail("pushed flow differs from estimate_flow_fixed", i);
        }
        if (whole.dx_q != pushed.dx_q || whole.dy_q != pushed.dy_q || whole.code != pushed.code) {
            fail("eyes_flow_fixed differs from the pushed flow", i);
        }
        valid += pushed.code == EYES_FLOW_VALID;
    }
    printf("flow: %u pairs (%u valid) bit for bit as estimate_flow_fixed, pushed pixel by pixel "
           "and in one call\n", (unsigned)COUNT(FLOW_VECTORS), valid);
}

/* ---------------------------------------------------------------- instruction counts */

#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)
#define SYSTICK_MAX 0x00FFFFFFu

static void systick_start(void)
{
    SYST_RVR = SYSTICK_MAX;
    SYST_CVR = 0;
    SYST_CSR = 5u; /* enable, processor clock, no interrupt */
}

static uint32_t systick_elapsed(uint32_t start)
{
    return (start - SYST_CVR) & SYSTICK_MAX;
}

/* Ticks for `n` turns of a loop of exactly 4 instructions (subs, nop, nop, bne). */
static uint32_t calibration_ticks(uint32_t n)
{
    uint32_t start = SYST_CVR;
    __asm volatile("1:\n\tsubs %0, %0, #1\n\tnop\n\tnop\n\tbne 1b" : "+r"(n) : : "cc");
    return systick_elapsed(start);
}

/* The moving region (TRACK_TARGET 1) of one frame pair, both sensors, the platform turned by
 * 5 deg between them (each row its own attitude), searched around a predicted bearing. */
static void count_target(double per_tick, const uint8_t *previous, const uint8_t *current)
{
    static eyes_target_memory memory;
    eyes_target_frame frame;
    eyes_target_rows rows;
    eyes_target_fix fix;
    const uint8_t *pixels[EYES_SENSORS] = {previous, previous};
    memset(&frame, 0, sizeof(frame));
    memset(&rows, 0, sizeof(rows));
    rows.ok = 1;
    frame.rows = &rows;
    frame.fov_cdeg = 10000;
    frame.width = frame.height = 18;
    frame.t_us = 0;
    eyes_target_reset(&memory);
    eyes_target_remember(&memory, pixels, 324, &frame, 0);
    pixels[0] = pixels[1] = current;
    for (unsigned r = 0; r < 18; r++) {
        rows.yaw_cdeg[r] = (int32_t)(480 + 2 * r);
    }
    frame.t_us = 211300;
    frame.yaw_cdeg = 500;
    frame.gated = 1;
    frame.gate_yaw_cdeg = 1000;
    const unsigned calls = 20;
    uint32_t ticks = 0;
    for (unsigned i = 0; i < calls; i++) {
        uint32_t start = SYST_CVR;
        eyes_target_find(&memory, pixels, &frame, &fix);
        ticks += systick_elapsed(start);
    }
    printf("instructions: moving region %.0f per frame (mean of %u, both sensors; fix %s)\n",
           per_tick * ticks / calls, calls, fix.valid ? "found" : "none");
    /* The worst case: nothing moved, so the anchor (a frame older than the previous) is
     * searched too. */
    pixels[0] = pixels[1] = previous;
    frame.gated = 0;
    eyes_target_reset(&memory);
    eyes_target_remember(&memory, pixels, 324, &frame, 0); /* the anchor */
    frame.t_us += 211300;
    eyes_target_remember(&memory, pixels, 324, &frame, 0); /* the previous frame */
    frame.t_us += 211300;
    ticks = 0;
    for (unsigned i = 0; i < calls; i++) {
        uint32_t start = SYST_CVR;
        eyes_target_find(&memory, pixels, &frame, &fix);
        ticks += systick_elapsed(start);
    }
    printf("instructions: moving region %.0f per frame when nothing moved (previous and anchor; "
           "fix %s)\n", per_tick * ticks / calls, fix.valid ? "found" : "none");
}

static void count_instructions(void)
{
    systick_start();
    const uint32_t turns = 100000u;
    double per_tick = 4.0 * turns / (double)calibration_ticks(turns);
    const flow_vector *v = &FLOW_VECTORS[COUNT(FLOW_VECTORS) / 2];
    eyes_flow_result result;
    eyes_flow_set_reference(&flow, v->ref, 18, 18, 1);
    const unsigned frames = 40;
    uint32_t push_ticks = 0, solve_ticks = 0;
    for (unsigned f = 0; f < frames; f++) {
        eyes_flow_reset(&flow);
        uint32_t start = SYST_CVR;
        for (unsigned p = 0; p < 324; p++) {
            eyes_flow_push(&flow, v->cur[p]);
        }
        push_ticks += systick_elapsed(start);
        start = SYST_CVR;
        eyes_flow_solve(&flow, 10, &result);
        solve_ticks += systick_elapsed(start);
    }
    eyes_refined_result refined;
    uint32_t start = SYST_CVR;
    eyes_flow_refined(&refined_work, v->ref, v->cur, 18, 18, 1, 10, &refined);
    uint32_t refined_ticks = systick_elapsed(start);
    printf("instructions: %.1f per tick; pixel push %.0f (mean of %u), solve %.0f (mean of %u), "
           "refined solve %.0f (%u iterations)\n", per_tick,
           per_tick * push_ticks / (frames * 324.0), frames * 324u,
           per_tick * solve_ticks / frames, frames, per_tick * refined_ticks,
           (unsigned)refined.iterations);
    count_target(per_tick, v->ref, v->cur);
}

int main(void)
{
    check_frames();
    check_flow();
    count_instructions();
    if (failures) {
        printf("m4 vectors: %d failures\n", failures);
        return failures;
    }
    printf("m4 vectors: passed\n");
    return 0;
}

/* Hand-written SEFF spring step with API 3's supervision: the like-for-like baseline of
 * issue 29 for benchmarks/bench_firmware.py, next to the generated seff_spring_f32_step.
 *
 * The contract of the generated step (docs/embedding.md, "Status codes"; its state struct,
 * status bits, gate and counts come from seff_spring_f32_api.h): the NULL checks
 * (BAD_INPUT, nothing written), the u_max test, the innovation gate per sensor, the
 * latched fault, the held force on a rejected tick, the slew limit, the saturation count
 * (SATURATED), x_post NaN on a rejected tick. The arithmetic is hand_seff_spring.c's
 * (hand_seff_spring_tick.h: the design's constants folded in, its structure used), one
 * function on the good path; what a careful engineer writes by hand:
 *   - the slew limit applied to the force before the time update, so that the state is
 *     advanced once with the force applied (the generated step advances it with the
 *     limited force and corrects it by B_d du when the slew limit acts);
 *   - one test for the gate, the finiteness of u before the limit and of the next state,
 *     and the fault; the rejected tick is out of line (cold, not inlined), as the
 *     generated step's.
 * bench_firmware.py checks the design's structure before it builds; tests/
 * test_hand_baseline.py runs the generated self-test and the generated step's checks on
 * it. Float only (the generated state struct is float). */
#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "baseline_matrices.h"
#include "hand_seff_spring_api3.h"
#include "hand_seff_spring_tick.h"

#if defined(__GNUC__)
#define HAND3_COLD __attribute__((noinline, cold))
#else
#define HAND3_COLD
#endif

static const float hand3_no_ref[3] = {0.0f};

/* v within [lo, hi] (compares and selects: fminf and fmaxf are library calls on a
 * Cortex-M4F) */
static inline float hand3_clamp(float v, float lo, float hi) {
    return (v < lo) ? lo : ((v > hi) ? hi : v);
}

/* Latch the fault with the bits of status; *u = 0. */
static int hand3_latch(seff_spring_f32_state *s, int status, float *u) {
    s->fault = ((uint32_t)SEFF_SPRING_F32_FAULT) | ((uint32_t)status);
    *u = 0.0f;
    return (int)s->fault;
}

/* The rejected tick: x_post NaN; a latched fault returned as it is; else the held force
 * (u_prev within +-u_max, 0 for a u_max not > 0) applied and predicted with, counted,
 * the fault latched at the FAULT_TICKS-th rejection in a row (or a state that cannot
 * advance). */
static HAND3_COLD int hand3_reject(seff_spring_f32_state *s, int status, float u_max,
                                   float *u, float x_post[5]) {
    float held = 0.0f;
    float n[5];
    int i;
    if (x_post != NULL) {
        for (i = 0; i < 5; ++i) {
            x_post[i] = NAN;
        }
    }
    if (s->fault != 0u) {
        *u = 0.0f;
        return (int)s->fault;
    }
    if (u_max > 0.0f) {
        held = hand3_clamp(s->u_prev, -u_max, u_max);
    }
    hand_predict(s->x_pred, held, n);
    if (!isfinite(n[0] + n[1] + n[2] + n[3] + n[4])) {
        return hand3_latch(s, status | SEFF_SPRING_F32_BAD_RESULT, u);
    }
    for (i = 0; i < 5; ++i) {
        s->x_pred[i] = n[i];
    }
    s->u_prev = held;
    if (s->n_rej != 0xFFFFFFFFu) {
        s->n_rej += 1u;
    }
    if (s->n_rej >= SEFF_SPRING_F32_FAULT_TICKS) {
        return hand3_latch(s, status, u);
    }
    *u = held;
    return status;
}

/* A tick that failed the test (e: the innovations): the sensors outside the gate, else BAD_INPUT for a
 * non-finite r, else BAD_RESULT (a latched fault: hand3_reject returns it). */
static HAND3_COLD int hand3_bad_tick(seff_spring_f32_state *s, float e0, float e1,
                                     const float r[3], float u_max, float *u,
                                     float x_post[5]) {
    int bits = 0;
    if (!(fabsf(e0) <= SEFF_SPRING_F32_GATE_X_M_ENC)) {
        bits = SEFF_SPRING_F32_REJECT_X_M_ENC;
    }
    if (!(fabsf(e1) <= SEFF_SPRING_F32_GATE_A_L)) {
        bits |= SEFF_SPRING_F32_REJECT_A_L;
    }
    if (bits == 0) {
        bits = (isfinite(r[0]) && isfinite(r[1]) && isfinite(r[2]))
                   ? SEFF_SPRING_F32_BAD_RESULT : SEFF_SPRING_F32_BAD_INPUT;
    }
    return hand3_reject(s, bits, u_max, u, x_post);
}

int hand3_step(seff_spring_f32_state *s, const float y[2], const float r[3],
               const float K[8], float u_max, float *u, float x_post[5]) {
    /* NULL checks: as the generated step */
    if (s == NULL || y == NULL || K == NULL || u == NULL) {
        return SEFF_SPRING_F32_BAD_INPUT;
    }
    /* K is not checked here: a non-finite K makes u non-finite, caught below. */
    if (!(u_max > 0.0f)) {
        return hand3_reject(s, SEFF_SPRING_F32_BAD_INPUT, u_max, u, x_post);
    }
    if (r == NULL) {
        r = hand3_no_ref;
    }
    {
        const float x[5] = {s->x_pred[0], s->x_pred[1], s->x_pred[2], s->x_pred[3],
                            s->x_pred[4]};
        float e[2];
        float h[5];
        float n[5];
        float u_raw;
        float ul;
        uint32_t n_sat;
        hand_innovation(x, y, e);
        hand_update(x, e, h);
        u_raw = hand_control(h, r, K);
        /* control: the limit, the slew limit (off: du_max 0), then the limit again */
        ul = hand3_clamp(u_raw, -u_max, u_max);
        if (s->du_max > 0.0f) {
            ul = hand3_clamp(hand3_clamp(ul, s->u_prev - s->du_max, s->u_prev + s->du_max),
                             -u_max, u_max);
        }
        hand_predict(h, ul, n);
        /* the gate (and the finiteness test, the fault): one test */
        if (!(fabsf(e[0]) <= SEFF_SPRING_F32_GATE_X_M_ENC
              && fabsf(e[1]) <= SEFF_SPRING_F32_GATE_A_L
              && isfinite(u_raw + n[0] + n[1] + n[2] + n[3] + n[4]))
            || s->fault != 0u) {
            return hand3_bad_tick(s, e[0], e[1], r, u_max, u, x_post);
        }
        /* outputs */
        if (x_post != NULL) {
            x_post[0] = h[0];
            x_post[1] = h[1];
            x_post[2] = h[2];
            x_post[3] = h[3];
            x_post[4] = h[4];
        }
        *u = ul;
        s->x_pred[0] = n[0];
        s->x_pred[1] = n[1];
        s->x_pred[2] = n[2];
        s->x_pred[3] = n[3];
        s->x_pred[4] = n[4];
        n_sat = s->n_sat;
        if (ul != u_raw) {
            if (n_sat != 0xFFFFFFFFu) {
                n_sat += 1u;
            }
        } else {
            n_sat = 0u;
        }
        s->n_sat = n_sat;
        s->n_rej = 0u;
        s->u_prev = ul;
        return (n_sat >= SEFF_SPRING_F32_SATURATION_TICKS) ? SEFF_SPRING_F32_SATURATED
                                                           : SEFF_SPRING_F32_OK;
    }
}

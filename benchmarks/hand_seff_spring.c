/* Hand-written SEFF spring step, one function and unrolled: the fair baseline of issue 15
 * (item 2) for benchmarks/bench_firmware.py, next to the generated seff_spring_f32_step.
 *
 * What a careful engineer writes by hand for this model, with the same API and semantics
 * as the generated step had with API 2's checks (hand_seff_spring.h): one function, every
 * loop unrolled, the state read once into registers and written once, the arithmetic of
 * hand_seff_spring_tick.h (the design's constants folded in, the model's structure used);
 *   - u limited to +-u_max;
 *   - the generated step's NULL checks of s, y, K and u (BAD_INPUT, nothing written);
 *   - one finiteness test on the good path (u before the limit and the next state); y
 *     and r are looked at only when it fails.
 * hand_seff_spring_api3.c is the same arithmetic with API 3's supervision.
 * bench_firmware.py checks the structural facts on the design before it builds;
 * tests/test_hand_baseline.py checks the outputs against the NumPy reference within the
 * float32 bound (sea_codegen.reference.step_error_bound). */
#include <math.h>
#include <stddef.h>

#include "hand_seff_spring.h"
#include "hand_seff_spring_tick.h"

static const real hand_no_ref[HAND_N_REF] = {0};

int hand_step(hand_state *s, const real y[2], const real r[HAND_N_REF],
              const real K[HAND_N_GAINS], real u_max, real *u, real x_post[HAND_N]) {
    /* NULL checks: as the generated step */
    if (s == NULL || y == NULL || K == NULL || u == NULL) {
        return HAND_BAD_INPUT;
    }
    /* K is not checked here: a non-finite K makes u non-finite, caught below. */
    if (!(u_max > 0)) {
        *u = 0;
        return HAND_BAD_INPUT;
    }
    if (r == NULL) {
        r = hand_no_ref;
    }
    {
        const real x[5] = {s->x_pred[0], s->x_pred[1], s->x_pred[2], s->x_pred[3],
                           s->x_pred[4]};
        real e[2];
        real h[5];
        real n[5];
        real u_raw;
        real ul;
        hand_innovation(x, y, e);
        hand_update(x, e, h);
        u_raw = hand_control(h, r, K);
        /* control: the limit */
        ul = u_raw;
        if (ul > u_max) {
            ul = u_max;
        } else if (ul < -u_max) {
            ul = -u_max;
        }
        hand_predict(h, ul, n);
        {
            /* finiteness test */
            if (!isfinite(u_raw + n[0] + n[1] + n[2] + n[3] + n[4])) {
                *u = 0;
                if (!(isfinite(y[0]) && isfinite(y[1]))) {
                    return HAND_BAD_INPUT;
                }
                if (x_post != NULL) {
                    x_post[0] = h[0];
                    x_post[1] = h[1];
                    x_post[2] = h[2];
                    x_post[3] = h[3];
                    x_post[4] = h[4];
                }
                return (isfinite(r[0]) && isfinite(r[1]) && isfinite(r[2]))
                           ? HAND_BAD_RESULT : HAND_BAD_INPUT;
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
        }
    }
    return HAND_OK;
}

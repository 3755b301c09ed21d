/* The hand-written SEFF spring step of benchmarks/hand_seff_spring.c: the API and the
 * semantics of the generated seff_spring_f32_step (state struct, status codes, the
 * reference r (NULL: at rest), run-time K[8], the force limit, the finiteness checks). */
#ifndef HAND_SEFF_SPRING_H
#define HAND_SEFF_SPRING_H

#include "baseline_matrices.h" /* real, BL_N, BL_A, BL_B, BL_C, BL_M (the design's) */

#define HAND_N 5
#define HAND_N_REF 3
#define HAND_N_GAINS 8
#define HAND_OK 0
#define HAND_BAD_INPUT 1
#define HAND_BAD_RESULT 2

typedef struct {
    real x_pred[HAND_N]; /* xdot_m, x_m, xdot_l, x_l, f_ext */
} hand_state;

int hand_step(hand_state *s, const real y[2], const real r[HAND_N_REF],
              const real K[HAND_N_GAINS], real u_max, real *u, real x_post[HAND_N]);

#endif /* HAND_SEFF_SPRING_H */

/* The hand-written SEFF spring step of benchmarks/hand_seff_spring_api3.c: the contract of
 * the generated seff_spring_f32_step with API 3's supervision (its state struct, status
 * bits, gate and counts, from the generated header), hand-written. */
#ifndef HAND_SEFF_SPRING_API3_H
#define HAND_SEFF_SPRING_API3_H

#include "seff_spring_f32_api.h"

int hand3_step(seff_spring_f32_state *s, const float y[2], const float r[3],
               const float K[8], float u_max, float *u, float x_post[5]);

#endif /* HAND_SEFF_SPRING_API3_H */

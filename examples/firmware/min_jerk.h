/* Minimum-jerk trajectory generator (float32 only, no libm, no globals): a point-to-point
 * move from A to B [m] over T [s] starting at t_start [s], sampled with its derivatives,
 * for the reference input r of the generated SEFF step (r[N_REF] = { x_lr [m], xdot_lr
 * [m/s], xddot_lr [m/s^2] (, xdddot_lr [m/s^3]) }). Copy min_jerk.h and min_jerk.c.
 *
 *   s = (t - t_start) / T,   x = A + (B - A) (10 s^3 - 15 s^4 + 6 s^5)   for 0 < s < 1,
 *   x = A before the start (s <= 0), x = B from the end on (s >= 1), derivatives 0 there.
 *
 * Position, velocity and acceleration are continuous everywhere (at both ends the
 * velocity and the acceleration are 0 and the position is exactly A, exactly B); the jerk
 * is the only one that jumps at the ends, from 0 to 60 (B - A) / T^3 at the start and back
 * to 0 at the end (the minimum-jerk move's property, not a rounding effect): a law that
 * reads the jerk (SEFF Voigt, r[3]) turns it into a force step of K_r[3] times that.
 * Moves chain without a jump: sample the next move (its A = this move's B) from its start.
 *
 * The clock: t and t_start are float32 seconds, so a clock of the uptime loses resolution
 * (its rounding is 0.12 ms at t = 1000 s, a quarter of a 1 kHz tick at one hour). In a
 * firmware that runs for long, count ticks in an integer and pass the time since the
 * move's start: min_jerk_init(&m, a, b, T, 0.0f), then
 * min_jerk_sample(&m, (float)(int32_t)(tick - start_tick) * Ts, r, n) (negative before
 * the start: A).
 *
 * Cost: one multiply-add chain, no division per sample (1/T is precomputed). */
#ifndef MIN_JERK_H
#define MIN_JERK_H

typedef struct {
    float a;       /* start position A [m] */
    float b;       /* end position B [m] */
    float t_start; /* start time [s] */
    float inv_t;   /* 1 / T [1/s] */
    float d1;      /* (B - A) / T   [m/s] */
    float d2;      /* (B - A) / T^2 [m/s^2] */
    float d3;      /* (B - A) / T^3 [m/s^3] */
} min_jerk;

/* Set up a move from a to b [m] over t_move [s], starting at t_start [s]. Returns 0, or 1
 * (m not written) if a value is not finite, t_move is not > 0, or the derivative scales
 * overflow float. */
int min_jerk_init(min_jerk *m, float a, float b, float t_move, float t_start);

/* The reference at time t [s] (same clock as t_start): r[0] = x [m], then n - 1
 * derivatives (n = 1..4: velocity [m/s], acceleration [m/s^2], jerk [m/s^3]). Before the
 * start and for a t that is NaN: A and zeros; from the end on: B and zeros. */
void min_jerk_sample(const min_jerk *m, float t, float *r, int n);

#endif

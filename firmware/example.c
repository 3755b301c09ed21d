/* Example SEA firmware: a 1 kHz tick reads the sensor values (N_Y: the step's y, two for the
 * paper's sensors, for two encoders and for BIC) and the load position
 * reference, calls the generated step and writes the motor force. The controller is chosen
 * at compile time:
 *   -DCTRL_SEFF_SPRING (default), -DCTRL_SEFF_VOIGT or -DCTRL_BIC (BIC / BIC-AF by gains).
 * It also builds against a generated folder from before the reference input (no
 * <STEP>_N_REF: the old step signature, no reference), which the tests use to show that
 * the step with a zero reference is bit for bit the old one.
 * Built with -DSEA_DESIGN_HEADER (firmware/build.sh does so when the generated folder has
 * the sea_design.h of `sea-codegen generate --design`), a design with free gains
 * (SEA_DESIGN_FREE_GAINS) copies SEA_DESIGN_K over the gains after <prefix>_gains has
 * checked the tuning, as that header asks.
 *
 * The enable sequence (docs/embedding.md, "Start-up"): the first tick starts the filter from
 * its readings (<prefix>_start, with the board's reference of that tick: a trajectory
 * should start at the current position), and the force limit ramps in over RAMP_TICKS
 * ticks, u_max (k + 1) / RAMP_TICKS on the k-th tick from the start (u_max: the drive's
 * limit, which a design generated for firmware has). A step from before the reference has
 * no _start: its filter starts as it did, _init (SEFF at 0; BIC at the first readings).
 *
 * Before the tick starts, main runs the step's known-answer self-test (<prefix>_self_test,
 * docs/embedding.md "Identity and self-test") and stays with the drive off (returns 1)
 * unless it passes; a step from before the reference has no self-test. */
#include <stdint.h>
#include <string.h>

#include "board.h"
#ifdef SEA_DESIGN_HEADER
#include "sea_design.h"
#endif

#if defined(CTRL_SEFF_VOIGT)
#include "seff_voigt_f32_api.h"
#define STEP_PREFIX(x) seff_voigt_f32_##x
#define STEP_OK SEFF_VOIGT_F32_OK
#define N_STATE SEFF_VOIGT_F32_N
#define N_TUNING SEFF_VOIGT_F32_N_TUNING
#define STEP_BAD_INPUT SEFF_VOIGT_F32_BAD_INPUT
#ifdef SEFF_VOIGT_F32_N_REF
#define N_REF SEFF_VOIGT_F32_N_REF
#define N_GAINS SEFF_VOIGT_F32_N_GAINS
#endif
#ifdef SEFF_VOIGT_F32_N_Y
#define N_Y SEFF_VOIGT_F32_N_Y
#endif
#elif defined(CTRL_BIC)
#include "bic_f32_api.h"
#define STEP_PREFIX(x) bic_f32_##x
#define STEP_OK BIC_F32_OK
#define N_STATE 0
#define N_TUNING 7
#define STEP_BAD_INPUT BIC_F32_BAD_INPUT
#ifdef BIC_F32_N_REF
#define N_REF BIC_F32_N_REF
#define N_GAINS BIC_F32_N_GAINS
#else
#define N_GAINS 6
#endif
#else
#include "seff_spring_f32_api.h"
#define STEP_PREFIX(x) seff_spring_f32_##x
#define STEP_OK SEFF_SPRING_F32_OK
#define N_STATE SEFF_SPRING_F32_N
#define N_TUNING SEFF_SPRING_F32_N_TUNING
#define STEP_BAD_INPUT SEFF_SPRING_F32_BAD_INPUT
#ifdef SEFF_SPRING_F32_N_REF
#define N_REF SEFF_SPRING_F32_N_REF
#define N_GAINS SEFF_SPRING_F32_N_GAINS
#endif
#ifdef SEFF_SPRING_F32_N_Y /* a design of another sensor set, e.g. two encoders */
#define N_Y SEFF_SPRING_F32_N_Y
#endif
#endif
#ifndef N_GAINS
#define N_GAINS N_STATE /* a step from before the reference: K on x_e only */
#endif
#ifndef N_Y
#define N_Y 2 /* the paper's sensors (x_m_enc, a_l), BIC's two encoders */
#endif

#define CORE_CLOCK_HZ 25000000u /* mps2-an386 */
#define TICK_HZ 1000u
#define RAMP_TICKS 64u /* force ramp-in [ticks]; a power of two: its limits are exact */

/* The application's state (the generated code itself has none). */
static STEP_PREFIX(state) ctrl;
static float gains[N_GAINS];
static float u_max;
static uint32_t ticks_started; /* ticks since the start; 0: not started */

void SysTick_Handler(void);

/* The force limit of the k-th tick from the start [N]: u_max (k + 1) / RAMP_TICKS, then
 * u_max. */
static float ramp_limit(uint32_t k) {
    return (k < RAMP_TICKS) ? u_max * ((float)(k + 1u) * (1.0f / (float)RAMP_TICKS)) : u_max;
}

/* The start from the first readings y [SI] and the first reference r (0: started). */
#ifdef N_REF
static int enable(const float y[N_Y], const float *r) {
    return STEP_PREFIX(start)(&ctrl, y, r);
}
#else /* a step from before the reference (and _start) */
static int enable(const float y[N_Y], const float *r) {
    (void)r;
#if N_STATE > 0
    (void)y;
    STEP_PREFIX(init)(&ctrl);
#else
    STEP_PREFIX(init)(&ctrl, y[0], y[1]);
#endif
    return 0;
}
#endif

void SysTick_Handler(void) {
    float y[N_Y]; /* the readings, in the order of the step's y */
    float u;
#if N_STATE > 0
    float x_post[N_STATE] = {0.0f};
#endif
#ifdef N_REF
    float r[N_REF]; /* x_lr [m] and its derivatives, from the trajectory generator */
#endif
    int status;
    float limit;
    board_read_sensors(y, N_Y);
#ifdef N_REF
    board_read_reference(r, N_REF);
#define REF r
#else
#define REF 0
#endif
    if (ticks_started == 0u && enable(y, REF) != 0) {
        u = 0.0f; /* not started (a non-finite first reading): no force, next tick again */
        status = STEP_BAD_INPUT;
    } else {
        limit = ramp_limit(ticks_started);
        if (ticks_started < RAMP_TICKS) {
            ++ticks_started;
        }
#ifdef N_REF
#if N_STATE > 0
        status = STEP_PREFIX(step)(&ctrl, y, r, gains, limit, &u, x_post);
#else
        status = STEP_PREFIX(step)(&ctrl, y, r, gains, limit, &u);
#endif
#else
#if N_STATE > 0
        status = STEP_PREFIX(step)(&ctrl, y, gains, limit, &u, x_post);
#else
        status = STEP_PREFIX(step)(&ctrl, y, gains, limit, &u);
#endif
#endif
    }
#if N_STATE > 0
    board_write_motor_force(u, status, x_post, N_STATE);
    board_log(ctrl.x_pred, N_STATE); /* telemetry: the filter state for the next tick */
#else
    board_write_motor_force(u, status, 0, 0);
#endif
}

int main(void) {
    float tuning[N_TUNING];
#ifdef N_REF
    if (STEP_PREFIX(self_test)() != STEP_OK) {
        return 1; /* the step is not the one generated (flash, build): the drive stays off */
    }
#endif
    board_init(tuning, N_TUNING, &u_max);
    if (STEP_PREFIX(gains)(tuning, gains) != 0) {
        return 1;
    }
#if defined(SEA_DESIGN_FREE_GAINS) && !defined(CTRL_SEFF_VOIGT) && !defined(CTRL_BIC)
    {
        static const float design_gains[N_GAINS] = SEA_DESIGN_K;
        memcpy(gains, design_gains, sizeof design_gains);
    }
#endif
    board_log(gains, N_GAINS);
    /* the filter starts at the first tick, from its readings (enable) */
    board_start_tick(CORE_CLOCK_HZ, TICK_HZ);
    for (;;) {
        __asm__ volatile("wfi");
    }
}

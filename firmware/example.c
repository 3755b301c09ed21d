/* Example SEA firmware: a 1 kHz tick reads two sensor values, calls the generated step and
 * writes the motor force. The controller is chosen at compile time:
 *   -DCTRL_SEFF_SPRING (default), -DCTRL_SEFF_VOIGT or -DCTRL_BIC (BIC / BIC-AF by gains). */
#include <stdint.h>

#include "board.h"

#if defined(CTRL_SEFF_VOIGT)
#include "seff_voigt_f32_api.h"
#define STEP_PREFIX(x) seff_voigt_f32_##x
#define N_STATE SEFF_VOIGT_F32_N
#define N_TUNING SEFF_VOIGT_F32_N_TUNING
#define N_GAINS SEFF_VOIGT_F32_N
#elif defined(CTRL_BIC)
#include "bic_f32_api.h"
#define STEP_PREFIX(x) bic_f32_##x
#define N_STATE 0
#define N_TUNING 7
#define N_GAINS 6
#else
#include "seff_spring_f32_api.h"
#define STEP_PREFIX(x) seff_spring_f32_##x
#define N_STATE SEFF_SPRING_F32_N
#define N_TUNING SEFF_SPRING_F32_N_TUNING
#define N_GAINS SEFF_SPRING_F32_N
#endif

#define CORE_CLOCK_HZ 25000000u /* mps2-an386 */
#define TICK_HZ 1000u

/* The application's state (the generated code itself has none). */
static STEP_PREFIX(state) ctrl;
static float gains[N_GAINS];
static float u_max;

void SysTick_Handler(void);

void SysTick_Handler(void) {
    float y[2];
    float u;
#if N_STATE > 0
    float x_post[N_STATE] = {0.0f};
#endif
    int status;
    board_read_sensors(y);
#if N_STATE > 0
    status = STEP_PREFIX(step)(&ctrl, y, gains, u_max, &u, x_post);
    board_write_motor_force(u, status, x_post, N_STATE);
    board_log(ctrl.x_pred, N_STATE); /* telemetry: the filter state for the next tick */
#else
    status = STEP_PREFIX(step)(&ctrl, y, gains, u_max, &u);
    board_write_motor_force(u, status, 0, 0);
#endif
}

int main(void) {
    float tuning[N_TUNING];
    board_init(tuning, N_TUNING, &u_max);
    if (STEP_PREFIX(gains)(tuning, gains) != 0) {
        return 1;
    }
    board_log(gains, N_GAINS);
#if N_STATE > 0
    STEP_PREFIX(init)(&ctrl);
#else
    STEP_PREFIX(init)(&ctrl, 0.0f, 0.0f);
#endif
    board_start_tick(CORE_CLOCK_HZ, TICK_HZ);
    for (;;) {
        __asm__ volatile("wfi");
    }
}

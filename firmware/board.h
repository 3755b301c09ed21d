/* The two board hooks an SEA firmware provides (plus start-up). The example uses the QEMU
 * board (board_qemu.c: semihosted files); on real hardware read the encoder and the
 * accelerometer, and write the current command of the motor drive. */
#ifndef BOARD_H
#define BOARD_H
#include <stdint.h>

/* Controller set-up the board supplies (QEMU: from the input file's header). */
void board_init(float *tuning, int n_tuning, float *u_max);
/* y[0] = x_m_enc [m] (motor encoder), y[1] = a_l [m/s^2] (load accelerometer) or, for BIC,
 * x_l_enc [m] (load encoder). */
void board_read_sensors(float *y, int n);
/* The load position reference of this tick and its n - 1 derivatives: r = { x_lr [m],
 * xdot_lr [m/s], xddot_lr [m/s^2] (, xdddot_lr [m/s^3]) } (QEMU: from fw_ref.bin if the
 * file exists, else 0; on a real board: the application's trajectory generator). */
void board_read_reference(float *r, int n);
/* u: motor force [N]; status: the step's status code; x_post: the estimate (n values). */
void board_write_motor_force(float u, int status, const float *x_post, int n);
/* Optional telemetry: n floats (QEMU: appended to fw_out.bin). */
void board_log(const float *v, int n);
/* Start the 1 kHz SysTick interrupt for a core clock of clock_hz. */
void board_start_tick(uint32_t clock_hz, uint32_t tick_hz);
#endif

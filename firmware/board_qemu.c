/* QEMU mps2-an386 board: sensors from fw_in.bin, outputs to fw_out.bin (semihosting).
 * fw_in.bin: uint32 n_ticks, uint32 n_tuning, float u_max, float tuning[n_tuning],
 *            then n_ticks x float y[n]   (little endian; n = N_Y of the step, 2 for the
 *            paper's sensors and BIC)
 * fw_ref.bin (optional): n_ticks x float r[n_ref], the reference of each tick; without the
 *            file the reference is 0
 * fw_out.bin: float K[n_gains] (the gains the firmware computed), then per tick
 *             float u, int32 status, float x_post[n], float x_pred[n] (SEFF; n = 0 for BIC). */
#include "board.h"
#include "semihost.h"

static int in_fd = -1;
static int out_fd = -1;
static int ref_fd = -1;
static uint32_t ticks_left;

void board_init(float *tuning, int n_tuning, float *u_max) {
    uint32_t head[2];
    in_fd = sh_open("fw_in.bin", 1);
    out_fd = sh_open("fw_out.bin", 5);
    if (in_fd < 0 || out_fd < 0 || sh_read(in_fd, head, 8) != 0 || (int)head[1] != n_tuning) {
        sh_exit(3);
    }
    ticks_left = head[0];
    ref_fd = sh_open("fw_ref.bin", 1); /* -1 if there is none */
    if (sh_read(in_fd, u_max, 4) != 0 || sh_read(in_fd, tuning, 4 * n_tuning) != 0) {
        sh_exit(4);
    }
}

void board_read_sensors(float *y, int n) {
    if (ticks_left == 0u) {
        sh_exit(0);
    }
    --ticks_left;
    if (sh_read(in_fd, y, 4 * n) != 0) {
        sh_exit(5);
    }
}

void board_read_reference(float *r, int n) {
    int i;
    if (ref_fd < 0) {
        for (i = 0; i < n; ++i) {
            r[i] = 0.0f;
        }
    } else if (sh_read(ref_fd, r, 4 * n) != 0) {
        sh_exit(7);
    }
}

void board_write_motor_force(float u, int status, const float *x_post, int n) {
    int32_t st = status;
    (void)sh_write(out_fd, &u, 4);
    (void)sh_write(out_fd, &st, 4);
    if (n > 0) {
        (void)sh_write(out_fd, x_post, 4 * n);
    }
}

void board_log(const float *v, int n) {
    (void)sh_write(out_fd, v, 4 * n);
}

void board_start_tick(uint32_t clock_hz, uint32_t tick_hz) {
    *(volatile uint32_t *)0xE000E014u = clock_hz / tick_hz - 1u; /* SYST_RVR */
    *(volatile uint32_t *)0xE000E018u = 0u;                      /* SYST_CVR */
    *(volatile uint32_t *)0xE000E010u = 7u; /* SYST_CSR: enable, interrupt, core clock */
}

void Fault_Handler(void) {
    sh_exit(6);
}

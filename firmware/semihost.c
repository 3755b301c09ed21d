#include "semihost.h"

static int sh_call(int op, void *arg) {
    register int r0 __asm__("r0") = op;
    register void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

static int sh_strlen(const char *s) {
    int n = 0;
    while (s[n] != '\0') {
        ++n;
    }
    return n;
}

int sh_open(const char *path, int mode) {
    int args[3];
    args[0] = (int)path;
    args[1] = mode;
    args[2] = sh_strlen(path);
    return sh_call(0x01, args);
}

int sh_read(int fd, void *buf, int len) {
    int args[3];
    args[0] = fd;
    args[1] = (int)buf;
    args[2] = len;
    return sh_call(0x06, args);
}

int sh_write(int fd, const void *buf, int len) {
    int args[3];
    args[0] = fd;
    args[1] = (int)buf;
    args[2] = len;
    return sh_call(0x05, args);
}

void sh_exit(int code) {
    int args[2];
    args[0] = code == 0 ? 0x20026 : 0x20024; /* ADP_Stopped_ApplicationExit / RunTimeError */
    args[1] = code;
    (void)sh_call(0x20, args);
    for (;;) {
    }
}

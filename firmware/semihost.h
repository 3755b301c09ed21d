/* ARM semihosting (the debugger / QEMU provides file I/O and exit). */
#ifndef SEMIHOST_H
#define SEMIHOST_H
int sh_open(const char *path, int mode); /* mode 1: "rb", 5: "wb" */
int sh_read(int fd, void *buf, int len); /* returns bytes NOT read */
int sh_write(int fd, const void *buf, int len);
void sh_exit(int code);
#endif

/* Start-up of a test program on QEMU's mps2-an386 (Cortex-M4F): the vector table, the FPU switched on,
 * .data and .bss set up, newlib's semihosting (librdimon) opened, and main called with the command
 * line the host passed (QEMU's -semihosting-config arg=…). Its return value is the host's exit status. */
#include <stdint.h>
#include <stdlib.h>

extern uint32_t __etext, __data_start, __data_end, __bss_start__, __bss_end__, __stack_top;
extern int main(int argc, char **argv);
extern void initialise_monitor_handles(void);
void Reset_Handler(void);
void _init(void);
void _fini(void);

#define MAX_ARGS 16
#define SYS_GET_CMDLINE 0x15
#define CPACR (*(volatile uint32_t *)0xE000ED88)

static void fault(void) { exit(99); }

__attribute__((section(".vectors"), used)) static void (*const vectors[16])(void) = {
    (void (*)(void))&__stack_top, Reset_Handler, fault, fault, fault, fault, fault, 0, 0, 0, 0, fault, fault, 0,
    fault, fault};

/* newlib calls these around main; the C library here needs no constructors */
void _init(void) {}
void _fini(void) {}

static int semihost(int operation, void *argument)
{
    register int r0 __asm__("r0") = operation;
    register void *r1 __asm__("r1") = argument;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

/* the host's command line, split at spaces (the paths here have none) */
static int arguments(char **argv)
{
    static char line[1024];
    struct { char *buffer; int length; } block = {line, sizeof line - 1};
    int argc = 0;
    char *p = line;
    if (semihost(SYS_GET_CMDLINE, &block) != 0) {
        return 0;
    }
    line[block.length] = '\0';
    while (*p && argc < MAX_ARGS) {
        while (*p == ' ') {
            *p++ = '\0';
        }
        if (*p) {
            argv[argc++] = p;
        }
        while (*p && *p != ' ') {
            ++p;
        }
    }
    return argc;
}

void Reset_Handler(void)
{
    static char *argv[MAX_ARGS + 1];
    uint32_t *src = &__etext, *dst = &__data_start;
    while (dst < &__data_end) {
        *dst++ = *src++;
    }
    for (dst = &__bss_start__; dst < &__bss_end__;) {
        *dst++ = 0;
    }
    CPACR |= 0xFu << 20;   /* CP10 and CP11 (the FPU): full access */
    __asm__ volatile("dsb\n isb");
    initialise_monitor_handles();
    exit(main(arguments(argv), argv));
}

/* Minimal start-up for qemu-system-arm -M mps2-an386 (Cortex-M4F), used by
 * tests/codegen to run the exported replay harness under semihosting: a
 * vector table (initial stack, reset handler), the FPU enabled (CPACR),
 * then newlib's rdimon _start (zeroes .bss, sets up semihosted stdio, calls main). */
extern void _start(void);
extern unsigned long __stack_top;

void Reset_Handler(void) {
  volatile unsigned long* cpacr = (volatile unsigned long*)0xE000ED88UL;
  *cpacr |= 0xFUL << 20; /* CP10, CP11: full access */
  __asm volatile("dsb\n\tisb");
  _start();
  for (;;) {
  }
}

/* No crti/crtn with -nostartfiles: newlib's init/fini arrays call these. */
void _init(void) {}
void _fini(void) {}

void Default_Handler(void) {
  for (;;) {
  }
}

__attribute__((section(".vectors"), used)) static void (*const vectors[16])(void) = {
    (void (*)(void))(&__stack_top), Reset_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler,
    Default_Handler, 0, 0, 0, 0, Default_Handler, Default_Handler, 0, Default_Handler, Default_Handler};

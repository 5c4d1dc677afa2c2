/* Instructions per control step of the exported controller on qemu's
 * Cortex-M4 (mps2-an386) with -icount shift=0 (one instruction per virtual
 * nanosecond): SysTick counts the 25 MHz system clock, so each tick is 40
 * instructions. Steps the controller over a hover-to-step reference with a
 * state that follows it, N steps, and prints instructions per step. */
#include <stdio.h>

#include "qcd_controller.h"

#define SYST_CSR (*(volatile unsigned long*)0xE000E010UL)
#define SYST_RVR (*(volatile unsigned long*)0xE000E014UL)
#define SYST_CVR (*(volatile unsigned long*)0xE000E018UL)

int main(void) {
  static qcd_controller c;
  qcd_real x[12] = {0}, u[4];
  qcd_reference r = {{1, 1, 1}, {0, 0, 0}, {0, 0, 0}, 0, 0, 0};
  unsigned long start, end, ticks = 0;
  const int n = 2000;
  int k, i;
  qcd_controller_reset(&c);
  SYST_RVR = 0x00FFFFFFUL;
  SYST_CVR = 0;
  SYST_CSR = 5; /* enable, processor clock */
  for (k = 0; k < n; ++k) {
    for (i = 0; i < 12; ++i) x[i] = (qcd_real)(0.001 * k * (i % 3 == 0 ? 1 : 0.1));
    start = SYST_CVR;
    qcd_controller_step(&c, x, (qcd_real)100.0, &r, u);
    end = SYST_CVR;
    ticks += (start - end) & 0x00FFFFFFUL;
  }
  printf("steps %d systick_ticks %lu instructions_per_step %.0f\n", n, ticks, 40.0 * (double)ticks / n);
  return 0;
}

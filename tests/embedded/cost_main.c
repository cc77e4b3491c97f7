/* Instructions per uav_policy_act under qemu-system-arm -icount shift=0, where every
   instruction advances the virtual clock by 1 ns: SysTick counts the 168 MHz processor
   clock, so 168 ticks are 1,000 instructions. Each call is timed on its own (the 24-bit
   counter cannot wrap within one) and the cost of reading the counter is subtracted. */
#include <stdint.h>
#include <stdio.h>

#include "uav_policy.h"

extern void initialise_monitor_handles(void);

#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)
#define CALLS 64

int main(void)
{
    uint64_t calls = 0, empty = 0;
    float action[UAV_POLICY_ACTION_DIM];
    int i;
    initialise_monitor_handles();
    SYST_RVR = 0xFFFFFFu;
    SYST_CVR = 0;
    SYST_CSR = 5; /* processor clock, counting, no interrupt */
    for (i = 0; i < CALLS; ++i) {
        const float *obs = uav_policy_test_observation(i % uav_policy_test_count());
        uint32_t t0 = SYST_CVR, t1 = SYST_CVR, t2;
        uav_policy_act(obs, action);
        t2 = SYST_CVR;
        empty += (t0 - t1) & 0xFFFFFFu;
        calls += (t1 - t2) & 0xFFFFFFu;
    }
    /* ticks * 1000 / 168 = instructions */
    printf("instructions_per_call %lu\n", (unsigned long)((calls - empty) * 1000u / 168u / CALLS));
    return 0;
}

/* Runs uav_policy_act on every test vector and prints each action's bits, then the
   self-test's count of mismatches. Built for the host and for the Cortex-M4F. */
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "uav_policy.h"

#ifdef UAV_SEMIHOSTING
extern void initialise_monitor_handles(void);
#endif

static unsigned long bits(float f)
{
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    return (unsigned long)u;
}

int main(void)
{
    int i, j;
    float action[UAV_POLICY_ACTION_DIM];
#ifdef UAV_SEMIHOSTING
    initialise_monitor_handles();
#endif
    for (i = 0; i < uav_policy_test_count(); ++i) {
        uav_policy_act(uav_policy_test_observation(i), action);
        printf("%d", i);
        for (j = 0; j < UAV_POLICY_ACTION_DIM; ++j) {
            printf(" %08lx", bits(action[j]));
        }
        printf("\n");
    }
    printf("self_test %d\n", uav_policy_self_test());
    return 0;
}

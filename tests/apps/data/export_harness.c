/* Runs an exported policy (policy.h / policy.c of `aerograd export`) on
 * observations read from stdin, 16 floats a line in any strtof form (the
 * test writes C99 hex floats, so they arrive exactly), and prints, a line
 * each: the action index (-1 for a continuous policy), the action's 3
 * values, then the network's output, all as hex floats. */
#include <stdio.h>

#include "policy.h"

int main(void) {
  float obs[POLICY_OBS_DIM], action[POLICY_ACTION_DIM], out[POLICY_OUTPUT_DIM];
  int i, index;
  for (;;) {
    for (i = 0; i < POLICY_OBS_DIM; ++i) {
      if (scanf("%a", &obs[i]) != 1) return i == 0 ? 0 : 1; /* a cut-off line is an error */
    }
#if POLICY_DISCRETE
    index = policy_act(obs, action);
#else
    policy_act(obs, action);
    index = -1;
#endif
    policy_network(obs, out);
    printf("%d", index);
    for (i = 0; i < POLICY_ACTION_DIM; ++i) printf(" %a", (double)action[i]);
    for (i = 0; i < POLICY_OUTPUT_DIM; ++i) printf(" %a", (double)out[i]);
    printf("\n");
  }
}

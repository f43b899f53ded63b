/* Latency of an exported policy: policy_act on 64 varied observations,
 * cycled, for N calls (default 1,000,000; first argument), timed with the
 * thread's CPU clock and the wall clock. Build it beside the exported files
 * (docs/deploy.md):
 *   gcc -std=c99 -O2 -I DIR DIR/policy.c bench/export/policy_latency.c -lm -o policy_latency
 * and run ./policy_latency [N]. Prints ns per decision and a checksum of the
 * actions (so that the calls cannot be optimised away). */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "policy.h"

#define N_OBS 64

static double seconds(clockid_t clock) {
  struct timespec t;
  clock_gettime(clock, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

int main(int argc, char **argv) {
  static float obs[N_OBS][POLICY_OBS_DIM];
  float action[POLICY_ACTION_DIM];
  unsigned long state = 12345u;
  long n = argc > 1 ? atol(argv[1]) : 1000000L;
  long k;
  int i, j;
  double checksum = 0, cpu0, wall0, cpu, wall;
  if (n < 1) {
    fprintf(stderr, "policy_latency: N = %s: must be a positive number of calls\n", argv[1]);
    return 2;
  }
  /* Observations in [-1, 1] from a fixed linear congruential sequence. */
  for (i = 0; i < N_OBS; ++i)
    for (j = 0; j < POLICY_OBS_DIM; ++j) {
      state = (state * 1103515245u + 12345u) & 0x7fffffffu;
      obs[i][j] = (float)state / (float)0x7fffffff * 2.0f - 1.0f;
    }
  for (k = 0; k < 1000; ++k) policy_act(obs[k % N_OBS], action); /* warm the caches */
  cpu0 = seconds(CLOCK_THREAD_CPUTIME_ID);
  wall0 = seconds(CLOCK_MONOTONIC);
  for (k = 0; k < n; ++k) {
#if POLICY_DISCRETE
    checksum += policy_act(obs[k % N_OBS], action);
#else
    policy_act(obs[k % N_OBS], action);
    checksum += action[0];
#endif
  }
  cpu = seconds(CLOCK_THREAD_CPUTIME_ID) - cpu0;
  wall = seconds(CLOCK_MONOTONIC) - wall0;
  printf("policy_act: %.1f ns per decision (thread CPU time), %.1f ns wall; %ld calls; checksum %.6g\n",
         1e9 * cpu / (double)n, 1e9 * wall / (double)n, n, checksum);
  return 0;
}

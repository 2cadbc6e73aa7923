/* ncskit: many runs of the networked loop advanced in lockstep, @LANES@ at a time.
 *
 * Appended to the C that CasADi generates for the design's loop_step and to @STEPB@, the same
 * step's statements each repeated over @LANES@ lanes (simulation/compiled.py writes it from
 * CasADi's generated body). One run's step is a chain of dependent operations (the RK4 stages of
 * the rollout follow each other), so a core executing it alone waits on each operation's latency;
 * the lanes are independent runs, so their copies of one statement overlap (and gcc packs them
 * into vector instructions). Each lane performs exactly the operations of the serial loop, in the
 * same order, so every run equals the serial loop's bit for bit.
 *
 *   @NAME@_runb(N, B, state0[B x @S@], R[@NR@ x N], D[B x N], final[B x @S@], diags[B x N x @ND@], w)
 *
 * runs B independent runs for N samples from their own states with their own disturbances and the
 * shared reference R (column-major); diags gets each run's N columns of @ND@ diagnostics one run
 * after the other, final each run's last state. w must hold @NAME@_work_b() doubles. The last
 * group of a B that is not a multiple of @LANES@ fills its idle lanes with a copy of its first run,
 * whose results go to scratch. Re-entrant: only w is written besides the outputs.
 */
#define NCS_S @S@
#define NCS_NR @NR@
#define NCS_ND @ND@
#define NCS_LANES @LANES@

/* Whether this CPU has the instructions of the lane code (checked before the first call). */
CASADI_SYMBOL_EXPORT int @NAME@_supported(void) {
  __builtin_cpu_init();
  return @SUPPORTED@;
}

CASADI_SYMBOL_EXPORT casadi_int @NAME@_work_b(void) {
  /* two state buffers per lane, one scratch state and one scratch diagnostics column for idle lanes */
  return (2 * NCS_LANES + 1) * NCS_S + NCS_ND;
}

CASADI_SYMBOL_EXPORT int @NAME@_runb(casadi_int N, casadi_int B, const casadi_real* state0, const casadi_real* R,
                                     const casadi_real* D, casadi_real* final, casadi_real* diags, casadi_real* w) {
  const casadi_real* arg[3 * NCS_LANES];
  casadi_real* res[2 * NCS_LANES];
  const casadi_real* cur[NCS_LANES];
  casadi_real* scratch_state = w + 2 * NCS_LANES * NCS_S;
  casadi_real* scratch_diag = scratch_state + NCS_S;
  casadi_int g, k, i, l, live;
  int b;
  if (N < 1 || B < 1) return 0;
  for (g = 0; g < B; g += NCS_LANES) {
    live = B - g < NCS_LANES ? B - g : NCS_LANES;
    for (l = 0; l < live; ++l) cur[l] = state0 + (g + l) * NCS_S;
    b = 0;
    for (k = 0; k < N; ++k) {
      for (l = 0; l < NCS_LANES; ++l) {
        casadi_int run = g + (l < live ? l : 0);
        arg[l] = l < live ? cur[l] : cur[0];
        arg[NCS_LANES + l] = R + k * NCS_NR;
        arg[2 * NCS_LANES + l] = D + run * N + k;
        res[l] = l < live ? w + (2 * l + b) * NCS_S : scratch_state;
        res[NCS_LANES + l] = l < live ? diags + (run * N + k) * NCS_ND : scratch_diag;
      }
      if (@STEPB@(arg, res)) return 1;
      for (l = 0; l < live; ++l) cur[l] = res[l];
      b = 1 - b;
    }
    for (l = 0; l < live; ++l)
      for (i = 0; i < NCS_S; ++i) final[(g + l) * NCS_S + i] = cur[l][i];
  }
  return 0;
}

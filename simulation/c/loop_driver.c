/* ncskit: K samples of the networked loop, a serial loop around the CasADi-generated loop step.
 *
 * Appended to the C that CasADi generates for the design's loop_step (exported as @STEP@).
 * It computes exactly what loop_step.mapaccum(K) computes, but the state is double-buffered
 * (or written straight into the states output) instead of being copied at every level of
 * mapaccum's nested decomposition. It is exported with CasADi's external-function API, so
 * casadi.external loads it as an ordinary Function (it can be mapped with "thread").
 *
 *   @NAME@: (state0[@S@], R[@NR@ x @K@], D[1 x @K@]) -> (states[@S@ x @KS@], diags[@ND@ x @K@])
 *
 * states is every state after each sample (@KS@ = @K@) or only the last one (@KS@ = 1).
 * A NULL input is read as zeros and a NULL output is not written, as in CasADi's generated code.
 * @NAME@_run is the same loop for a run-time number of samples, for callers with plain arrays.
 * Only the work vectors handed in by the caller are used (re-entrant, thread-safe).
 */
#define NCS_S @S@
#define NCS_NR @NR@
#define NCS_ND @ND@
#define NCS_K @K@
#define NCS_ALL_STATES @ALL_STATES@
#define NCS_ARG_MAX 16
#define NCS_RES_MAX 16

static const casadi_int ncs_drv_sp_state[3] = {NCS_S, 1, 1};
static const casadi_int ncs_drv_sp_R[3] = {NCS_NR, NCS_K, 1};
static const casadi_int ncs_drv_sp_D[3] = {1, NCS_K, 1};
static const casadi_int ncs_drv_sp_states[3] = {NCS_S, NCS_ALL_STATES ? NCS_K : 1, 1};
static const casadi_int ncs_drv_sp_diags[3] = {NCS_ND, NCS_K, 1};
static const casadi_real ncs_drv_zeros[NCS_S > NCS_NR ? NCS_S : NCS_NR] = {0};

/* N samples from state0; states gets every state (all_states) or the last one; NULL outputs are skipped. */
static int ncs_drv_loop(casadi_int N, int all_states, const casadi_real* state0, const casadi_real* R,
                        const casadi_real* D, casadi_real* states, casadi_real* diags,
                        const casadi_real** step_arg, casadi_real** step_res, casadi_int* iw, casadi_real* w) {
  casadi_real* buf[2];
  casadi_real* step_w = w + 2 * NCS_S;
  const casadi_real* cur = state0 ? state0 : ncs_drv_zeros;
  casadi_int k, i;
  int b = 0;
  buf[0] = w;
  buf[1] = w + NCS_S;
  for (k = 0; k < N; ++k) {
    casadi_real* next = (all_states && states) ? states + k * NCS_S : buf[b];
    step_arg[0] = cur;
    step_arg[1] = R ? R + k * NCS_NR : ncs_drv_zeros;
    step_arg[2] = D ? D + k : ncs_drv_zeros;
    step_res[0] = next;
    step_res[1] = diags ? diags + k * NCS_ND : 0;
    if (@STEP@(step_arg, step_res, iw, step_w, 0)) return 1;
    cur = next;
    b = 1 - b;
  }
  if (!all_states && states && N > 0) {
    for (i = 0; i < NCS_S; ++i) states[i] = cur[i];
  }
  return 0;
}

CASADI_SYMBOL_EXPORT int @NAME@(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w,
                                int mem) {
  (void)mem;
  return ncs_drv_loop(NCS_K, NCS_ALL_STATES, arg[0], arg[1], arg[2], res[0], res[1], arg + 3, res + 2, iw, w);
}

/* For callers that hold plain arrays (simulation.compiled calls it through ctypes): a run of any
 * length N with column-major R (NCS_NR x N), D (N), states (NCS_S x N, or NCS_S when !all_states)
 * and diags (NCS_ND x N); w must hold @NAME@_work's sz_w doubles, iw its sz_iw integers. */
CASADI_SYMBOL_EXPORT int @NAME@_run(casadi_int N, int all_states, const casadi_real* state0, const casadi_real* R,
                                    const casadi_real* D, casadi_real* states, casadi_real* diags,
                                    casadi_int* iw, casadi_real* w) {
  const casadi_real* step_arg[NCS_ARG_MAX];
  casadi_real* step_res[NCS_RES_MAX];
  casadi_int a = 0, r = 0, niw = 0, nw = 0;
  if (@STEP@_work(&a, &r, &niw, &nw) || a > NCS_ARG_MAX || r > NCS_RES_MAX) return 2;
  return ncs_drv_loop(N, all_states, state0, R, D, states, diags, step_arg, step_res, iw, w);
}

CASADI_SYMBOL_EXPORT casadi_int @NAME@_n_in(void) { return 3; }

CASADI_SYMBOL_EXPORT casadi_int @NAME@_n_out(void) { return 2; }

CASADI_SYMBOL_EXPORT const char* @NAME@_name_in(casadi_int i) {
  switch (i) {
    case 0: return "state0";
    case 1: return "R";
    case 2: return "D";
    default: return 0;
  }
}

CASADI_SYMBOL_EXPORT const char* @NAME@_name_out(casadi_int i) {
  switch (i) {
    case 0: return "states";
    case 1: return "diags";
    default: return 0;
  }
}

CASADI_SYMBOL_EXPORT const casadi_int* @NAME@_sparsity_in(casadi_int i) {
  switch (i) {
    case 0: return ncs_drv_sp_state;
    case 1: return ncs_drv_sp_R;
    case 2: return ncs_drv_sp_D;
    default: return 0;
  }
}

CASADI_SYMBOL_EXPORT const casadi_int* @NAME@_sparsity_out(casadi_int i) {
  switch (i) {
    case 0: return ncs_drv_sp_states;
    case 1: return ncs_drv_sp_diags;
    default: return 0;
  }
}

CASADI_SYMBOL_EXPORT int @NAME@_work(casadi_int* sz_arg, casadi_int* sz_res, casadi_int* sz_iw, casadi_int* sz_w) {
  casadi_int a = 0, r = 0, iw = 0, w = 0;
  if (@STEP@_work(&a, &r, &iw, &w)) return 1;
  if (sz_arg) *sz_arg = 3 + a;
  if (sz_res) *sz_res = 2 + r;
  if (sz_iw) *sz_iw = iw;
  if (sz_w) *sz_w = 2 * NCS_S + w;
  return 0;
}

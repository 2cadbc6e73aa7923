/*
 * ncs_controller.h -- fixed-size, allocation-free wrapper around the CasADi-generated controller step.
 *
 * Written by ncskit export-c (ncskit @NCSKIT_VERSION@, CasADi @CASADI_VERSION@) from design
 * @DESIGN_HASH@. Do not edit: regenerate with `ncskit export-c`.
 *
 * Usage:
 *     ncs_state s;
 *     ncs_real u;
 *     ncs_init(&s);
 *     every period NCS_H:  status = ncs_step(&s, y_m, ref, &u);      (y_m = y(t - T), ref = y_d..y_d^(n))
 *     dropped sample:      status = ncs_step_dropped(&s, ref, &u);   (returns NCS_DROPPED: open-loop prediction)
 *
 * Properties: no dynamic allocation, no global mutable state (all file-scope data is const), re-entrant and
 * thread-safe for distinct ncs_state objects. CasADi work arrays are sized at generation time and live on the
 * stack of ncs_step_ex (NCS_WORK_BYTES bytes of arrays plus the locals of the generated function). A step
 * writes the new state into the struct's second buffer and switches to it only when every check passed:
 * it either commits a complete new state or, on any error, leaves the state bit-for-bit unchanged.
 */
#ifndef NCS_CONTROLLER_H
#define NCS_CONTROLLER_H

#include <math.h> /* HUGE_VAL */

#ifdef __cplusplus
extern "C" {
#endif

/* Scalar type of the controller; equals casadi_real in controller.c (@REAL@ precision export). */
typedef @REAL@ ncs_real;
#define NCS_REAL_IS_FLOAT @REAL_IS_FLOAT@

/* ---------------------------------------------------------------------------------------------------------- */
/* Status codes returned by ncs_init / ncs_step*: >= 0 means a control was computed and the state advanced.  */
#define NCS_OK                0  /* normal step: innovation and adaptation active */
#define NCS_DROPPED           1  /* dropped measurement: open-loop prediction, innovation/adaptation gated off */
#define NCS_ERR_NULL         -1  /* a NULL pointer argument; nothing was done */
#define NCS_ERR_MEASUREMENT  -2  /* y_m is NaN or inf: state untouched, *u = last control (hold) */
#define NCS_ERR_REFERENCE    -3  /* a reference entry is NaN or inf: state untouched, *u = last control */
#define NCS_ERR_NONFINITE    -4  /* the step would produce NaN/inf (u or state): state untouched, *u = last control */
#define NCS_ERR_INTERNAL     -5  /* the generated function reported an error: state untouched, *u = last control */

/* ---------------------------------------------------------------------------------------------------------- */
/* Design settings (from the design TOML; see the comment at the end of this file for the full design).      */
@SETTINGS@
/* ---------------------------------------------------------------------------------------------------------- */
/* Certificate digest (ncskit.verification.certify): which verified design these gains belong to.            */
/* NCS_CERT_PRESENT 0 means no certificate was available at export time; the radii are then HUGE_VAL (no bound). */
@CERTIFICATE@
/* ---------------------------------------------------------------------------------------------------------- */
/* Controller state: the full state vector of ncskit's controller_step plus bookkeeping.                     */
typedef struct ncs_state {
    ncs_real buf[2][NCS_STATE_SIZE]; /* double buffer: buf[cur] is the controller state (layout NCS_STATE_*); a */
    int cur;                         /* step writes the other buffer and switches only when it commits */
    ncs_real aux[NCS_AUX_SIZE];  /* diagnostics of the last committed step: x_p (n), y_tilde, u_raw, g_hat, f_hat, s */
    ncs_real u_last;             /* last control returned with status >= 0 (held on errors) */
    unsigned long steps;         /* committed steps (NCS_OK or NCS_DROPPED) */
    unsigned long dropped;       /* committed steps in open-loop mode (NCS_DROPPED) */
    unsigned long rejected;      /* calls that returned an error and left the state untouched */
} ncs_state;

/* The current controller state vector: NCS_STATE_SIZE values, NCS_STATE_<FIELD>_OFFSET / _LEN above.
 * Read it freely; if you write into it, keep it finite (the wrapper's NaN/inf check relies on that). */
#define NCS_STATE_X(s) ((s)->buf[(s)->cur])
ncs_real *ncs_state_vector(ncs_state *state);

/* Reset to the design's initial state (xi_hat = scenario.xhat0, zero filters, W = prior, empty buffers). */
int ncs_init(ncs_state *state);

/* Reset with a given initial observer estimate xi_hat(0) = xhat0[0..NCS_N-1] (must be finite). */
int ncs_init_estimate(ncs_state *state, const ncs_real xhat0[NCS_N]);

/* One period with a received measurement y_m = y(t - T); ref = (y_d, y_d', ..., y_d^(n)) at t.
 * Returns NCS_OK, or an error code (state untouched, *u = last control). */
int ncs_step(ncs_state *state, ncs_real y_m, const ncs_real ref[NCS_N + 1], ncs_real *u);

/* One period without a measurement (packet lost): the controller predicts open loop.
 * Returns NCS_DROPPED, or an error code (state untouched, *u = last control). */
int ncs_step_dropped(ncs_state *state, const ncs_real ref[NCS_N + 1], ncs_real *u);

/* The general step: valid != 0 is ncs_step, valid == 0 is ncs_step_dropped (y_m is then ignored).
 * aux (may be NULL) receives the step's diagnostics (NCS_AUX_SIZE values, see ncs_state.aux). */
int ncs_step_ex(ncs_state *state, ncs_real y_m, const ncs_real ref[NCS_N + 1], int valid, ncs_real *u,
                ncs_real aux[NCS_AUX_SIZE]);

/* A constant, human-readable description of a status code. */
const char *ncs_status_string(int status);

#ifdef __cplusplus
} /* extern "C" */
#endif

/*
 * The design this export was generated from (TOML):
 *
@DESIGN_TOML@
 */
#endif /* NCS_CONTROLLER_H */

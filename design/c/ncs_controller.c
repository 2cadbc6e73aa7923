/*
 * ncs_controller.c -- wrapper around the CasADi-generated ncs_controller_step (controller.c).
 *
 * Written by ncskit export-c from design @DESIGN_HASH@. Do not edit: regenerate with `ncskit export-c`.
 * No dynamic allocation, no mutable file-scope data; every buffer is on the caller's stack or in ncs_state.
 */
#include <string.h>
#include <math.h>

#include "ncs_controller.h"
#include "controller.h"

#ifdef __FAST_MATH__
#error "ncs_controller.c checks inputs and results for NaN/inf; -ffast-math removes those checks. Build without it."
#endif

/* Compile-time checks that the wrapper and the generated code agree (negative array size = error). */
typedef char ncs_check_real_type[(sizeof(ncs_real) == sizeof(casadi_real)) ? 1 : -1];

#define NCS_POS(n) ((n) > 0 ? (n) : 1)
#define NCS_SZ_ARG NCS_POS(ncs_controller_step_SZ_ARG)
#define NCS_SZ_RES NCS_POS(ncs_controller_step_SZ_RES)
#define NCS_SZ_IW NCS_POS(ncs_controller_step_SZ_IW)
#define NCS_SZ_W NCS_POS(ncs_controller_step_SZ_W)

/* The design's initial controller state (ncskit.design.initial_controller_state). Read-only. */
static const ncs_real ncs_initial_state[NCS_STATE_SIZE] = {
@INITIAL_STATE@
};

/* The entries of state_next that the step computes, as {offset, length}. Every other entry is a copy of an input
 * entry (the shift registers of past controls and model states). The committed state is finite by induction:
 * the initial state is finite, inputs are checked, and a non-finite result is never committed. So checking
 * these ranges checks the whole new state. If you write into NCS_STATE_X(state) yourself, keep it finite. */
#define NCS_N_FRESH_RANGES @N_FRESH_RANGES@
static const int ncs_fresh_ranges[NCS_N_FRESH_RANGES > 0 ? NCS_N_FRESH_RANGES : 1][2] = {@FRESH_RANGES@};

static int ncs_finite(ncs_real v)
{
    return isfinite(v) ? 1 : 0;
}

static int ncs_reject(ncs_state *state, ncs_real *u, int status)
{
    state->rejected++;
    *u = state->u_last;
    return status;
}

ncs_real *ncs_state_vector(ncs_state *state)
{
    return state == NULL ? NULL : NCS_STATE_X(state);
}

int ncs_init(ncs_state *state)
{
    if (state == NULL) {
        return NCS_ERR_NULL;
    }
    memcpy(state->buf[0], ncs_initial_state, sizeof(state->buf[0]));
    memcpy(state->buf[1], ncs_initial_state, sizeof(state->buf[1]));
    state->cur = 0;
    memset(state->aux, 0, sizeof(state->aux));
    state->u_last = 0;
    state->steps = 0;
    state->dropped = 0;
    state->rejected = 0;
    return NCS_OK;
}

int ncs_init_estimate(ncs_state *state, const ncs_real xhat0[NCS_N])
{
    int i;
    if (state == NULL || xhat0 == NULL) {
        return NCS_ERR_NULL;
    }
    for (i = 0; i < NCS_N; ++i) {
        if (!ncs_finite(xhat0[i])) {
            return NCS_ERR_MEASUREMENT;
        }
    }
    ncs_init(state);
    for (i = 0; i < NCS_N; ++i) {
        NCS_STATE_X(state)[NCS_STATE_XI_HAT_OFFSET + i] = xhat0[i];
    }
#if NCS_STATE_HAS_ZBUF
    {
        /* Smith predictor: every stored delay-free model state starts at the estimate. */
        int j;
        for (j = 0; j < NCS_STATE_ZBUF_LEN / NCS_N; ++j) {
            for (i = 0; i < NCS_N; ++i) {
                NCS_STATE_X(state)[NCS_STATE_ZBUF_OFFSET + j * NCS_N + i] = xhat0[i];
            }
        }
    }
#endif
    return NCS_OK;
}

int ncs_step_ex(ncs_state *state, ncs_real y_m, const ncs_real ref[NCS_N + 1], int valid, ncs_real *u,
                ncs_real aux[NCS_AUX_SIZE])
{
    const casadi_real *arg[NCS_SZ_ARG];
    casadi_real *res[NCS_SZ_RES];
    casadi_int iw[NCS_SZ_IW];
    casadi_real w[NCS_SZ_W];
    casadi_real aux_next[NCS_AUX_SIZE];
    casadi_real u_next = 0;
    casadi_real valid_in = valid ? 1 : 0;
    casadi_real y_in;
    casadi_real *next;
    int i, flag;

    if (state == NULL || ref == NULL || u == NULL) {
        if (u != NULL && state != NULL) {
            *u = state->u_last;
        }
        return NCS_ERR_NULL;
    }
    if (valid) {
        if (!ncs_finite(y_m)) {
            return ncs_reject(state, u, NCS_ERR_MEASUREMENT);
        }
        y_in = y_m;
    } else {
        y_in = 0; /* ignored by the gated innovation; never let a NaN in */
    }
    for (i = 0; i <= NCS_N; ++i) {
        if (!ncs_finite(ref[i])) {
            return ncs_reject(state, u, NCS_ERR_REFERENCE);
        }
    }

    arg[0] = &y_in;
    arg[1] = ref;
    arg[2] = &valid_in;
    next = state->buf[1 - state->cur];
    arg[3] = NCS_STATE_X(state);
    res[0] = &u_next;
    res[1] = next;
    res[2] = aux_next;
    flag = ncs_controller_step(arg, res, iw, w, 0);
    if (flag != 0) {
        return ncs_reject(state, u, NCS_ERR_INTERNAL);
    }
    if (!ncs_finite(u_next)) {
        return ncs_reject(state, u, NCS_ERR_NONFINITE);
    }
    for (i = 0; i < NCS_N_FRESH_RANGES; ++i) {
        int j, end = ncs_fresh_ranges[i][0] + ncs_fresh_ranges[i][1];
        for (j = ncs_fresh_ranges[i][0]; j < end; ++j) {
            if (!ncs_finite(next[j])) {
                return ncs_reject(state, u, NCS_ERR_NONFINITE);
            }
        }
    }

    /* Commit. */
    state->cur = 1 - state->cur;
    memcpy(state->aux, aux_next, sizeof(state->aux));
    if (aux != NULL) {
        memcpy(aux, aux_next, sizeof(state->aux));
    }
    state->u_last = u_next;
    state->steps++;
    *u = u_next;
    if (!valid) {
        state->dropped++;
        return NCS_DROPPED;
    }
    return NCS_OK;
}

int ncs_step(ncs_state *state, ncs_real y_m, const ncs_real ref[NCS_N + 1], ncs_real *u)
{
    return ncs_step_ex(state, y_m, ref, 1, u, NULL);
}

int ncs_step_dropped(ncs_state *state, const ncs_real ref[NCS_N + 1], ncs_real *u)
{
    return ncs_step_ex(state, 0, ref, 0, u, NULL);
}

const char *ncs_status_string(int status)
{
    switch (status) {
    case NCS_OK:
        return "ok";
    case NCS_DROPPED:
        return "dropped measurement: open-loop prediction";
    case NCS_ERR_NULL:
        return "error: NULL argument";
    case NCS_ERR_MEASUREMENT:
        return "error: measurement is NaN or inf (state untouched)";
    case NCS_ERR_REFERENCE:
        return "error: reference is NaN or inf (state untouched)";
    case NCS_ERR_NONFINITE:
        return "error: step would produce NaN or inf (state untouched)";
    case NCS_ERR_INTERNAL:
        return "error: generated controller step failed (state untouched)";
    default:
        return "unknown status";
    }
}

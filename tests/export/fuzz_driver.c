/*
 * Fuzz and contract driver for an ncskit C export (tests/export/test_export_c.py builds it with ASan + UBSan).
 *
 *     fuzz_driver [iterations [seed]]
 *
 * Random and extreme inputs (NaN, +-inf, +-1e300, DBL_MAX, denormals, NULL pointers) through ncs_step_ex,
 * checking the wrapper's contract on every call:
 *   - an error status leaves x, aux, u_last, steps and dropped bit-for-bit unchanged and returns *u = u_last;
 *   - a NaN/inf measurement gives NCS_ERR_MEASUREMENT, a finite one outside [NCS_Y_MIN, NCS_Y_MAX] NCS_ERR_RANGE,
 *     a NaN/inf reference NCS_ERR_REFERENCE;
 *   - a committed step gives a finite |u| <= NCS_U_MAX and a finite state, and NCS_DROPPED exactly when the
 *     measurement was flagged dropped;
 * and re-entrancy: two states stepped interleaved equal the same two runs done one after the other.
 * Prints one summary line and exits 0 when every check held, 1 otherwise.
 */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ncs_controller.h"

typedef struct {
    unsigned long long s;
} rng_t;

static double uniform01(rng_t *r)
{
    r->s ^= r->s >> 12;
    r->s ^= r->s << 25;
    r->s ^= r->s >> 27;
    return (double)((r->s * 2685821657736338717ULL) >> 11) / 9007199254740992.0;
}

/* A value that is extreme with probability about 1/3, else a moderate number of random scale. */
static double pick(rng_t *r, double scale)
{
    int c = (int)(uniform01(r) * 30.0);
    switch (c) {
    case 0: return NAN;
    case 1: return INFINITY;
    case 2: return -INFINITY;
    case 3: return 1e300;
    case 4: return -1e300;
    case 5: return DBL_MAX;
    case 6: return 4.9e-324;
    case 7: return 1e30;
    case 8: return -1e30;
    case 9: return 0.0;
    default:
        return scale * (2.0 * uniform01(r) - 1.0) * pow(10.0, 4.0 * uniform01(r) - 2.0);
    }
}

/* double -> ncs_real without the undefined out-of-range conversion (C99 6.3.1.5) in a float export. */
static ncs_real to_real(double v)
{
#if NCS_REAL_IS_FLOAT
    if (v > FLT_MAX) return (ncs_real)INFINITY;
    if (v < -FLT_MAX) return (ncs_real)-INFINITY;
#endif
    return (ncs_real)v;
}

static int same_state(ncs_state *a, ncs_state *b)
{
    return memcmp(NCS_STATE_X(a), NCS_STATE_X(b), sizeof(a->buf[0])) == 0 && memcmp(a->aux, b->aux, sizeof(a->aux)) == 0 &&
           memcmp(&a->u_last, &b->u_last, sizeof(a->u_last)) == 0 && a->steps == b->steps &&
           a->dropped == b->dropped;
}

static int finite_state(ncs_state *s)
{
    int i;
    for (i = 0; i < NCS_STATE_SIZE; ++i) {
        if (!isfinite(NCS_STATE_X(s)[i])) return 0;
    }
    return 1;
}

#define FAIL(...) do { fprintf(stderr, "fuzz_driver: FAIL at call %ld: ", it); fprintf(stderr, __VA_ARGS__); \
                       fputc('\n', stderr); return 1; } while (0)

static int reentrancy(void)
{
    ncs_state a, b, a2, b2;
    ncs_real ref[NCS_N + 1], ua, ub;
    long k, it = -1;
    int i;
    ncs_init(&a);
    ncs_init(&b);
    ncs_init(&a2);
    ncs_init(&b2);
    for (k = 0; k < 200; ++k) { /* interleaved */
        for (i = 0; i <= NCS_N; ++i) ref[i] = (ncs_real)(0.1 * sin(0.01 * (double)(k + i)));
        if (ncs_step(&a, (ncs_real)(0.05 * cos(0.02 * (double)k)), ref, &ua) != NCS_OK) FAIL("reentrancy a");
        if (ncs_step_ex(&b, (ncs_real)(-0.03 * sin(0.03 * (double)k)), ref, k % 3 != 0, &ub, NULL) < 0)
            FAIL("reentrancy b");
    }
    for (k = 0; k < 200; ++k) { /* one after the other */
        for (i = 0; i <= NCS_N; ++i) ref[i] = (ncs_real)(0.1 * sin(0.01 * (double)(k + i)));
        ncs_step(&a2, (ncs_real)(0.05 * cos(0.02 * (double)k)), ref, &ua);
    }
    for (k = 0; k < 200; ++k) {
        for (i = 0; i <= NCS_N; ++i) ref[i] = (ncs_real)(0.1 * sin(0.01 * (double)(k + i)));
        ncs_step_ex(&b2, (ncs_real)(-0.03 * sin(0.03 * (double)k)), ref, k % 3 != 0, &ub, NULL);
    }
    if (!same_state(&a, &a2) || !same_state(&b, &b2)) FAIL("interleaved states differ from sequential runs");
    if (b.dropped != 67) FAIL("dropped counter %llu, expected 67", b.dropped);
    return 0;
}

int main(int argc, char **argv)
{
    long iterations = argc > 1 ? strtol(argv[1], NULL, 10) : 20000;
    rng_t rng;
    ncs_state s, before;
    ncs_real ref[NCS_N + 1], u, y, xhat[NCS_N];
    long it = -1, counts[9] = {0};
    int i, status;

    rng.s = argc > 2 ? strtoull(argv[2], NULL, 10) | 1ULL : 88172645463325252ULL;

    /* NULL arguments and status strings. */
    if (ncs_init(NULL) != NCS_ERR_NULL) FAIL("ncs_init(NULL)");
    if (ncs_init(&s) != NCS_OK) FAIL("ncs_init");
    for (i = 0; i <= NCS_N; ++i) ref[i] = 0;
    if (ncs_step(NULL, 0, ref, &u) != NCS_ERR_NULL) FAIL("ncs_step(NULL state)");
    if (ncs_step(&s, 0, NULL, &u) != NCS_ERR_NULL) FAIL("ncs_step(NULL ref)");
    if (ncs_step(&s, 0, ref, NULL) != NCS_ERR_NULL) FAIL("ncs_step(NULL u)");
    if (ncs_step_dropped(&s, NULL, &u) != NCS_ERR_NULL) FAIL("ncs_step_dropped(NULL ref)");
    if (s.steps != 0) FAIL("NULL calls advanced the state");
    for (i = 0; i < NCS_N; ++i) xhat[i] = 0;
    xhat[0] = NAN;
    if (ncs_init_estimate(&s, xhat) != NCS_ERR_MEASUREMENT) FAIL("ncs_init_estimate(NaN)");
    if (ncs_init_estimate(&s, NULL) != NCS_ERR_NULL) FAIL("ncs_init_estimate(NULL)");
    xhat[0] = (ncs_real)0.01;
    if (ncs_init_estimate(&s, xhat) != NCS_OK || NCS_STATE_X(&s)[NCS_STATE_XI_HAT_OFFSET] != xhat[0]) FAIL("ncs_init_estimate");
    for (status = -7; status <= 2; ++status) {
        if (ncs_status_string(status) == NULL || strlen(ncs_status_string(status)) == 0) FAIL("status string");
    }
    if (reentrancy() != 0) return 1;

    ncs_init(&s);
    for (it = 0; it < iterations; ++it) {
        int valid = uniform01(&rng) < 0.8;
        int bad_y, out_of_range, bad_ref = 0, use_aux = uniform01(&rng) < 0.5;
        ncs_real aux[NCS_AUX_SIZE];
        double scale = uniform01(&rng) < 0.9 ? 0.3 : 1e6;
        y = to_real(pick(&rng, scale));
        for (i = 0; i <= NCS_N; ++i) {
            ref[i] = uniform01(&rng) < 0.9 ? (ncs_real)(0.1 * (2.0 * uniform01(&rng) - 1.0)) : to_real(pick(&rng, scale));
            if (!isfinite(ref[i])) bad_ref = 1;
        }
        bad_y = valid && !isfinite(y);
        out_of_range = valid && !bad_y && ((double)y < NCS_Y_MIN || (double)y > NCS_Y_MAX);
        before = s;
        u = (ncs_real)12345.0;
        status = ncs_step_ex(&s, y, ref, valid, &u, use_aux ? aux : NULL);
        if (status < NCS_ERR_RANGE || status > NCS_DROPPED) FAIL("unknown status %d", status);
        counts[status - NCS_ERR_RANGE]++;
        if (bad_y && status != NCS_ERR_MEASUREMENT) FAIL("non-finite y_m gave status %d", status);
        if (out_of_range && status != NCS_ERR_RANGE) FAIL("y_m = %g outside the range gave status %d", (double)y, status);
        if (!bad_y && !out_of_range && bad_ref && status != NCS_ERR_REFERENCE)
            FAIL("non-finite reference gave status %d", status);
        if (status == NCS_ERR_RANGE && !out_of_range) FAIL("y_m = %g inside the range gave NCS_ERR_RANGE", (double)y);
        if (status < 0) {
            if (!same_state(&s, &before)) FAIL("error status %d changed the state", status);
            if (s.rejected != before.rejected + 1) FAIL("rejected counter");
            if (memcmp(&u, &s.u_last, sizeof(u)) != 0) FAIL("error did not hold the last control");
        } else {
            if (status != (valid ? NCS_OK : NCS_DROPPED)) FAIL("status %d for valid = %d", status, valid);
            if (!isfinite(u) || fabs((double)u) > NCS_U_MAX) FAIL("committed u = %g", (double)u);
            if (!finite_state(&s)) FAIL("committed a non-finite state");
            if (s.steps != before.steps + 1) FAIL("steps counter");
            if (use_aux && memcmp(aux, s.aux, sizeof(aux)) != 0) FAIL("aux output differs from state aux");
        }
        if (uniform01(&rng) < 0.02) { /* restart now and then: the design's state, or any finite estimate */
            if (uniform01(&rng) < 0.5) {
                ncs_init(&s);
            } else {
                for (i = 0; i < NCS_N; ++i) {
                    do xhat[i] = to_real(pick(&rng, 10.0)); while (!isfinite(xhat[i]));
                }
                if (ncs_init_estimate(&s, xhat) != NCS_OK) FAIL("ncs_init_estimate(finite)");
            }
        }
    }
    printf("fuzz ok: %ld calls; ok %ld, dropped %ld, err_measurement %ld, err_range %ld, err_reference %ld, "
           "err_nonfinite %ld, err_internal %ld\n", iterations, counts[6], counts[7], counts[4], counts[0], counts[3],
           counts[2], counts[1]);
    return 0;
}

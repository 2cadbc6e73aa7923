/*
 * main.c -- the design's benchmark loop in C: ncs_step against the generated plant step (plant.c),
 * with the two network delay lines of ncskit.design.loop_step, printing the trajectory as CSV.
 *
 * Written by ncskit export-c from design @DESIGN_HASH@. Do not edit: regenerate with `ncskit export-c`.
 *
 *     ./ncs_example [steps [drop_period]]
 *
 * steps defaults to the scenario (NCS_SCENARIO_STEPS); with drop_period = P > 0 every P-th measurement
 * (k % P == P - 1) is dropped and the controller predicts open loop. One CSV line per step k, state before
 * the step (as ncskit's loop diagnostics): t = k h, the reference, the plant state, the control sent, the control
 * applied (u(t - T)), the delayed measurement, the estimate, the prediction and the ncs_step status.
 * The plant is simulated in double precision also when the controller is exported with float.
 */
#include <stdio.h>
#include <stdlib.h>
#include <math.h>

#include "ncs_controller.h"
#include "plant.h"

#define NCS_PI 3.141592653589793

/* ref[i] = y_d^(i)(t) for y_d = offset + A sin(omega t), in the same operation order as ncskit. */
static void reference(double t, double ref[NCS_N + 1])
{
    int i;
    for (i = 0; i <= NCS_N; ++i) {
        ref[i] = NCS_REF_AMPLITUDE * pow(NCS_REF_OMEGA, (double)i) * sin(NCS_REF_OMEGA * t + (double)i * NCS_PI / 2);
    }
    ref[0] = ref[0] + NCS_REF_OFFSET;
}

static double disturbance(double t)
{
#if NCS_SCENARIO_DISTURBANCE_SINE
    return NCS_SCENARIO_D_AMPLITUDE * sin(NCS_SCENARIO_D_OMEGA * t);
#else
    (void)t;
    return 0.0;
#endif
}

static int plant(const double x[NCS_N], double u, double d, double x_next[NCS_N])
{
    const casadi_real *arg[ncs_plant_step_SZ_ARG > 0 ? ncs_plant_step_SZ_ARG : 1];
    casadi_real *res[ncs_plant_step_SZ_RES > 0 ? ncs_plant_step_SZ_RES : 1];
    casadi_int iw[ncs_plant_step_SZ_IW > 0 ? ncs_plant_step_SZ_IW : 1];
    casadi_real w[ncs_plant_step_SZ_W > 0 ? ncs_plant_step_SZ_W : 1];
    arg[0] = x;
    arg[1] = &u;
    arg[2] = &d;
    res[0] = x_next;
    return ncs_plant_step(arg, res, iw, w, 0);
}

int main(int argc, char **argv)
{
    static const double x0[NCS_N] = NCS_SCENARIO_X0;
    long steps = NCS_SCENARIO_STEPS, drop_period = 0, k;
    double x[NCS_N], x_next[NCS_N];
#if NCS_M > 0
    double yline[NCS_M], uline[NCS_M]; /* sensor and actuator lines, newest first */
#endif
    double ref[NCS_N + 1];
    ncs_real ref_c[NCS_N + 1], u = 0;
    ncs_state state;
    int i, status;

    if (argc > 1) {
        steps = strtol(argv[1], NULL, 10);
    }
    if (argc > 2) {
        drop_period = strtol(argv[2], NULL, 10);
    }
    if (steps < 1 || drop_period < 0) {
        fprintf(stderr, "usage: %s [steps >= 1 [drop_period >= 0]]\n", argv[0]);
        return 2;
    }
    if (ncs_init(&state) != NCS_OK) {
        return 1;
    }
    for (i = 0; i < NCS_N; ++i) {
        x[i] = x0[i];
    }
#if NCS_M > 0
    for (i = 0; i < NCS_M; ++i) {
        yline[i] = x0[0]; /* the sensor line starts filled with y(0) */
        uline[i] = 0.0;   /* the actuator line starts with zeros */
    }
#endif

    printf("k,t");
    for (i = 0; i <= NCS_N; ++i) printf(",ref%d", i);
    for (i = 0; i < NCS_N; ++i) printf(",x%d", i + 1);
    printf(",u,u_applied,y_m");
    for (i = 0; i < NCS_N; ++i) printf(",xi_hat%d", i + 1);
    for (i = 0; i < NCS_N; ++i) printf(",x_p%d", i + 1);
    printf(",status\n");

    for (k = 0; k < steps; ++k) {
        double t = (double)k * NCS_H;
        double y_now = x[0], y_m, u_applied, xi_hat[NCS_N];
        int valid = !(drop_period > 0 && k % drop_period == drop_period - 1);
        reference(t, ref);
        for (i = 0; i <= NCS_N; ++i) ref_c[i] = (ncs_real)ref[i];
#if NCS_M > 0
        y_m = yline[NCS_M - 1];
#else
        y_m = y_now;
#endif
        for (i = 0; i < NCS_N; ++i) xi_hat[i] = (double)NCS_STATE_X(&state)[NCS_STATE_XI_HAT_OFFSET + i];
        status = ncs_step_ex(&state, (ncs_real)y_m, ref_c, valid, &u, NULL);
        if (status < 0) {
            fprintf(stderr, "step %ld: %s\n", k, ncs_status_string(status));
        }
#if NCS_M > 0
        u_applied = uline[NCS_M - 1];
#else
        u_applied = (double)u;
#endif
        printf("%ld,%.17g", k, t);
        for (i = 0; i <= NCS_N; ++i) printf(",%.17g", ref[i]);
        for (i = 0; i < NCS_N; ++i) printf(",%.17g", x[i]);
        printf(",%.17g,%.17g,%.17g", (double)u, u_applied, y_m);
        for (i = 0; i < NCS_N; ++i) printf(",%.17g", xi_hat[i]);
        for (i = 0; i < NCS_N; ++i) printf(",%.17g", (double)state.aux[i]);
        printf(",%d\n", status);

        if (plant(x, u_applied, disturbance(t), x_next) != 0) {
            fprintf(stderr, "step %ld: plant step failed\n", k);
            return 1;
        }
        for (i = 0; i < NCS_N; ++i) x[i] = x_next[i];
#if NCS_M > 0
        for (i = NCS_M - 1; i > 0; --i) {
            yline[i] = yline[i - 1];
            uline[i] = uline[i - 1];
        }
        yline[0] = y_now;
        uline[0] = (double)u;
#endif
    }
    return 0;
}

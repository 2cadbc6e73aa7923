/*
 * Prints the controller state after ncs_init and after ncs_init_estimate(xhat0), one value per line
 * (%.17g), for tests/export/test_initial_state.py to compare with initial_controller_state.
 *
 *     estimate_driver xhat0_1 ... xhat0_n
 */
#include <stdio.h>
#include <stdlib.h>

#include "ncs_controller.h"

int main(int argc, char **argv)
{
    ncs_state s;
    ncs_real xhat0[NCS_N];
    int i;
    if (argc != NCS_N + 1) {
        fprintf(stderr, "usage: %s xhat0 (%d numbers)\n", argv[0], NCS_N);
        return 2;
    }
    for (i = 0; i < NCS_N; ++i) {
        xhat0[i] = (ncs_real)strtod(argv[i + 1], NULL);
    }
    if (ncs_init(&s) != NCS_OK) {
        return 1;
    }
    for (i = 0; i < NCS_STATE_SIZE; ++i) {
        printf("%.17g\n", (double)NCS_STATE_X(&s)[i]);
    }
    if (ncs_init_estimate(&s, xhat0) != NCS_OK) {
        return 1;
    }
    for (i = 0; i < NCS_STATE_SIZE; ++i) {
        printf("%.17g\n", (double)NCS_STATE_X(&s)[i]);
    }
    return 0;
}

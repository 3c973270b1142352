/*
 * Example host of the HTAUV MPC core: replays a CSV of measurements through htauv_mpc_step and prints
 * the commands, one line per sample.
 *
 *   htauv_mpc_replay INPUT.csv > OUTPUT.csv
 *
 * INPUT.csv: a header line, then one line per sample with the columns
 *   t, mode, the HTAUV_MPC_NSP set points (HTAUV_MPC_SETPOINT_NAMES), the HTAUV_MPC_NY measurements
 *   (HTAUV_MPC_MEASUREMENT_NAMES); an empty field or "nan" is a sensor dropout.
 * OUTPUT.csv: t, the HTAUV_MPC_NU commands (HTAUV_MPC_INPUT_NAMES), phase, qp_status, iterations, fallback.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <math.h>

#include "htauv_mpc.h"

#define NCOLS (2 + HTAUV_MPC_NSP + HTAUV_MPC_NY)
#define LINE 8192

static htauv_mpc controller;  /* static: no allocation at all */

/* Split one CSV line into NCOLS numbers (empty field: NaN); returns the number of fields read. */
static int parse(char *line, double *values) {
    int n = 0;
    char *p = line;
    while (n < NCOLS) {
        char *end = p;
        while (*end != ',' && *end != '\n' && *end != '\r' && *end != '\0') end++;
        if (end == p) {
            values[n] = NAN;
        } else {
            char *stop;
            char saved = *end;
            *end = '\0';
            values[n] = strtod(p, &stop);
            if (stop == p) values[n] = NAN;
            *end = saved;
        }
        n++;
        if (*end != ',') break;
        p = end + 1;
    }
    return n;
}

int main(int argc, char **argv) {
    static const char *inputs[HTAUV_MPC_NU] = HTAUV_MPC_INPUT_NAMES;
    char line[LINE];
    double values[NCOLS], u[HTAUV_MPC_NU];
    htauv_mpc_status status;
    FILE *in;
    long row = 0;
    int code, j;
    if (argc != 2) {
        fprintf(stderr, "usage: %s INPUT.csv\n", argv[0]);
        return 2;
    }
    in = fopen(argv[1], "r");
    if (in == NULL) {
        fprintf(stderr, "cannot open %s\n", argv[1]);
        return 2;
    }
    code = htauv_mpc_init(&controller);
    if (code != HTAUV_MPC_OK) {
        fprintf(stderr, "htauv_mpc_init: %s\n", htauv_mpc_message(code));
        fclose(in);
        return 1;
    }
    printf("t");
    for (j = 0; j < HTAUV_MPC_NU; j++) printf(",%s", inputs[j]);
    printf(",phase,qp_status,iterations,fallback\n");
    if (fgets(line, LINE, in) == NULL) {  /* the header */
        fclose(in);
        return 0;
    }
    while (fgets(line, LINE, in) != NULL) {
        row++;
        if (parse(line, values) != NCOLS) {
            fprintf(stderr, "line %ld: expected %d columns\n", row + 1, NCOLS);
            fclose(in);
            return 1;
        }
        code = htauv_mpc_step(&controller, values[0], values + 2 + HTAUV_MPC_NSP, NULL, (int)values[1],
                              values + 2, u, &status);
        if (code != HTAUV_MPC_OK) {
            fprintf(stderr, "line %ld: htauv_mpc_step: %s\n", row + 1, htauv_mpc_message(code));
            fclose(in);
            return 1;
        }
        printf("%.17g", values[0]);
        for (j = 0; j < HTAUV_MPC_NU; j++) printf(",%.17g", u[j]);
        printf(",%d,%d,%d,%d\n", status.phase, status.qp_status, status.iterations, status.fallback);
    }
    fclose(in);
    htauv_mpc_release(&controller);
    return 0;
}

/* A C driver of gma's UMAT, as a finite-element code calls it: reads a strain path from a
   file, calls umat_ once per increment with STRAN the last converged strain and DSTRAN the
   increment, keeps STATEV (every increment converges), and prints what umat_ returned.

   Usage: umat_driver PATH_FILE        (a path: see crates/gma-umat/tests/c_drivers.rs)
          umat_driver --bad PROPS_PRESET (the failure cases: bad PROPS, wrong NSTATV)

   Path file: NPROPS, the PROPS, NSTATV, NTENS, NSTEPS, then NSTEPS lines of NTENS total
   strains in the caller's order. Output per step: "S" and NTENS stresses, "D" and NTENS^2
   DDSDDE entries (column-major as stored), "V" and the three trailing STATEV, "E" SSE SPD. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gma.h"

static void call(double *stress, double *statev, double *ddsdde, double *sse, double *spd,
                 const double *stran, const double *dstran, int ntens, int nstatv,
                 const double *props, int nprops, double *pnewdt, int noel) {
    int ndi = 3, nshr = ntens - 3, npt = 1, kstep = 1, kinc = 1;
    double scd = 0, time[2] = {0, 0}, dtime = 1;
    char cmname[80] = "GMA";
    umat_(stress, statev, ddsdde, sse, spd, &scd, NULL, NULL, NULL, NULL, stran, dstran, time,
          &dtime, NULL, NULL, NULL, NULL, cmname, &ndi, &nshr, &ntens, &nstatv, props, &nprops,
          NULL, NULL, pnewdt, NULL, NULL, NULL, &noel, &npt, NULL, NULL, &kstep, &kinc);
}

static int bad(void) {
    double props[6] = {1, 2, 26, 31, 0, 0};
    int nstatv = 6 * 13 + 3;
    double *statev = calloc((size_t)nstatv + 1, sizeof(double));
    double stress[6] = {1, 2, 3, 4, 5, 6}, ddsdde[36] = {0}, sse = 0, spd = 0;
    double stran[6] = {-1e-3, 0, 0, 0, 0, 0}, dstran[6] = {-1e-3, 0, 0, 0, 0, 0};
    for (int i = 0; i < nstatv; i++) statev[i] = 0.0;
    /* 1. A preset that does not exist, twice, without PNEWDT: NaN stresses, STATEV kept. */
    props[1] = 9;
    for (int k = 0; k < 2; k++)
        call(stress, statev, ddsdde, &sse, &spd, stran, dstran, 6, nstatv, props, 6, NULL, k);
    printf("badprops stress0_is_nan %d statev_zero %d\n", isnan(stress[0]), statev[0] == 0.0);
    /* 2. A wrong NSTATV with PNEWDT given: PNEWDT = 0.5, stress and STATEV untouched. */
    props[1] = 2;
    double pnewdt = 1.0;
    for (int i = 0; i < 6; i++) stress[i] = i + 1;
    call(stress, statev, ddsdde, &sse, &spd, stran, dstran, 6, nstatv - 1, props, 6, &pnewdt, 7);
    printf("nstatv pnewdt %.17g stress0 %.17g statev_zero %d\n", pnewdt, stress[0],
           statev[0] == 0.0);
    /* 3. A strain that is no deformation (1 + 2 e22 <= 0): PNEWDT = 0.5, STATEV kept. */
    double crushed[6] = {0, -0.6, 0, 0, 0, 0}, zero[6] = {0};
    pnewdt = 1.0;
    call(stress, statev, ddsdde, &sse, &spd, crushed, zero, 6, nstatv, props, 6, &pnewdt, 8);
    printf("strain pnewdt %.17g statev_zero %d\n", pnewdt, statev[0] == 0.0);
    /* 4. NULL PROPS and NULL NTENS must not crash. */
    int ntens = 6, nprops = 6, ndi = 3, nshr = 3;
    umat_(stress, statev, ddsdde, NULL, NULL, NULL, NULL, NULL, NULL, NULL, stran, dstran, NULL,
          NULL, NULL, NULL, NULL, NULL, NULL, &ndi, &nshr, NULL, &nstatv, props, &nprops, NULL,
          NULL, NULL, NULL, NULL, NULL, NULL, NULL, NULL, NULL, NULL, NULL);
    umat_(stress, statev, ddsdde, NULL, NULL, NULL, NULL, NULL, NULL, NULL, stran, dstran, NULL,
          NULL, NULL, NULL, NULL, NULL, NULL, &ndi, &nshr, &ntens, &nstatv, NULL, &nprops, NULL,
          NULL, NULL, NULL, NULL, NULL, NULL, NULL, NULL, NULL, NULL, NULL);
    printf("nulls survived statev_zero %d\n", statev[0] == 0.0);
    free(statev);
    return 0;
}

int main(int argc, char **argv) {
    if (argc == 2 && strcmp(argv[1], "--bad") == 0) return bad();
    if (argc != 2) {
        fprintf(stderr, "usage: umat_driver PATH_FILE | --bad\n");
        return 2;
    }
    FILE *f = fopen(argv[1], "r");
    if (!f) return 2;
    int nprops, nstatv, ntens, nsteps;
    if (fscanf(f, "%d", &nprops) != 1) return 2;
    double *props = malloc(sizeof(double) * (size_t)nprops);
    for (int i = 0; i < nprops; i++)
        if (fscanf(f, "%lf", &props[i]) != 1) return 2;
    if (fscanf(f, "%d %d %d", &nstatv, &ntens, &nsteps) != 3) return 2;
    double *statev = calloc((size_t)nstatv, sizeof(double));
    double stran[6] = {0}, dstran[6] = {0}, next[6] = {0}, stress[6] = {0}, ddsdde[36] = {0};
    for (int step = 0; step < nsteps; step++) {
        for (int i = 0; i < ntens; i++)
            if (fscanf(f, "%lf", &next[i]) != 1) return 2;
        for (int i = 0; i < ntens; i++) dstran[i] = next[i] - stran[i];
        double sse = 0, spd = -1, pnewdt = 1;
        call(stress, statev, ddsdde, &sse, &spd, stran, dstran, ntens, nstatv, props, nprops,
             &pnewdt, step);
        if (pnewdt != 1) {
            fprintf(stderr, "step %d: the UMAT asked for a smaller increment\n", step);
            return 1;
        }
        printf("S");
        for (int i = 0; i < ntens; i++) printf(" %.17g", stress[i]);
        printf("\nD");
        for (int i = 0; i < ntens * ntens; i++) printf(" %.17g", ddsdde[i]);
        printf("\nV %.17g %.17g %.17g\nE %.17g %.17g\n", statev[nstatv - 3], statev[nstatv - 2],
               statev[nstatv - 1], sse, spd);
        /* The step converged: STRAN moves on to STRAN + DSTRAN, as in Abaqus. */
        for (int i = 0; i < ntens; i++) stran[i] += dstran[i];
    }
    fclose(f);
    free(statev);
    free(props);
    return 0;
}

/* A C driver of gma's C API: a material from a TOML text, a batch of two points, three
   strain increments with the tangent, an update, a revert, reading fields, and the error
   paths (bad TOML, a strain that is no deformation, update with nothing pending). Prints
   what it got; crates/gma-umat/tests/c_drivers.rs compares it with gma's batch. */
#include <stdio.h>
#include <stdlib.h>

#include "gma.h"

static const char *TOML =
    "name = \"c-api\"\ndimension = 3\n[material]\npreset = \"toyoura\"\n"
    "[grid]\nkind = \"lebedev\"\npoints = 50\n";

int main(void) {
    GmaMaterial *bad = gma_material_from_toml("name = \"x\"\ndimension = 3\n[material]\n"
                                              "preset = \"toyora\"\n");
    printf("bad_toml null %d error %s\n", bad == NULL, gma_last_error());
    GmaMaterial *m = gma_material_from_toml(TOML);
    if (!m) {
        printf("error %s\n", gma_last_error());
        return 1;
    }
    size_t nd = gma_material_n_directions(m);
    GmaBatch *b = gma_batch_new(m, 2);
    gma_material_free(m); /* the batch keeps its material */
    printf("directions %zu points %zu\n", nd, gma_batch_n_points(b));
    double strain[12] = {0}, stress[12], tangent[72];
    for (int step = 1; step <= 3; step++) {
        strain[0] = -1e-3 * step;                 /* point 0: oedometric */
        strain[6] = -1e-3 * step;                 /* point 1: with shears */
        strain[6 + 3] = 4e-4 * step;
        strain[6 + 5] = -2e-4 * step;
        int rc = gma_batch_integrate(b, strain, stress, tangent);
        if (rc != GMA_OK) {
            printf("integrate %d %s\n", rc, gma_last_error());
            return 1;
        }
        printf("S");
        for (int i = 0; i < 12; i++) printf(" %.17g", stress[i]);
        printf("\nK");
        for (int i = 0; i < 72; i++) printf(" %.17g", tangent[i]);
        printf("\n");
        gma_batch_update(b);
    }
    /* A trial that is reverted leaves the committed stress. */
    strain[0] = -0.05;
    gma_batch_integrate(b, strain, stress, NULL);
    gma_batch_revert(b);
    printf("update_after_revert %d\n", gma_batch_update(b) == GMA_NOTHING_PENDING);
    double committed[12];
    printf("read_stress %d\nC", gma_batch_read(b, "stress", committed, 12));
    for (int i = 0; i < 12; i++) printf(" %.17g", committed[i]);
    double *d = malloc(sizeof(double) * 2 * nd);
    printf("\nread_field %d\nF", gma_batch_read(b, "D_eta", d, 2 * nd));
    for (size_t i = 0; i < 2 * nd; i++) printf(" %.17g", d[i]);
    /* The message is read after the call returned (C does not order a call's arguments, and
       the last error's text lives until the thread's next failing call). */
    int rc = gma_batch_read(b, "energy", d, 3);
    printf("\nread_wrong_len %d %s\n", rc, gma_last_error());
    rc = gma_batch_read(b, "D_etta", d, 2);
    printf("read_unknown %d %s\n", rc, gma_last_error());
    strain[1] = -0.6;
    rc = gma_batch_integrate(b, strain, stress, NULL);
    printf("not_a_deformation %d %s\n", rc, gma_last_error());
    printf("null_batch %d\n", gma_batch_integrate(NULL, strain, stress, NULL));
    free(d);
    gma_batch_free(b);
    return 0;
}

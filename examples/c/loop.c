/* rsmc from C: the paper's controller (through crates/rsmc-ffi) closing the loop on the
 * single-link robot of the paper (eqs. 1-3: J = 0.5, m = 1, l = 1, g = 9.8), simulated here
 * with 10 Euler substeps per 1-kHz tick, for 5 s of a 0.1-rad step. Prints u every 500 ticks
 * as the hex bits of the float, then an FNV-1a of the bits of every u, then the error paths.
 *
 * Build (the test suite does this with the system C compiler):
 *   cargo build -p rsmc-ffi
 *   cc -std=c99 -Wall -Wextra -I crates/rsmc-ffi/include examples/c/loop.c \
 *      target/debug/librsmc_ffi.a -lm -lpthread -ldl -o loop
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "rsmc.h"

static unsigned bits(float x) {
    unsigned u;
    memcpy(&u, &x, sizeof u);
    return u;
}

int main(void) {
    RsmcParams p;
    if (rsmc_params_paper(&p) != RSMC_STATUS_OK) return 1;
    RsmcController *c = NULL;
    char msg[256];
    if (rsmc_new(&p, &c) != RSMC_STATUS_OK) {
        rsmc_last_error(msg, sizeof msg);
        fprintf(stderr, "rsmc_new: %s\n", msg);
        return 1;
    }
    const float J = 0.5f, m = 1.0f, l = 1.0f, g = 9.8f, h = 1e-4f;
    float q = 0.0f, qd = 0.0f;
    unsigned fnv = 0x811c9dc5u;
    for (int k = 0; k < 5000; k++) {
        RsmcOutput out;
        if (rsmc_update(c, q, 0.1f, 0.0f, 0.0f, &out) != RSMC_STATUS_OK) return 1;
        unsigned b = bits(out.u);
        for (int i = 0; i < 4; i++) {
            fnv ^= (b >> (8 * i)) & 0xffu;
            fnv *= 0x01000193u;
        }
        if (k % 500 == 0) printf("k=%d u=%08x\n", k, b);
        for (int s = 0; s < 10; s++) {
            float qdd = -(m * g * l * sinf(q)) / (2.0f * J) + out.u / J;
            q = q + h * qd;
            qd = qd + h * qdd;
        }
    }
    RsmcEstimates e;
    rsmc_estimates(c, &e);
    printf("fnv=%08x q=%08x x_hat1=%08x\n", fnv, bits(q), bits(e.x_hat1));
    /* the error paths: a bad parameter, a null pointer, a non-finite measurement */
    p.lambda = -1.0f;
    RsmcController *bad = NULL;
    RsmcStatus st = rsmc_new(&p, &bad);
    rsmc_last_error(msg, sizeof msg);
    printf("bad lambda: status=%d message=%s controller=%s\n", (int)st, msg, bad ? "set" : "null");
    st = rsmc_update(NULL, 0.0f, 0.0f, 0.0f, 0.0f, NULL);
    rsmc_last_error(msg, sizeof msg);
    printf("null: status=%d message=%s\n", (int)st, msg);
    RsmcOutput out;
    st = rsmc_update(c, NAN, 0.1f, 0.0f, 0.0f, &out);
    rsmc_last_error(msg, sizeof msg);
    printf("nan: status=%d message=%s\n", (int)st, msg);
    rsmc_free(c);
    return 0;
}

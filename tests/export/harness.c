/* The test harness of an ahead-of-time artefact built with `spinal build --name circuit`.
 *
 * usage: harness STEPS EVERY [INDEX=BITS]...
 *   pins parameter INDEX to the double whose IEEE bits are BITS (hex), then writes to stdout,
 *   as raw little-endian doubles: the parameters after prepare, the initial state, then for
 *   every step the outputs and, every EVERY steps, the whole state. Reads the inputs of every
 *   step from stdin (CIRCUIT_N_INPUTS doubles per step). Exit 3 if `circuit_outputs` disagrees
 *   with the outputs of the step. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "circuit.h"

static circuit_params p;
static circuit_state s;

static void put(const double *x, size_t n) {
    if (n > 0 && fwrite(x, sizeof(double), n, stdout) != n) {
        exit(4);
    }
}

int main(int argc, char **argv) {
    if (argc < 3) {
        fprintf(stderr, "usage: harness STEPS EVERY [INDEX=BITS]...\n");
        return 2;
    }
    long steps = atol(argv[1]);
    long every = atol(argv[2]);
    circuit_defaults(&p);
    for (int a = 3; a < argc; a++) {
        size_t index;
        unsigned long long bits;
        if (sscanf(argv[a], "%zu=%llx", &index, &bits) != 2) {
            return 2;
        }
        double v;
        memcpy(&v, &bits, sizeof v);
        circuit_set_param(&p, index, v);
    }
    circuit_init(&s, &p);
    double in[CIRCUIT_N_INPUTS + 1], out[CIRCUIT_N_OUTPUTS + 1], again[CIRCUIT_N_OUTPUTS + 1];
    for (int k = 0; k < CIRCUIT_N_INPUTS; k++) {
        in[k] = circuit_input_ports[k].default_value;
    }
    put(p.value, CIRCUIT_N_PARAMS);
    put(s.slot, CIRCUIT_N_STATE);
    for (long t = 1; t <= steps; t++) {
        if (CIRCUIT_N_INPUTS > 0 &&
            fread(in, sizeof(double), CIRCUIT_N_INPUTS, stdin) != CIRCUIT_N_INPUTS) {
            return 5;
        }
        circuit_step(&s, in, out, &p);
        circuit_outputs(&s, in, again, &p);
        if (memcmp(out, again, sizeof(double) * CIRCUIT_N_OUTPUTS) != 0) {
            fprintf(stderr, "circuit_outputs differs from the step's outputs at step %ld\n", t);
            return 3;
        }
        put(out, CIRCUIT_N_OUTPUTS);
        if (t % every == 0) {
            put(s.slot, CIRCUIT_N_STATE);
        }
    }
    return 0;
}

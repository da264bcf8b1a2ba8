/* The test harness of an ahead-of-time artefact built with `spinal build --name circuit`.
 *
 * usage: harness STEPS EVERY [INDEX=BITS]...
 *   pins parameter INDEX to the double whose IEEE bits are BITS (hex), then writes to stdout,
 *   as raw little-endian doubles: the parameters after prepare, the initial state, then for
 *   every step the outputs and, every EVERY steps, the whole state. Reads the inputs of every
 *   step from stdin (CIRCUIT_N_INPUTS doubles per step). Exit 3 if `circuit_outputs` disagrees
 *   with the outputs of the step. Then runs the same steps again from the initial state with
 *   one `circuit_run` call: exit 6 if its trace or final state differ from the single steps,
 *   7 if it reports a non-finite value where every step was finite. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "circuit.h"

static circuit_params p;
static circuit_state s, s0;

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
    s0 = s;
    double in[CIRCUIT_N_INPUTS + 1], out[CIRCUIT_N_OUTPUTS + 1], again[CIRCUIT_N_OUTPUTS + 1];
    /* Every step's inputs and outputs, for circuit_run. */
    size_t n_steps = steps > 0 ? (size_t)steps : 0;
    double *all_in = (double *)calloc(n_steps * CIRCUIT_N_INPUTS + 1, sizeof(double));
    double *all_out = (double *)calloc(n_steps * CIRCUIT_N_OUTPUTS + 1, sizeof(double));
    double *trace = (double *)calloc(n_steps * CIRCUIT_N_OUTPUTS + 1, sizeof(double));
    if (!all_in || !all_out || !trace) {
        return 4;
    }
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
        if (CIRCUIT_N_INPUTS > 0) {
            memcpy(all_in + (t - 1) * CIRCUIT_N_INPUTS, in, sizeof(double) * CIRCUIT_N_INPUTS);
        }
        if (CIRCUIT_N_OUTPUTS > 0) {
            memcpy(all_out + (t - 1) * CIRCUIT_N_OUTPUTS, out, sizeof(double) * CIRCUIT_N_OUTPUTS);
        }
    }
    uint32_t bad = circuit_run(&s0, all_in, CIRCUIT_N_INPUTS, trace, &p, n_steps);
    if (memcmp(trace, all_out, sizeof(double) * n_steps * CIRCUIT_N_OUTPUTS) != 0 ||
        memcmp(s0.slot, s.slot, sizeof s.slot) != 0) {
        fprintf(stderr, "circuit_run differs from %zu single steps\n", n_steps);
        return 6;
    }
    if (bad != 0) {
        fprintf(stderr, "circuit_run reports a non-finite value; no step had one\n");
        return 7;
    }
    return 0;
}

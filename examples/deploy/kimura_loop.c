/* Kimura's quadruped controller in a plain C control loop (docs/deploy.md).
 *   spinal build circuits/robots/kimura_quadruped.circuit --target aarch64 -o build
 *   aarch64-linux-gnu-gcc -O2 -I build examples/deploy/kimura_loop.c build/kimura_quadruped.o build/spinal_math.c -lm */
#include <stdio.h>
#include "kimura_quadruped.h"

int main(void) {
    static kimura_quadruped_params p;
    static kimura_quadruped_state s;
    double in[KIMURA_QUADRUPED_N_INPUTS], out[KIMURA_QUADRUPED_N_OUTPUTS];
    kimura_quadruped_defaults(&p);
    kimura_quadruped_init(&s, &p);
    for (int k = 0; k < KIMURA_QUADRUPED_N_INPUTS; k++)
        in[k] = kimura_quadruped_input_ports[k].default_value; /* read_sensors(in) goes here */
    for (int t = 1; t <= 2000; t++) {
        kimura_quadruped_step(&s, in, out, &p);
        int bad = kimura_quadruped_guard_outputs(out);
        if (bad >= 0) { fprintf(stderr, "fault: %s at step %d\n", kimura_quadruped_output_ports[bad].name, t); return 1; }
        if (t % 500 == 0) printf("%d %s %.17g\n", t, kimura_quadruped_output_ports[0].name, out[0]); /* send_commands(out) */
    }
    return 0;
}

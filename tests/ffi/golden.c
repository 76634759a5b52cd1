/* Flies recorded control steps through the uam-ffi C ABI (tests/test_ffi_golden.py).
   Usage: golden INPUTS OUTPUTS. INPUTS: per step 14 doubles (time, dt, euler[3], rates[3],
   velocity[3], command[3]); OUTPUTS: per step 21 doubles (throttle[8], estimate[3],
   estimate_variance[3], rate_command[3], moment_command[3], thrust_command) and the
   status as a double. Then prints the bad-input checks, one "name value" per line. */
#include <math.h>
#include <stdio.h>
#include <stdint.h>
#include <string.h>

#include "uamgpr.h"
#include "uamgpr_model.h"

static UamgprAutopilot autopilot; /* caller-provided storage: a static, no allocation */

int main(int argc, char **argv) {
    if (argc != 3) return 2;
    FILE *in = fopen(argv[1], "rb"), *out = fopen(argv[2], "wb");
    if (!in || !out) return 2;
    printf("abi %u\n", uamgpr_abi_version());
    printf("state_bytes %zu\n", uamgpr_state_bytes());
    printf("not_initialised %d\n", (int)uamgpr_is_initialised(&autopilot));
    UamgprStatus s = uamgpr_init(&autopilot, &uamgpr_model_config);
    printf("init %d\n", (int)s);
    if (s != UAMGPR_OK) return 1;
    double row[14];
    UamgprOutput o;
    /* Before any valid step a refused step outputs the hover trim (and changes nothing). */
    UamgprMeasurement nan_m = {{NAN, 0, 0}, {0, 0, 0}, {0, 0, 0}};
    double zero[3] = {0, 0, 0};
    uamgpr_step(&autopilot, &nan_m, zero, 0.0, 0.001, &o);
    double hover[UAMGPR_NUM_ROTORS];
    memcpy(hover, o.throttle, sizeof hover);
    long steps = 0;
    while (fread(row, sizeof row, 1, in) == 1) {
        UamgprMeasurement m;
        memcpy(m.euler, row + 2, sizeof m.euler);
        memcpy(m.rates, row + 5, sizeof m.rates);
        memcpy(m.velocity, row + 8, sizeof m.velocity);
        s = uamgpr_step(&autopilot, &m, row + 11, row[0], row[1], &o);
        double status = (double)s;
        fwrite(&o, sizeof o, 1, out);
        fwrite(&status, sizeof status, 1, out);
        steps++;
    }
    fclose(in);
    fclose(out);
    printf("steps %ld\n", steps);

    /* Bad input: a NaN measurement keeps the last valid throttles, never NaN. */
    double last[UAMGPR_NUM_ROTORS];
    memcpy(last, o.throttle, sizeof last);
    UamgprMeasurement bad = {{NAN, 0, 0}, {0, 0, 0}, {0, 0, 0}};
    s = uamgpr_step(&autopilot, &bad, zero, 100.0, 0.001, &o);
    int same = memcmp(last, o.throttle, sizeof last) == 0;
    int any_nan = 0;
    for (size_t i = 0; i < sizeof o / sizeof(double); i++) any_nan |= isnan(((double *)&o)[i]);
    printf("nan_status %d\nnan_keeps_last %d\nnan_output_has_nan %d\n", (int)s, same, any_nan);
    bad.euler[0] = 0.0;
    bad.rates[2] = INFINITY;
    printf("inf_status %d\n", (int)uamgpr_step(&autopilot, &bad, zero, 100.0, 0.001, &o));
    UamgprMeasurement level = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
    double nan_command[3] = {0, NAN, 0};
    printf("command_status %d\n", (int)uamgpr_step(&autopilot, &level, nan_command, 100.0, 0.001, &o));
    printf("dt_status %d\n", (int)uamgpr_step(&autopilot, &level, zero, 100.0, 0.0, &o));
    printf("null_status %d\n", (int)uamgpr_step(&autopilot, NULL, zero, 100.0, 0.001, &o));
    /* A null measurement on an initialised autopilot: the last valid throttles too. */
    printf("null_keeps_last %d\n", memcmp(last, o.throttle, sizeof last) == 0);
    printf("null_command_status %d\n", (int)uamgpr_step(&autopilot, &level, NULL, 100.0, 0.001, &o));
    printf("null_command_keeps_last %d\n", memcmp(last, o.throttle, sizeof last) == 0);

    /* A header and a library of different versions. */
    static UamgprAutopilot other;
    UamgprConfig config = uamgpr_model_config;
    config.abi_version = UAMGPR_ABI_VERSION + 1;
    printf("version_status %d\n", (int)uamgpr_init(&other, &config));
    printf("version_message %s\n", uamgpr_status_message(UAMGPR_VERSION_MISMATCH));
    printf("uninitialised_step %d\n", (int)uamgpr_step(&other, &level, zero, 0.0, 0.001, &o));
    /* The f32 entry points do not take double storage for theirs (a cast). */
    printf("f32_on_f64_storage %d\n", (int)uamgpr_is_initialised_f32((const UamgprAutopilotF32 *)&autopilot));

    /* Reset: the next refused step outputs the hover trim again. */
    printf("reset_status %d\n", (int)uamgpr_reset(&autopilot));
    uamgpr_step(&autopilot, &nan_m, zero, 100.0, 0.001, &o);
    printf("reset_hover %d\n", memcmp(hover, o.throttle, sizeof hover) == 0);

    /* Rotor health: out of range refused; rotor 1 failed gets no throttle. */
    double health[UAMGPR_NUM_ROTORS] = {1, 1, 1, 1, 1, 1, 1, 1.5};
    printf("health_bad_status %d\n", (int)uamgpr_set_rotor_health(&autopilot, health));
    health[7] = 1.0;
    health[0] = 0.0;
    printf("health_status %d\n", (int)uamgpr_set_rotor_health(&autopilot, health));
    s = uamgpr_step(&autopilot, &level, zero, 100.0, 0.001, &o);
    printf("failed_rotor_step %d\nfailed_rotor_throttle %.17g\n", (int)s, o.throttle[0]);
    double other_sum = 0.0;
    for (int i = 1; i < UAMGPR_NUM_ROTORS; i++) other_sum += o.throttle[i];
    printf("healthy_rotor_throttle_sum %.17g\n", other_sum);
    printf("health_null %d\n", (int)uamgpr_set_rotor_health(&autopilot, NULL));

    /* A corrupted model: one entry of the p factor off by 10^-4 of L_00 (from_parts
       refuses L L^T - K beyond sqrt(eps) (sigma_f^2 + sigma_n^2 + jitter); smaller
       corruption, a flipped low mantissa bit, is what the data hash is for). */
    static double factor[UAMGPR_MAX_POINTS * UAMGPR_MAX_POINTS];
    config = uamgpr_model_config;
    size_t n = config.models[0].n;
    memcpy(factor, config.models[0].cholesky_factor, n * n * sizeof(double));
    factor[n * (n - 1) + 1] += 1e-4 * factor[0];
    config.models[0].cholesky_factor = factor;
    printf("corrupt_status %d\n", (int)uamgpr_init(&other, &config));
    /* The q model in the p slot: a factor of other hyperparameters. */
    config = uamgpr_model_config;
    config.models[0].cholesky_factor = uamgpr_model_config.models[1].cholesky_factor;
    printf("mismatch_status %d\n", (int)uamgpr_init(&other, &config));
    /* The smallest corruption: the lowest mantissa bit of one alpha entry flipped, which
       from_parts cannot see (alpha is not part of L L^T = K); the SHA-256 refuses it. */
    static double alpha[UAMGPR_MAX_POINTS];
    config = uamgpr_model_config;
    memcpy(alpha, config.models[2].alpha, config.models[2].n * sizeof(double));
    uint64_t bits;
    memcpy(&bits, &alpha[3], sizeof bits);
    bits ^= 1u;
    memcpy(&alpha[3], &bits, sizeof bits);
    config.models[2].alpha = alpha;
    printf("hash_status %d\n", (int)uamgpr_init(&other, &config));
    return 0;
}

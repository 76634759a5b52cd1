/* Flies recorded control steps through the single-precision entry points of the uam-ffi
   C ABI (tests/test_ffi_golden_f32.py), with the header of `uamgpr export --dtype f32`.
   Usage: golden_f32 INPUTS OUTPUTS. INPUTS: per step 14 doubles (time, dt, euler[3],
   rates[3], velocity[3], command[3]), each rounded to float as a flight computer's
   float measurements would be; OUTPUTS: per step 21 floats (throttle[8], estimate[3],
   estimate_variance[3], rate_command[3], moment_command[3], thrust_command) and the
   status as a float. Then prints the bad-input checks, one "name value" per line. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "uamgpr.h"
#include "uamgpr_model.h"

static UamgprAutopilotF32 autopilot; /* caller-provided storage: a static, no allocation */

int main(int argc, char **argv) {
    if (argc != 3) return 2;
    FILE *in = fopen(argv[1], "rb"), *out = fopen(argv[2], "wb");
    if (!in || !out) return 2;
    printf("state_bytes_f32 %zu\n", uamgpr_state_bytes_f32());
    printf("not_initialised %d\n", (int)uamgpr_is_initialised_f32(&autopilot));
    UamgprStatus s = uamgpr_init_f32(&autopilot, &uamgpr_model_config);
    printf("init %d\n", (int)s);
    if (s != UAMGPR_OK) return 1;
    double row[14];
    UamgprOutputF32 o;
    long steps = 0;
    while (fread(row, sizeof row, 1, in) == 1) {
        float r[14];
        for (int i = 0; i < 14; i++) r[i] = (float)row[i];
        UamgprMeasurementF32 m;
        memcpy(m.euler, r + 2, sizeof m.euler);
        memcpy(m.rates, r + 5, sizeof m.rates);
        memcpy(m.velocity, r + 8, sizeof m.velocity);
        s = uamgpr_step_f32(&autopilot, &m, r + 11, r[0], r[1], &o);
        float status = (float)s;
        fwrite(&o, sizeof o, 1, out);
        fwrite(&status, sizeof status, 1, out);
        steps++;
    }
    fclose(in);
    fclose(out);
    printf("steps %ld\n", steps);

    /* Bad input: NaN and infinite measurements keep the last valid throttles, never NaN. */
    float last[UAMGPR_NUM_ROTORS];
    memcpy(last, o.throttle, sizeof last);
    UamgprMeasurementF32 bad = {{NAN, 0, 0}, {0, 0, 0}, {0, 0, 0}};
    float zero[3] = {0, 0, 0};
    s = uamgpr_step_f32(&autopilot, &bad, zero, 100.0f, 0.001f, &o);
    int same = memcmp(last, o.throttle, sizeof last) == 0;
    int any_nan = 0;
    for (size_t i = 0; i < sizeof o / sizeof(float); i++) any_nan |= isnan(((float *)&o)[i]);
    printf("nan_status %d\nnan_keeps_last %d\nnan_output_has_nan %d\n", (int)s, same, any_nan);
    bad.euler[0] = 0.0f;
    bad.velocity[1] = -INFINITY;
    printf("inf_status %d\n", (int)uamgpr_step_f32(&autopilot, &bad, zero, 100.0f, 0.001f, &o));
    same = memcmp(last, o.throttle, sizeof last) == 0;
    printf("inf_keeps_last %d\n", same);

    /* A header and a library of different versions. */
    static UamgprAutopilotF32 other;
    UamgprConfigF32 config = uamgpr_model_config;
    config.abi_version = UAMGPR_ABI_VERSION + 1;
    printf("version_status %d\n", (int)uamgpr_init_f32(&other, &config));
    UamgprMeasurementF32 level = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
    printf("uninitialised_step %d\n", (int)uamgpr_step_f32(&other, &level, zero, 0.0f, 0.001f, &o));
    /* The double entry points do not take float storage for theirs (a cast). */
    printf("f64_on_f32_storage %d\n", (int)uamgpr_is_initialised((const UamgprAutopilot *)&autopilot));
    return 0;
}

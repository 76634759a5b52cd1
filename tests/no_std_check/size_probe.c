/* Links the no_std proof crate's compensated control step (start-up check, GP
   compensator of three exported f32 models, autopilot, allocation) into an executable,
   so that `size` measures what it adds to a firmware image (tests/no_std_check/size.sh). */
float uam_compensated_step(float roll, float pitch);

int main(void) {
    volatile float roll = 0.0f;
    return uam_compensated_step(roll, roll) < 0.0f;
}

//! The scalar of the core (`f32` or `f64`) and its branch-free exponential.

/// The scalar type of the core: `f32` or `f64`.
pub trait Real: nalgebra::RealField + Copy {
    /// eˣ for x ≤ 0, branch-free so that loops over it vectorise, with only `core`
    /// arithmetic, bit operations and (f64) a 64-entry table, no libm. Within 1 ulp of
    /// libm's `exp` over [−700, 0] (f64) and [−87, 0] (f32) in the tests (which allow 2),
    /// monotone, exactly 1 at 0 and exactly 0 below the cutoff (−700 for `f64`, −87 for
    /// `f32`: results stay normal numbers, and a term this small no longer changes a
    /// kernel sum). NaN gives NaN. Positive arguments are outside the contract (correct
    /// while 2ᵏ fits the exponent field, garbage beyond).
    ///
    /// `f64`: x = k·ln2/64 + r, |r| ≤ ln2/128 (Cody-Waite: ln2/64 split in two so that
    /// k·hi is exact), k = 64m + j, eˣ = 2^m · 2^(j/64) · eʳ with 2^(j/64) from a table of
    /// correctly rounded values, eʳ − 1 by its Taylor polynomial of degree 5 (truncation
    /// below 4e-17 relative) and 2^m added to the table value's exponent bits.
    /// `f32`: x = k·ln2 + r, |r| ≤ ½ln2, eʳ by its Taylor polynomial of degree 7
    /// (truncation below 6e-9) as 1 + (r + r² Q(r)) with Q by Estrin's scheme, times 2ᵏ
    /// built in the exponent bits.
    fn exp_nonpositive(self) -> Self;
}

impl Real for f32 {
    #[inline(always)]
    fn exp_nonpositive(self) -> f32 {
        const LOG2E: f32 = core::f32::consts::LOG2_E;
        // ln 2 split so that k · LN2_HI is exact for |k| < 2^9.
        const LN2_HI: f32 = f32::from_bits(0x3f31_7200); // 6.93145751953125e-1
        const LN2_LO: f32 = f32::from_bits(0x35bf_be8e); // 1.42860677e-6
        // 1.5 · 2^23: adding it rounds to an integer held in the low mantissa bits.
        const SHIFTER: f32 = 12_582_912.0;
        let underflow = self < -87.0;
        let x = if underflow { -87.0 } else { self };
        let t = x * LOG2E + SHIFTER;
        let k = t - SHIFTER;
        let r = (x - k * LN2_HI) - k * LN2_LO;
        // eʳ = 1 + (r + r² Q(r)), Q(r) = Σ_{j=2}^{7} r^{j−2} / j! by Estrin's scheme: short
        // dependency chains, and the two leading terms added last so that the rounding of
        // Q hardly shows.
        let r2 = r * r;
        let r4 = r2 * r2;
        let a0 = 1.0 / 2.0 + r * (1.0 / 6.0);
        let a1 = 1.0 / 24.0 + r * (1.0 / 120.0);
        let a2 = 1.0 / 720.0 + r * (1.0 / 5_040.0);
        let q = (a0 + a1 * r2) + a2 * r4;
        let p = 1.0 + (r + r2 * q);
        // t's low bits hold k (two's complement); 2^k = ((k + 127) << 23) as bits.
        let bits = t
            .to_bits()
            .wrapping_sub(SHIFTER.to_bits())
            .wrapping_add(127)
            .wrapping_shl(23);
        let e = p * f32::from_bits(bits);
        if underflow { 0.0 } else { e }
    }
}

impl Real for f64 {
    #[inline(always)]
    fn exp_nonpositive(self) -> f64 {
        // 64 / ln 2.
        const INV_STEP: f64 = 92.332_482_616_893_66;
        // ln 2 / 64 split so that k · STEP_HI is exact for |k| < 2^16 (|x| ≤ 700).
        const STEP_HI: f64 = f64::from_bits(0x3f86_2e42_fefa_0000); // 1.08304246962234e-2
        const STEP_LO: f64 = f64::from_bits(0x3d1c_f79a_bc9e_3b3a); // 2.57280462232767e-14
        // 1.5 · 2^52: adding it rounds to an integer held in the low mantissa bits.
        const SHIFTER: f64 = 6_755_399_441_055_744.0;
        // 2^(j/64), j = 0 … 63, correctly rounded, as bits.
        #[rustfmt::skip]
        const EXP2_SIXTY_FOURTHS: [u64; 64] = [
            0x3ff0_0000_0000_0000, 0x3ff0_2c9a_3e77_8061, 0x3ff0_59b0_d315_8574, 0x3ff0_8745_1875_9bc8,
            0x3ff0_b558_6cf9_890f, 0x3ff0_e3ec_32d3_d1a2, 0x3ff1_1301_d012_5b51, 0x3ff1_429a_aea9_2de0,
            0x3ff1_72b8_3c7d_517b, 0x3ff1_a35b_eb6f_cb75, 0x3ff1_d487_3168_b9aa, 0x3ff2_063b_8862_8cd6,
            0x3ff2_387a_6e75_6238, 0x3ff2_6b45_65e2_7cdd, 0x3ff2_9e9d_f51f_dee1, 0x3ff2_d285_a6e4_030b,
            0x3ff3_06fe_0a31_b715, 0x3ff3_3c08_b264_16ff, 0x3ff3_71a7_373a_a9cb, 0x3ff3_a7db_34e5_9ff7,
            0x3ff3_dea6_4c12_3422, 0x3ff4_160a_21f7_2e2a, 0x3ff4_4e08_6061_892d, 0x3ff4_86a2_b5c1_3cd0,
            0x3ff4_bfda_d536_2a27, 0x3ff4_f9b2_769d_2ca7, 0x3ff5_342b_569d_4f82, 0x3ff5_6f47_36b5_27da,
            0x3ff5_ab07_dd48_5429, 0x3ff5_e76f_15ad_2148, 0x3ff6_247e_b03a_5585, 0x3ff6_6238_8255_2225,
            0x3ff6_a09e_667f_3bcd, 0x3ff6_dfb2_3c65_1a2f, 0x3ff7_1f75_e8ec_5f74, 0x3ff7_5feb_5642_67c9,
            0x3ff7_a114_73eb_0187, 0x3ff7_e2f3_36cf_4e62, 0x3ff8_2589_994c_ce13, 0x3ff8_68d9_9b44_92ed,
            0x3ff8_ace5_422a_a0db, 0x3ff8_f1ae_9915_7736, 0x3ff9_3737_b0cd_c5e5, 0x3ff9_7d82_9fde_4e50,
            0x3ff9_c491_82a3_f090, 0x3ffa_0c66_7b5d_e565, 0x3ffa_5503_b23e_255d, 0x3ffa_9e6b_5579_fdbf,
            0x3ffa_e89f_995a_d3ad, 0x3ffb_33a2_b84f_15fb, 0x3ffb_7f76_f2fb_5e47, 0x3ffb_cc1e_904b_c1d2,
            0x3ffc_199b_dd85_529c, 0x3ffc_67f1_2e57_d14b, 0x3ffc_b720_dcef_9069, 0x3ffd_072d_4a07_897c,
            0x3ffd_5818_dcfb_a487, 0x3ffd_a9e6_03db_3285, 0x3ffd_fc97_337b_9b5f, 0x3ffe_502e_e78b_3ff6,
            0x3ffe_a4af_a2a4_90da, 0x3ffe_fa1b_ee61_5a27, 0x3fff_5076_5b6e_4540, 0x3fff_a7c1_819e_90d8,
        ];
        let underflow = self < -700.0;
        let x = if underflow { -700.0 } else { self };
        // x = k ln2/64 + r, |r| ≤ ln2/128; k = 64 m + j, eˣ = 2^m · 2^(j/64) · eʳ.
        let t = x * INV_STEP + SHIFTER;
        let k = t - SHIFTER;
        let r = (x - k * STEP_HI) - k * STEP_LO;
        // eʳ − 1 by its Taylor polynomial of degree 5 (truncation below 4e-17 relative).
        let r2 = r * r;
        let a = 1.0 / 2.0 + r * (1.0 / 6.0);
        let b = 1.0 / 24.0 + r * (1.0 / 120.0);
        let p = r + r2 * (a + r2 * b);
        // t's low bits hold k (two's complement): j = k mod 64, and m · 2^52 = the bits of
        // k shifted up by 46 with j cleared, added to the exponent field of 2^(j/64).
        let kb = t.to_bits().wrapping_sub(SHIFTER.to_bits());
        let scale = f64::from_bits(
            EXP2_SIXTY_FOURTHS[(kb & 63) as usize]
                .wrapping_add(kb.wrapping_shl(46) & 0xfff0_0000_0000_0000),
        );
        let e = scale + scale * p;
        if underflow { 0.0 } else { e }
    }
}

/// Convert an `f64` literal to the scalar type (exact for `f64`, rounded for `f32`).
#[inline(always)]
pub(crate) fn c<T: Real>(x: f64) -> T {
    nalgebra::convert(x)
}

//! The branch-free scalar kernels of the log-space passes: the batched exponential of
//! non-positive numbers and the logarithm of numbers at least 1, used by both the row-wise
//! passes ([`soft_passes`](super::soft_passes)) and the SIMD lane kernels
//! ([`lane_passes`](super::lane_passes)). A leaf: it imports neither of them.

const LN2_HI: f64 = f64::from_bits(0x3FE6_2E42_FEE0_0000);
const LN2_LO: f64 = f64::from_bits(0x3DEA_39EF_3579_3C76);
/// `1.5 · 2⁵²`: adding it rounds a number of magnitude below `2⁵¹` to an integer, which then
/// sits in the low bits of the sum's representation.
const ROUND: f64 = 6_755_399_441_055_744.0;
/// Below this the result is set to 0 (`e^{−708} ≈ 3.3·10⁻³⁰⁸` is the smallest normal range
/// the scaling by `2ⁿ` through the exponent bits can produce).
const EXP_UNDERFLOW: f64 = -708.0;

/// `x ← eˣ` for `x ≤ 0` in place, as one branch-free loop the compiler vectorises (two `f64`
/// lanes on plain x86-64), about 1.5× faster than a call to the library's `exp` per entry.
///
/// Cody–Waite reduction `x = n ln 2 + r`, `|r| ≤ ln 2 / 2` (`n` rounded with [`ROUND`], `ln 2`
/// split in a 32-bit head, so `n·LN2_HI` is exact, and a tail), the Taylor polynomial of `eʳ`
/// to degree 13 (truncation below `4·10⁻¹⁸` relative), and `2ⁿ` built from the exponent bits.
/// Relative error within about one ulp of `f64::exp` (unit test: `≤ 4·10⁻¹⁶`), exactly 1 at
/// 0, exactly 0 below [`EXP_UNDERFLOW`] (where `f64::exp` would return ≤ `3.3·10⁻³⁰⁸`).
/// Positive inputs are outside the contract; NaN gives an unspecified value (callers detect
/// non-finite inputs before).
#[inline(always)]
pub(crate) fn exp_nonpositive(xs: &mut [f64]) {
    for x in xs.iter_mut() {
        let v = *x;
        let xc = v.max(EXP_UNDERFLOW);
        let k = xc * std::f64::consts::LOG2_E + ROUND;
        let n = k - ROUND;
        let r = (xc - n * LN2_HI) - n * LN2_LO;
        let p = horner(
            r,
            &[
                1.0 / 6_227_020_800.0,
                1.0 / 479_001_600.0,
                1.0 / 39_916_800.0,
                1.0 / 3_628_800.0,
                1.0 / 362_880.0,
                1.0 / 40_320.0,
                1.0 / 5_040.0,
                1.0 / 720.0,
                1.0 / 120.0,
                1.0 / 24.0,
                1.0 / 6.0,
                0.5,
            ],
        );
        // e^r = 1 + (r + r² p): the small part summed first keeps the rounding at the end.
        let y = 1.0 + (p * r * r + r);
        // The low bits of k hold n (two's complement); n + 1023 in 1..=2046 is the exponent.
        let scale = f64::from_bits(k.to_bits().wrapping_add(1023) << 52);
        let e = y * scale;
        *x = if v < EXP_UNDERFLOW { 0.0 } else { e };
    }
}

/// `c₀xⁿ⁻¹ + c₁xⁿ⁻² + … + cₙ₋₁` by Horner's rule, highest coefficient first (a fixed-size
/// loop the compiler unrolls, so it vectorises inside the callers' element loops).
#[inline(always)]
fn horner<const N: usize>(x: f64, coefficients: &[f64; N]) -> f64 {
    coefficients[1..]
        .iter()
        .fold(coefficients[0], |p, &c| p * x + c)
}

/// `ln x` for finite `x ≥ 1` (the sum of a log-sum-exp after max subtraction), branch-free so
/// that a loop of them vectorises.
///
/// `x = 2ᵏ f` with `f ∈ [√½, √2)` (from the exponent bits, halving `f` above `√2`), then
/// `ln f = 2 atanh s = 2 Σ_j s^{2j+1}/(2j+1)` with `s = (f − 1)/(f + 1)`, `|s| ≤ 0.1716`; ten
/// terms leave a relative truncation error below `3·10⁻¹⁷`, and `f − 1` is exact (Sterbenz).
/// `ln x = k·ln 2 + ln f` with `ln 2` split in a head and a tail. Unit test: relative error
/// `≤ 4·10⁻¹⁶` against `f64::ln` on `[1, 10⁶]`, exactly 0 at 1. Inputs below 1, infinite or NaN
/// are outside the contract (unspecified value; callers detect non-finite sums through the
/// maxima).
#[inline(always)]
pub(crate) fn ln_at_least_one(x: f64) -> f64 {
    let bits = x.to_bits();
    let k = ((bits >> 52) & 0x7ff) as i64 - 1023;
    let f = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | 0x3ff0_0000_0000_0000);
    let high = f > std::f64::consts::SQRT_2;
    let f = if high { 0.5 * f } else { f };
    let k = (k + high as i64) as f64;
    let s = (f - 1.0) / (f + 1.0);
    let z = s * s;
    let r = horner(
        z,
        &[
            2.0 / 19.0,
            2.0 / 17.0,
            2.0 / 15.0,
            2.0 / 13.0,
            2.0 / 11.0,
            2.0 / 9.0,
            2.0 / 7.0,
            2.0 / 5.0,
            2.0 / 3.0,
        ],
    );
    // ln f = 2s + s·z·r, the small correction added to the leading term last.
    let ln_f = 2.0 * s + s * z * r;
    k * LN2_HI + (k * LN2_LO + ln_f)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The batched exponential against the standard library's `f64::exp` (an independent
    /// implementation, correctly rounded to within an ulp): relative error ≤ 4e-16 on a dense
    /// grid of [−708, 0] (cubically spaced, so dense near 0, plus a uniform grid of [−1, 0]),
    /// exactly 1 at 0 (and at −0), exactly 0 below the underflow threshold.
    #[test]
    fn batched_exp_matches_the_standard_library() {
        let n = 200_000;
        let mut xs: Vec<f64> = (0..=n)
            .map(|i| -708.0 * (i as f64 / n as f64).powi(3))
            .chain((0..=n).map(|i| -(i as f64) / n as f64))
            .chain([-1e-300, -5e-324, -0.5 * std::f64::consts::LN_2, -707.999])
            .collect();
        let reference: Vec<f64> = xs.iter().map(|x| x.exp()).collect();
        exp_nonpositive(&mut xs);
        let worst = xs
            .iter()
            .zip(&reference)
            .map(|(a, b)| ((a - b) / b).abs())
            .fold(0.0, f64::max);
        assert!(worst <= 4e-16, "max relative error {worst:e}");
        let mut edge = vec![0.0, -0.0, -708.0001, -745.2, -1e300, f64::NEG_INFINITY];
        exp_nonpositive(&mut edge);
        assert_eq!(edge, vec![1.0, 1.0, 0.0, 0.0, 0.0, 0.0]);
    }

    /// The branch-free logarithm against the standard library's `f64::ln` (an independent,
    /// correctly rounded implementation): relative error ≤ 4e-16 on a geometric grid of
    /// [1, 10⁶] and a uniform grid of [1, 4] (the range of a 4-action sum), exactly 0 at 1,
    /// exact at powers of two up to the rounding of `k·ln 2`.
    #[test]
    fn branch_free_ln_matches_the_standard_library() {
        let n = 200_000;
        let xs = (0..=n)
            .map(|i| 10f64.powf(6.0 * i as f64 / n as f64))
            .chain((0..=n).map(|i| 1.0 + 3.0 * i as f64 / n as f64))
            .chain([
                1.0 + f64::EPSILON,
                std::f64::consts::SQRT_2,
                2.0,
                1024.0,
                1e300,
            ]);
        let mut worst = 0.0f64;
        for x in xs {
            let (a, b) = (ln_at_least_one(x), x.ln());
            worst = worst.max(if b == 0.0 {
                a.abs()
            } else {
                ((a - b) / b).abs()
            });
        }
        assert!(worst <= 4e-16, "max relative error {worst:e}");
        assert_eq!(ln_at_least_one(1.0), 0.0);
    }
}

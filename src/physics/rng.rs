//! The counter-based random stream of the thermal noise: Philox4x32-10 (Salmon, Moraes, Dror & Shaw
//! 2011, "Parallel random numbers: as easy as 1, 2, 3"), a pure function of a 128-bit counter and
//! a 64-bit key, and Gaussians by Box-Muller on its raw words.
//!
//! The increment of pair `(i, j)` at step `n` is keyed by `(seed, n, min id, max id)`, so it does not
//! depend on the thread count, the neighbour order or the particles' memory slots. Both functions
//! are pinned by known-answer tests, so no dependency update can change results silently.

const M0: u32 = 0xD251_1F53;
const M1: u32 = 0xCD9E_8D57;
const W0: u32 = 0x9E37_79B9;
const W1: u32 = 0xBB67_AE85;

#[inline(always)]
fn mulhilo(a: u32, b: u32) -> (u32, u32) {
    let p = u64::from(a) * u64::from(b);
    ((p >> 32) as u32, p as u32)
}

/// Philox4x32 with 10 rounds: four pseudo-random words from a counter and a key.
#[inline]
pub fn philox4x32_10(counter: [u32; 4], key: [u32; 2]) -> [u32; 4] {
    let mut c = counter;
    let mut k = key;
    for round in 0..10 {
        if round > 0 {
            k[0] = k[0].wrapping_add(W0);
            k[1] = k[1].wrapping_add(W1);
        }
        let (hi0, lo0) = mulhilo(M0, c[0]);
        let (hi1, lo1) = mulhilo(M1, c[2]);
        c = [hi1 ^ c[1] ^ k[0], lo1, hi0 ^ c[3] ^ k[1], lo0];
    }
    c
}

/// A uniform number in (0, 1) from a word (never 0, so its logarithm is finite).
#[inline(always)]
fn open_unit(w: u32) -> f64 {
    (f64::from(w) + 0.5) / 4_294_967_296.0
}

/// Four independent standard normal numbers from four words (Box-Muller on two pairs).
#[inline]
pub fn gaussians(w: [u32; 4]) -> [f64; 4] {
    let pair = |a: u32, b: u32| {
        let r = (-2.0 * open_unit(a).ln()).sqrt();
        let t = std::f64::consts::TAU * open_unit(b);
        (r * t.cos(), r * t.sin())
    };
    let (g0, g1) = pair(w[0], w[1]);
    let (g2, g3) = pair(w[2], w[3]);
    [g0, g1, g2, g3]
}

/// The four standard normals of pair `(a, b)` at step `step` of the stream `seed`: symmetric in the
/// two ids (the caller gives `+` to the smaller id and `-` to the larger).
#[inline]
pub fn pair_gaussians(seed: u64, step: u64, a: u32, b: u32) -> [f64; 4] {
    let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
    let counter = [step as u32, (step >> 32) as u32, lo, hi];
    gaussians(philox4x32_10(counter, [seed as u32, (seed >> 32) as u32]))
}

/// The first two of [`pair_gaussians`] (one Box-Muller pair, half the work): what a 2D pair needs.
#[inline]
pub fn pair_gaussians_2(seed: u64, step: u64, a: u32, b: u32) -> [f64; 2] {
    let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
    let counter = [step as u32, (step >> 32) as u32, lo, hi];
    let w = philox4x32_10(counter, [seed as u32, (seed >> 32) as u32]);
    let r = (-2.0 * open_unit(w[0]).ln()).sqrt();
    let t = std::f64::consts::TAU * open_unit(w[1]);
    [r * t.cos(), r * t.sin()]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The known-answer vectors of the Random123 distribution (`kat_vectors`, philox4x32_10).
    #[test]
    fn philox_matches_the_known_answers() {
        assert_eq!(philox4x32_10([0, 0, 0, 0], [0, 0]), [0x6627_e8d5, 0xe169_c58d, 0xbc57_ac4c, 0x9b00_dbd8]);
        assert_eq!(philox4x32_10([u32::MAX; 4], [u32::MAX; 2]), [0x408f_276d, 0x41c8_3b0e, 0xa20b_c7c6, 0x6d54_51fd]);
        assert_eq!(
            philox4x32_10([0x243f_6a88, 0x85a3_08d3, 0x1319_8a2e, 0x0370_7344], [0xa409_3822, 0x299f_31d0]),
            [0xd16c_fe09, 0x94fd_cceb, 0x5001_e420, 0x2412_6ea1]
        );
    }

    /// Pins the Gaussians of one pair, so that a change of the transform shows up here.
    #[test]
    fn gaussians_are_pinned_and_symmetric_in_the_ids() {
        let g = pair_gaussians(42, 7, 3, 11);
        assert_eq!(g, pair_gaussians(42, 7, 11, 3));
        assert_ne!(g, pair_gaussians(43, 7, 3, 11));
        assert_ne!(g, pair_gaussians(42, 8, 3, 11));
        // To 1e-13: the words are exact; `ln`, `cos` and `sin` may differ in the last bit between
        // maths libraries, a changed transform by far more.
        let pinned = [-0.061235984203707385, -0.428687401909161, 0.9406831536693767, -0.12067672739632491];
        for (a, b) in g.iter().zip(pinned) {
            assert!((a - b).abs() < 1e-13, "{g:?}");
        }
    }

    #[test]
    fn the_2d_pair_is_the_first_half_of_the_four() {
        for k in 0..100u32 {
            let four = pair_gaussians(9, u64::from(k) << 20, k, 3 * k + 1);
            assert_eq!(pair_gaussians_2(9, u64::from(k) << 20, 3 * k + 1, k), [four[0], four[1]]);
        }
    }

    /// Moments of a million draws: mean 0, variance 1, excess kurtosis 0.
    #[test]
    fn gaussians_have_unit_variance_and_no_excess_kurtosis() {
        let (mut s1, mut s2, mut s4, mut n) = (0.0, 0.0, 0.0, 0.0);
        for k in 0..250_000u32 {
            for g in pair_gaussians(1, u64::from(k), k, k + 1) {
                s1 += g;
                s2 += g * g;
                s4 += g * g * g * g;
                n += 1.0;
            }
        }
        let (mean, var) = (s1 / n, s2 / n - (s1 / n).powi(2));
        let kurt = s4 / n / (var * var) - 3.0;
        assert!(mean.abs() < 5e-3 && (var - 1.0).abs() < 5e-3 && kurt.abs() < 2e-2, "{mean} {var} {kurt}");
    }
}

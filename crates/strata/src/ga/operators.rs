//! Variation operators: uniform initialisation, parent pairing, linear crossover with Gaussian
//! mutation (eq. (10)).

use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

/// A uniform draw in `[low, high]` (`low` when the interval is a point).
pub(crate) fn uniform(rng: &mut ChaCha8Rng, low: f64, high: f64) -> f64 {
    if high > low {
        low + (high - low) * rng.random::<f64>()
    } else {
        low
    }
}

/// Fisher–Yates shuffle of `order` (the parents' pairing for one generation).
pub(crate) fn shuffle(rng: &mut ChaCha8Rng, order: &mut [usize]) {
    for i in (1..order.len()).rev() {
        let j = rng.random_range(0..=i);
        order.swap(i, j);
    }
}

/// Eq. (10): `O1 = λ·P1 + (1−λ)·P2 + ξ1`, `O2 = λ·P2 + (1−λ)·P1 + ξ2`, `ξ1 ~ N(0, σ²)` and
/// `ξ2 ~ N(0, (f·σ)²)` per gene (`f = fine`, 1 in the chapter). Writes `o1` and, if given,
/// `o2`. The standard-normal draws do not depend on `f`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn crossover(
    rng: &mut ChaCha8Rng,
    lambda: f64,
    std_dev: &[f64],
    fine: f64,
    p1: &[f64],
    p2: &[f64],
    o1: &mut [f64],
    mut o2: Option<&mut [f64]>,
) {
    for g in 0..p1.len() {
        let xi1: f64 = rng.sample(StandardNormal);
        o1[g] = lambda * p1[g] + (1.0 - lambda) * p2[g] + std_dev[g] * xi1;
        if let Some(o2) = o2.as_deref_mut() {
            let xi2: f64 = rng.sample(StandardNormal);
            o2[g] = lambda * p2[g] + (1.0 - lambda) * p1[g] + std_dev[g] * fine * xi2;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn crossover_without_mutation_is_the_linear_blend() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let (mut o1, mut o2) = ([0.0], [0.0]);
        crossover(
            &mut rng,
            0.9,
            &[0.0],
            1.0,
            &[10.0],
            &[0.0],
            &mut o1,
            Some(&mut o2),
        );
        assert!((o1[0] - 9.0).abs() < 1e-12);
        assert!((o2[0] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn mutation_has_the_set_variance() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let n = 20_000;
        let sd = [5f64.sqrt()];
        let mut sum = 0.0;
        let mut sum2 = 0.0;
        let mut o = [0.0];
        for _ in 0..n {
            crossover(&mut rng, 0.5, &sd, 1.0, &[0.0], &[0.0], &mut o, None);
            sum += o[0];
            sum2 += o[0] * o[0];
        }
        let mean = sum / n as f64;
        let var = sum2 / n as f64 - mean * mean;
        // Standard error of a variance estimate ≈ σ²·√(2/n) ≈ 0.05; allow 4 of them.
        assert!((var - 5.0).abs() < 0.2, "variance {var}");
        assert!(mean.abs() < 0.07, "mean {mean}");
    }

    #[test]
    fn the_fine_factor_scales_the_second_offspring_only_and_draws_the_same_numbers() {
        let sd = [2.0];
        let run = |fine: f64| {
            let mut rng = ChaCha8Rng::seed_from_u64(11);
            let (mut o1, mut o2) = ([0.0], [0.0]);
            crossover(
                &mut rng,
                0.5,
                &sd,
                fine,
                &[1.0],
                &[3.0],
                &mut o1,
                Some(&mut o2),
            );
            (o1[0], o2[0], rng.random::<u64>())
        };
        let (a1, a2, next_a) = run(1.0);
        let (b1, b2, next_b) = run(0.1);
        assert_eq!(
            a1.to_bits(),
            b1.to_bits(),
            "the first offspring is unchanged"
        );
        assert_eq!(next_a, next_b, "the same draws are consumed");
        // o2 = blend + σ·ξ2: the deviation from the blend shrinks by f.
        let blend = 2.0;
        assert!(((b2 - blend) - 0.1 * (a2 - blend)).abs() < 1e-12);
    }

    #[test]
    fn uniform_stays_inside() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..1000 {
            let v = uniform(&mut rng, -5.0, 2.5);
            assert!((-5.0..=2.5).contains(&v));
        }
        assert!((uniform(&mut rng, 1.0, 1.0) - 1.0).abs() < 1e-15);
    }
}

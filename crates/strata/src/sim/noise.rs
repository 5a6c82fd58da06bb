//! Seeded Gaussian measurement noise.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// Zero-mean Gaussian noise added to each measured output, from a seeded ChaCha8 stream.
#[derive(Debug, Clone, PartialEq)]
pub struct MeasurementNoise {
    /// Standard deviation per output (0: noise-free).
    pub standard_deviation: Vec<f64>,
    /// Seed of the random stream.
    pub seed: u64,
}

pub(crate) struct NoiseSource {
    rng: ChaCha8Rng,
    normals: Vec<Option<Normal<f64>>>,
}

impl NoiseSource {
    pub(crate) fn new(noise: &MeasurementNoise) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(noise.seed),
            normals: noise
                .standard_deviation
                .iter()
                .map(|&s| (s > 0.0).then(|| Normal::new(0.0, s).ok()).flatten())
                .collect(),
        }
    }

    pub(crate) fn apply(&mut self, y: &mut [f64]) {
        for (yi, normal) in y.iter_mut().zip(&self.normals) {
            if let Some(n) = normal {
                *yi += n.sample(&mut self.rng);
            }
        }
    }
}

//! Settings of the genetic algorithm.

use serde::Deserialize;

use crate::error::ControlError;

/// Settings of the GA, with the chapter's values as defaults (SPEC A.4), as data: every field
/// optional in a file (`#[serde(default)]`), an unknown key refused.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GaSettings {
    /// Population size `M ≥ 2` (default 10).
    pub population: usize,
    /// Generations per control step, ≥ 1 (default 20).
    pub generations: usize,
    /// Linear-crossover coefficient `λ ∈ [0, 1]` of eq. (10) (default 0.9).
    pub crossover: f64,
    /// Variance `σ²` of the Gaussian mutation `ξ`, in squared input units, one value for all
    /// inputs or one per input (default `[5.0]`, the chapter's "variance is 5"). Not used when
    /// [`mutation_scale`](Self::mutation_scale) is set.
    pub mutation_variance: Vec<f64>,
    /// Mutation standard deviation relative to the input range, `σ_i = scale·(u_max,i −
    /// u_min,i)`, one value for all inputs or one per input; `None` (default): the variance
    /// form. A relative scale carries over between plants whose inputs have different units.
    pub mutation_scale: Option<Vec<f64>>,
    /// Factor `f ∈ (0, 1]` on the mutation of the second offspring of every pair
    /// (`ξ2 ~ N(0, (f·σ)²)`): with `f < 1` half of the offspring search finely around the
    /// blend of their parents, so that the last offset is removed once the coarse mutation
    /// has found the region (this project's extension of eq. (10)). Default 1: the chapter's
    /// one variance for all offspring, draw for draw.
    pub mutation_fine: f64,
    /// Seed the initial population with two individuals before the random ones: "hold"
    /// (every move Δu = 0) and the previous step's best plan shifted by one sample. Default
    /// `false` (the chapter's: every individual drawn uniformly, SPEC A.4 Step 1).
    pub warm_start: bool,
    /// Seed of the random stream (ChaCha8; default 0).
    pub seed: u64,
}

impl Default for GaSettings {
    fn default() -> Self {
        Self {
            population: 10,
            generations: 20,
            crossover: 0.9,
            mutation_variance: vec![5.0],
            mutation_scale: None,
            mutation_fine: 1.0,
            warm_start: false,
            seed: 0,
        }
    }
}

impl GaSettings {
    /// Every problem of these settings, in the order of the fields; `inputs` is the number of
    /// inputs the mutation variances refer to.
    pub fn problems(&self, inputs: usize) -> Vec<ControlError> {
        let mut problems = Vec::new();
        if self.population < 2 {
            problems.push(ControlError::invalid(
                "population",
                self.population.to_string(),
                "M ≥ 2 (crossover needs two parents)",
            ));
        }
        if self.generations == 0 {
            problems.push(ControlError::invalid(
                "generations",
                "0",
                "at least 1 generation",
            ));
        }
        if !(0.0..=1.0).contains(&self.crossover) {
            problems.push(ControlError::invalid(
                "crossover",
                self.crossover.to_string(),
                "λ in [0, 1]",
            ));
        }
        let n = self.mutation_variance.len();
        if n != 1 && n != inputs {
            problems.push(ControlError::invalid(
                "mutation_variance",
                format!("{n} values"),
                format!("one value or one per input ({inputs})"),
            ));
        }
        if let Some(v) = self
            .mutation_variance
            .iter()
            .find(|v| !(v.is_finite() && **v >= 0.0))
        {
            problems.push(ControlError::invalid(
                "mutation_variance",
                v.to_string(),
                "a finite variance σ² ≥ 0",
            ));
        }
        if !(self.mutation_fine > 0.0 && self.mutation_fine <= 1.0) {
            problems.push(ControlError::invalid(
                "mutation_fine",
                self.mutation_fine.to_string(),
                "a factor 0 < f ≤ 1 on the second offspring's mutation (1: off)",
            ));
        }
        if let Some(scale) = &self.mutation_scale {
            let n = scale.len();
            if n != 1 && n != inputs {
                problems.push(ControlError::invalid(
                    "mutation_scale",
                    format!("{n} values"),
                    format!("one value or one per input ({inputs})"),
                ));
            }
            if let Some(v) = scale.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
                problems.push(ControlError::invalid(
                    "mutation_scale",
                    v.to_string(),
                    "a finite scale > 0 (σ = scale·(u_max − u_min))",
                ));
            }
        }
        problems
    }

    /// Checks every field; `inputs` is the number of inputs the mutation variances refer to.
    /// The error holds every problem.
    pub fn validate(&self, inputs: usize) -> Result<(), ControlError> {
        ControlError::from_problems(self.problems(inputs))
    }

    /// Model predictions per step of one GA run: `M` initial individuals plus `M` offspring
    /// per generation ([`evaluations_per_run`](Self::evaluations_per_run)).
    pub fn work_estimate(&self) -> u64 {
        let m = u64::try_from(self.population).unwrap_or(u64::MAX);
        let g = u64::try_from(self.generations).unwrap_or(u64::MAX);
        m.saturating_mul(g.saturating_add(1))
    }

    /// Mutation standard deviation `σ` for input `i` whose bounds are `range = u_max − u_min`
    /// wide: `scale·range` with [`mutation_scale`](Self::mutation_scale), else
    /// [`mutation_std_dev`](Self::mutation_std_dev). An infinite range with a scale gives an
    /// infinite σ; the controllers reject it when they are built.
    pub fn mutation_std_dev_for_range(&self, i: usize, range: f64) -> f64 {
        match &self.mutation_scale {
            Some(scale) => {
                let s = if scale.len() == 1 { scale[0] } else { scale[i] };
                s * range
            }
            None => self.mutation_std_dev(i),
        }
    }

    /// Mutation standard deviation `σ` of the variance form for input `i`.
    pub fn mutation_std_dev(&self, i: usize) -> f64 {
        let v = if self.mutation_variance.len() == 1 {
            self.mutation_variance[0]
        } else {
            self.mutation_variance[i]
        };
        v.sqrt()
    }

    /// Fitness evaluations per run: `M` initial individuals plus `M` offspring per generation.
    pub fn evaluations_per_run(&self) -> usize {
        self.population * (1 + self.generations)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_chapters_and_valid() {
        let s = GaSettings::default();
        assert_eq!((s.population, s.generations), (10, 20));
        assert!((s.crossover - 0.9).abs() < 1e-15);
        assert!((s.mutation_std_dev(0) - 5f64.sqrt()).abs() < 1e-15);
        assert!(s.validate(1).is_ok());
        assert_eq!(s.evaluations_per_run(), 210);
    }

    #[test]
    fn bad_settings_name_the_field() {
        let cases: [(GaSettings, &str); 9] = [
            (
                GaSettings {
                    mutation_fine: 0.0,
                    ..Default::default()
                },
                "mutation_fine",
            ),
            (
                GaSettings {
                    mutation_fine: 1.5,
                    ..Default::default()
                },
                "mutation_fine",
            ),
            (
                GaSettings {
                    mutation_scale: Some(vec![0.0]),
                    ..Default::default()
                },
                "mutation_scale",
            ),
            (
                GaSettings {
                    mutation_scale: Some(vec![0.1, 0.1]),
                    ..Default::default()
                },
                "mutation_scale",
            ),
            (
                GaSettings {
                    population: 1,
                    ..Default::default()
                },
                "population",
            ),
            (
                GaSettings {
                    generations: 0,
                    ..Default::default()
                },
                "generations",
            ),
            (
                GaSettings {
                    crossover: 1.5,
                    ..Default::default()
                },
                "crossover",
            ),
            (
                GaSettings {
                    crossover: -0.1,
                    ..Default::default()
                },
                "crossover",
            ),
            (
                GaSettings {
                    mutation_variance: vec![-1.0],
                    ..Default::default()
                },
                "mutation_variance",
            ),
        ];
        for (s, field) in cases {
            match s.validate(1) {
                Err(ControlError::InvalidSetting { field: f, .. }) => assert_eq!(f, field),
                other => panic!("{field}: {other:?}"),
            }
        }
    }
}

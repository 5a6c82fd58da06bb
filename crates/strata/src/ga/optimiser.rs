//! One GA run (Steps 1–5 of SPEC A.4) over a [`GaProblem`].

use std::time::Instant;

use rand_chacha::ChaCha8Rng;

use super::operators::{crossover, shuffle, uniform};
use super::{GaSettings, Population};
use crate::problem::Interval;

/// What the GA optimises: a fitness to maximise over real vectors.
pub trait GaProblem {
    /// Interval from which gene `gene` of a new individual is drawn, given the genes already
    /// drawn for it (`drawn = genes[..gene]`); `None` when no feasible value exists.
    fn initial_interval(&self, gene: usize, drawn: &[f64]) -> Option<Interval>;
    /// Fitness of an individual, `None` when it is infeasible (the lethal penalty).
    fn fitness(&mut self, genes: &[f64]) -> Option<f64>;
    /// Fitness of `out.len()` individuals of `dim` genes stored one after the other in
    /// `genes`, `NEG_INFINITY` for an infeasible one. The default calls
    /// [`fitness`](Self::fitness) for each; an implementation may evaluate them together, but
    /// must give the same values.
    fn fitness_batch(&mut self, genes: &[f64], dim: usize, out: &mut [f64]) {
        for (b, slot) in out.iter_mut().enumerate() {
            *slot = self
                .fitness(&genes[b * dim..(b + 1) * dim])
                .unwrap_or(f64::NEG_INFINITY);
        }
    }
}

/// Result of one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaOutcome {
    /// Fitness of the best individual (`NEG_INFINITY` when none was feasible).
    pub fitness: f64,
    /// Whether a feasible individual was found.
    pub feasible: bool,
    /// Fitness evaluations made.
    pub evaluations: usize,
    /// Generations run.
    pub generations: usize,
    /// Whether the run stopped at its deadline before the last generation.
    pub out_of_time: bool,
}

/// The GA with its preallocated population; reuse one per problem size.
#[derive(Debug, Clone)]
pub struct GeneticOptimiser {
    settings: GaSettings,
    population: Population,
    pairing: Vec<usize>,
}

impl GeneticOptimiser {
    /// A GA with these settings (validate them first with [`GaSettings::validate`]).
    pub fn new(settings: GaSettings) -> Self {
        Self {
            settings,
            population: Population::default(),
            pairing: Vec::new(),
        }
    }

    /// The settings.
    pub fn settings(&self) -> &GaSettings {
        &self.settings
    }

    /// The population after the last run (parents first, best in slot 0).
    pub fn population(&self) -> &Population {
        &self.population
    }

    /// Genes of the best individual of the last run.
    pub fn best(&self) -> &[f64] {
        self.population.individual(0)
    }

    /// Runs Steps 1–5 on `problem` with `dim` genes and mutation standard deviations `std_dev`
    /// (one per gene), drawing from `rng`.
    pub fn run<P: GaProblem + ?Sized>(
        &mut self,
        problem: &mut P,
        dim: usize,
        std_dev: &[f64],
        rng: &mut ChaCha8Rng,
    ) -> GaOutcome {
        self.run_until(problem, dim, std_dev, rng, None)
    }

    /// [`run`](Self::run) that stops after the generation in which `deadline` passes (the
    /// best individual so far is kept); `None`: no deadline.
    pub fn run_until<P: GaProblem + ?Sized>(
        &mut self,
        problem: &mut P,
        dim: usize,
        std_dev: &[f64],
        rng: &mut ChaCha8Rng,
        deadline: Option<Instant>,
    ) -> GaOutcome {
        self.run_seeded_until(problem, dim, std_dev, rng, deadline, &[])
    }

    /// [`run_until`](Self::run_until) whose initial population starts with the individuals
    /// in `seeds` (`dim` genes each, one after the other; at most `M` are used), the rest drawn
    /// uniformly as in Step 1. A seed outside the feasible set dies at its evaluation.
    pub fn run_seeded_until<P: GaProblem + ?Sized>(
        &mut self,
        problem: &mut P,
        dim: usize,
        std_dev: &[f64],
        rng: &mut ChaCha8Rng,
        deadline: Option<Instant>,
        seeds: &[f64],
    ) -> GaOutcome {
        let m = self.settings.population;
        let seeded = seeds.len().checked_div(dim).unwrap_or(0).min(m);
        let lambda = self.settings.crossover;
        let fine = self.settings.mutation_fine;
        let pop = &mut self.population;
        pop.reset(m, dim);
        let mut evaluations = 0;
        // Step 1: M individuals uniformly inside the feasible set (after the seeds).
        pop.genes[..seeded * dim].copy_from_slice(&seeds[..seeded * dim]);
        for s in seeded..m {
            let genes = &mut pop.genes[s * dim..(s + 1) * dim];
            for g in 0..dim {
                let Some(interval) = problem.initial_interval(g, &genes[..g]) else {
                    return GaOutcome {
                        fitness: f64::NEG_INFINITY,
                        feasible: false,
                        evaluations,
                        generations: 0,
                        out_of_time: false,
                    };
                };
                genes[g] = uniform(rng, interval.low, interval.high);
            }
        }
        evaluate_all(problem, &pop.genes[..m * dim], dim, &mut pop.fitness[..m]);
        evaluations += m;
        self.pairing.clear();
        self.pairing.extend(0..m);
        let mut generations = 0;
        let mut out_of_time = false;
        for _ in 0..self.settings.generations {
            if deadline.is_some_and(|d| Instant::now() >= d) {
                out_of_time = true;
                break;
            }
            generations += 1;
            // Step 2: M offspring by linear crossover and Gaussian mutation.
            shuffle(rng, &mut self.pairing);
            let (parents, offspring) = pop.genes.split_at_mut(m * dim);
            let parent = |s: usize| &parents[s * dim..(s + 1) * dim];
            let mut q = 0;
            while q + 1 < m {
                let (o1, rest) = offspring[q * dim..].split_at_mut(dim);
                crossover(
                    rng,
                    lambda,
                    std_dev,
                    fine,
                    parent(self.pairing[q]),
                    parent(self.pairing[q + 1]),
                    o1,
                    Some(&mut rest[..dim]),
                );
                q += 2;
            }
            if q < m {
                crossover(
                    rng,
                    lambda,
                    std_dev,
                    fine,
                    parent(self.pairing[q]),
                    parent(self.pairing[0]),
                    &mut offspring[q * dim..(q + 1) * dim],
                    None,
                );
            }
            // Step 3: evaluate; infeasible offspring die.
            evaluate_all(problem, &pop.genes[m * dim..], dim, &mut pop.fitness[m..]);
            evaluations += m;
            // Step 4: best M of 2M.
            pop.select_best();
        }
        let best = pop.fitness[0];
        GaOutcome {
            fitness: best,
            feasible: best > f64::NEG_INFINITY,
            evaluations,
            generations,
            out_of_time,
        }
    }
}

/// Evaluates a block of individuals; anything non-finite counts as dead.
fn evaluate_all<P: GaProblem + ?Sized>(
    problem: &mut P,
    genes: &[f64],
    dim: usize,
    out: &mut [f64],
) {
    problem.fitness_batch(genes, dim, out);
    for f in out.iter_mut() {
        if !f.is_finite() {
            *f = f64::NEG_INFINITY;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// Maximise `−(x − 3)²` on `[−5, 5]`, infeasible outside.
    struct Parabola;

    impl GaProblem for Parabola {
        fn initial_interval(&self, _: usize, _: &[f64]) -> Option<Interval> {
            Some(Interval {
                low: -5.0,
                high: 5.0,
            })
        }
        fn fitness(&mut self, genes: &[f64]) -> Option<f64> {
            let x = genes[0];
            (-5.0..=5.0).contains(&x).then(|| -(x - 3.0) * (x - 3.0))
        }
    }

    #[test]
    fn finds_the_maximum_and_counts_evaluations() {
        let mut ga = GeneticOptimiser::new(GaSettings::default());
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let out = ga.run(&mut Parabola, 1, &[5f64.sqrt()], &mut rng);
        assert!(out.feasible);
        assert_eq!(out.evaluations, 210);
        assert!((ga.best()[0] - 3.0).abs() < 0.05, "best {}", ga.best()[0]);
        // The population holds only feasible parents, sorted.
        let f = &ga.population().fitness[..10];
        assert!(f.windows(2).all(|w| w[0] >= w[1]));
        assert!(f.iter().all(|v| v.is_finite()));
    }

    #[test]
    fn odd_population_works_and_same_seed_is_bit_identical() {
        let settings = GaSettings {
            population: 5,
            ..Default::default()
        };
        let run = |seed| {
            let mut ga = GeneticOptimiser::new(settings.clone());
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            ga.run(&mut Parabola, 1, &[1.0], &mut rng);
            ga.best()[0].to_bits()
        };
        assert_eq!(run(4), run(4));
        assert_ne!(run(4), run(5));
    }

    struct Empty;
    impl GaProblem for Empty {
        fn initial_interval(&self, _: usize, _: &[f64]) -> Option<Interval> {
            None
        }
        fn fitness(&mut self, _: &[f64]) -> Option<f64> {
            None
        }
    }

    #[test]
    fn no_feasible_individual_is_reported() {
        let mut ga = GeneticOptimiser::new(GaSettings::default());
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let out = ga.run(&mut Empty, 1, &[1.0], &mut rng);
        assert!(!out.feasible);
    }

    #[test]
    fn a_seed_at_the_optimum_is_kept() {
        let mut ga = GeneticOptimiser::new(GaSettings::default());
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let out = ga.run_seeded_until(&mut Parabola, 1, &[1.0], &mut rng, None, &[3.0]);
        assert!(out.feasible);
        // Elitist selection keeps the seed's exact optimum.
        assert!(ga.best()[0].to_bits() == 3.0f64.to_bits());
        assert!(out.fitness.abs() < 1e-300);
    }
}

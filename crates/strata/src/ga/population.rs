//! The population: `2M` slots of genes and fitness, parents first.

/// `2M` individuals of `dim` genes: slots `0..M` hold the parents, `M..2M` the offspring.
/// Allocated once and reused (resized without reallocating when the size does not grow).
#[derive(Debug, Clone, Default)]
pub struct Population {
    /// Genes, `genes[s·dim + g]` is gene `g` of slot `s`.
    pub genes: Vec<f64>,
    /// Fitness per slot; `f64::NEG_INFINITY` marks a dead (infeasible) individual.
    pub fitness: Vec<f64>,
    /// Number of genes per individual.
    pub dim: usize,
    /// Parents `M`.
    pub size: usize,
    order: Vec<usize>,
    scratch: Vec<f64>,
    scratch_fitness: Vec<f64>,
}

impl Population {
    /// Prepares `2·size` slots of `dim` genes.
    pub fn reset(&mut self, size: usize, dim: usize) {
        self.size = size;
        self.dim = dim;
        self.genes.clear();
        self.genes.resize(2 * size * dim, 0.0);
        self.fitness.clear();
        self.fitness.resize(2 * size, f64::NEG_INFINITY);
        self.scratch.clear();
        self.scratch.resize(size * dim, 0.0);
        self.scratch_fitness.clear();
        self.scratch_fitness.resize(size, f64::NEG_INFINITY);
        self.order.clear();
        self.order.extend(0..2 * size);
    }

    /// Genes of slot `s`.
    pub fn individual(&self, s: usize) -> &[f64] {
        &self.genes[s * self.dim..(s + 1) * self.dim]
    }

    /// Step 4: keeps the best `M` of the `2M` in the parent slots, best first. Ties keep the
    /// earlier slot first (a stable sort), so the result depends on nothing but the values.
    pub fn select_best(&mut self) {
        // Insertion sort of the slot indices by fitness, best first: stable (equal values
        // keep slot order) and the fastest for the few dozen slots of a GA population.
        let fitness = &self.fitness;
        self.order.clear();
        for slot in 0..2 * self.size {
            let mut at = self.order.len();
            while at > 0
                && fitness[self.order[at - 1]]
                    .total_cmp(&fitness[slot])
                    .is_lt()
            {
                at -= 1;
            }
            self.order.insert(at, slot);
        }

        let dim = self.dim;
        for (rank, &slot) in self.order[..self.size].iter().enumerate() {
            self.scratch[rank * dim..(rank + 1) * dim]
                .copy_from_slice(&self.genes[slot * dim..(slot + 1) * dim]);
            self.scratch_fitness[rank] = self.fitness[slot];
        }
        self.genes[..self.size * dim].copy_from_slice(&self.scratch);
        self.fitness[..self.size].copy_from_slice(&self.scratch_fitness);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn select_best_keeps_the_best_half_sorted() {
        let mut p = Population::default();
        p.reset(2, 1);
        p.genes.copy_from_slice(&[1.0, 2.0, 3.0, 4.0]);
        p.fitness
            .copy_from_slice(&[0.1, f64::NEG_INFINITY, 0.7, 0.3]);
        p.select_best();
        assert!((p.genes[0] - 3.0).abs() < 1e-15);
        assert!((p.genes[1] - 4.0).abs() < 1e-15);
        assert!((p.fitness[0] - 0.7).abs() < 1e-15);
    }
}

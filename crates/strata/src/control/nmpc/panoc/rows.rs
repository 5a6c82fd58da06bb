//! The constraint rows `F1(z, σ) ∈ C` of PANOC's augmented Lagrangian: rates at each move's
//! first sample and output bounds (hard, or softened by one slack per output), scaled.

use crate::predict::PredictionDims;
use crate::problem::{Bounds, OutputLimit};

/// One row of `F1`.
#[derive(Debug, Clone, Copy)]
pub(super) enum Row {
    /// `z_{q,l} − z_{q−1,l}` (`z_{−1,l} = u_l(t−1)/s_l`).
    Rate { q: usize, l: usize },
    /// `(y_i(k) + d_i + sign·σ)/w_i` with `√ρ·σ` the decision `slack` (none for a hard bound).
    Output {
        k: usize,
        i: usize,
        slack: Option<(usize, f64)>,
    },
}

/// The constraint rows of `F1` and the set `C`.
#[derive(Debug, Clone)]
pub(super) struct Rows {
    pub(super) rows: Vec<Row>,
    pub(super) low: Vec<f64>,
    pub(super) high: Vec<f64>,
    /// `w_i` per output.
    pub(super) output_scales: Vec<f64>,
    /// `(ρ₁/√ρ, 1/√ρ)` per slack decision `√ρ·σ`, after the `cols` level decisions.
    pub(super) slacks: Vec<(f64, f64)>,
    /// The multipliers every solve starts from (a row's multiplier of the previous sample
    /// belongs to another instant).
    pub(super) zeros: Vec<f64>,
}

impl Rows {
    pub(super) fn new(
        d: PredictionDims,
        bounds: &Bounds,
        limits: &[OutputLimit],
        scales: &[f64],
    ) -> Self {
        let mut out = Self {
            rows: Vec::new(),
            low: Vec::new(),
            high: Vec::new(),
            output_scales: bounds
                .output
                .iter()
                .map(|b| {
                    let width = b.high - b.low;
                    let scale = if width.is_finite() {
                        width
                    } else {
                        [b.low, b.high]
                            .into_iter()
                            .filter(|v| v.is_finite())
                            .fold(0.0f64, |a, v| a.max(v.abs()))
                    };
                    scale.max(1.0)
                })
                .collect(),
            slacks: Vec::new(),
            zeros: Vec::new(),
        };
        for q in 0..d.moves {
            for (l, rate) in bounds.input_rate.iter().enumerate() {
                if !rate.is_unbounded() {
                    out.push(
                        Row::Rate { q, l },
                        rate.low / scales[l],
                        rate.high / scales[l],
                    );
                }
            }
        }
        for (i, b) in bounds.output.iter().enumerate() {
            if b.is_unbounded() {
                continue;
            }
            let w = out.output_scales[i];
            let slack = match limits.get(i).copied().unwrap_or_default() {
                OutputLimit::Hard => None,
                OutputLimit::Soft { quadratic, linear } => {
                    let root = quadratic.sqrt();
                    out.slacks.push((linear / root, 1.0 / root));
                    Some(d.cols() + out.slacks.len() - 1)
                }
            };
            for k in d.n1..=d.n2 {
                match slack {
                    None => out.push(Row::Output { k, i, slack: None }, b.low / w, b.high / w),
                    Some(s) => {
                        if b.high.is_finite() {
                            let row = Row::Output {
                                k,
                                i,
                                slack: Some((s, -1.0)),
                            };
                            out.push(row, f64::NEG_INFINITY, b.high / w);
                        }
                        if b.low.is_finite() {
                            let row = Row::Output {
                                k,
                                i,
                                slack: Some((s, 1.0)),
                            };
                            out.push(row, b.low / w, f64::INFINITY);
                        }
                    }
                }
            }
        }
        out.zeros = vec![0.0; out.rows.len()];
        out
    }

    fn push(&mut self, row: Row, low: f64, high: f64) {
        self.rows.push(row);
        self.low.push(low);
        self.high.push(high);
    }
}

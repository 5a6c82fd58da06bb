//! The merit function of the SQP line search: the tracking objective, the soft output bounds'
//! slack cost, and an exact ℓ1 penalty on hard output-bound violations.

use crate::problem::{Bounds, Horizon, OutputLimit, Tracking};

/// What the merit function reads besides the predicted outputs and the plan.
pub(crate) struct MeritTerms<'a> {
    pub tracking: &'a Tracking,
    pub horizon: &'a Horizon,
    pub bounds: &'a Bounds,
    pub limits: &'a [OutputLimit],
    pub reference: &'a [f64],
    pub offset: &'a [f64],
    pub previous: &'a [f64],
    /// A hard bound's violation counts beyond this (output units): the QP's feasibility
    /// tolerance. The QP treats a linearised row within it as met; counting what it leaves
    /// would make the merit rise along the QP's own step near an active bound.
    pub hard_tolerance: f64,
}

/// `(objective J, merit φ)` of a predicted horizon; `outputs` are the model's (the offset is
/// added here), `shifted` a scratch buffer of the same length. `penalty` is the ℓ1 weight μ of
/// the hard bounds (on violations beyond `hard_tolerance`); a soft bound costs `ρ·s² + ρ₁·s`
/// with `s` its largest violation over the horizon (the QP's one slack per output).
pub(crate) fn merit(
    terms: &MeritTerms<'_>,
    outputs: &[f64],
    plan: &[f64],
    shifted: &mut [f64],
    penalty: f64,
) -> (f64, f64) {
    let p = terms.reference.len();
    for (y, (o, v)) in shifted
        .iter_mut()
        .zip(outputs.iter().zip(terms.offset.iter().cycle()))
    {
        *y = o + v;
    }
    let j = terms.tracking.cost(
        terms.horizon,
        shifted,
        plan,
        terms.reference,
        terms.previous,
    );
    let mut phi = j;
    for (i, b) in terms.bounds.output.iter().enumerate() {
        if b.is_unbounded() {
            continue;
        }
        let mut largest: f64 = 0.0;
        let mut total = 0.0;
        for k in terms.horizon.first_sample..=terms.horizon.prediction {
            let y = shifted[(k - 1) * p + i];
            let violation = (b.low - y).max(y - b.high).max(0.0);
            largest = largest.max(violation);
            total += (violation - terms.hard_tolerance).max(0.0);
        }
        phi += match terms.limits.get(i).copied().unwrap_or_default() {
            OutputLimit::Hard => penalty * total,
            OutputLimit::Soft { quadratic, linear } => {
                quadratic * largest * largest + linear * largest
            }
        };
    }
    (j, phi)
}

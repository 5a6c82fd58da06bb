//! The parts of `report.md` written for a reader new to the project: the introduction, what
//! each experiment does and on which plant and controller, and the glossary of the priority
//! orders.

/// What one experiment does (two lines) and what it runs.
pub struct ExperimentGuide {
    /// The experiment id.
    pub id: &'static str,
    /// Two sentences: what is run and what is compared.
    pub description: &'static str,
    /// The plant(s).
    pub plant: &'static str,
    /// The controller(s).
    pub controller: &'static str,
}

/// One guide per registered experiment id.
pub const GUIDES: [ExperimentGuide; 22] = [
    ExperimentGuide {
        id: "cstr-model",
        description: "Solves the van de Vusse CSTR's steady states by Newton's method and compares them, its linearisation and its step responses with the study's test vectors. Checks the plant model before any controller uses it.",
        plant: "van de Vusse CSTR",
        controller: "none (open loop)",
    },
    ExperimentGuide {
        id: "two-tank-model",
        description: "Runs the two-tank plant at constant valve openings and compares the equilibrium levels with the relation y1 = (1 + (a/b)²)·y2. Checks the chapter's plant as decoded.",
        plant: "two-tank level process",
        controller: "none (constant input)",
    },
    ExperimentGuide {
        id: "robot-model",
        description: "Applies torque steps to the 1R-1P robot at rest and compares the first samples with the double-integrator formulas. Checks the robot model and its integration.",
        plant: "1R-1P robot arm",
        controller: "none (input steps)",
    },
    ExperimentGuide {
        id: "lexicographic-orders",
        description: "Runs the LMGA with the chapter's goal orders [A] and [B] at p = 20 and with a fourth goal. Compares the steady levels with Figs 6, 8, 11, 12 and 13.",
        plant: "two-tank level process",
        controller: "LMGA (GA, stair-like plan)",
    },
    ExperimentGuide {
        id: "lexicographic-horizon-one",
        description: "Runs the LMGA with prediction horizon p = 1 under both orders, with the printed update order of the model and the alternative one. Compares with Figs 5 and 7.",
        plant: "two-tank level process",
        controller: "LMGA",
    },
    ExperimentGuide {
        id: "lexicographic-unmeetable-mismatch",
        description: "Gives the LMGA a goal that cannot be met, then a model that differs from the plant. Compares with Figs 9 and 10 (the higher goals stay met).",
        plant: "two-tank level process",
        controller: "LMGA",
    },
    ExperimentGuide {
        id: "lexicographic-psmga",
        description: "Two setpoint goals: strictly ordered (LMGA, Figs 13, 14) and weighted in one level (PSMGA, Figs 15, 16). Compares the steady states the chapter prints.",
        plant: "two-tank level process",
        controller: "LMGA and PSMGA",
    },
    ExperimentGuide {
        id: "lexicographic-ga-vs-grid",
        description: "Solves every step of the p = 20 runs once by the GA and once by an exact grid over Δu(k). Measures how far the GA's answer is from the optimum.",
        plant: "two-tank level process",
        controller: "LMGA, GA against grid search",
    },
    ExperimentGuide {
        id: "lexicographic-exact",
        description: "Runs the chapter's figures with priority levels by the GA and by lexicographic EPSAC and NMPC, which solve each step's levels exactly. Measures how far the GA's steady state is from the lexicographic optimum, and checks that the two exact solvers agree.",
        plant: "two-tank level process",
        controller: "LMGA/PSMGA, lexicographic EPSAC and NMPC",
    },
    ExperimentGuide {
        id: "lexicographic-two-inputs",
        description: "Prioritised goals on the CSTR with two inputs: one vector individual, and input by input. Shows the method beyond the chapter's single-input plant.",
        plant: "van de Vusse CSTR",
        controller: "LMGA",
    },
    ExperimentGuide {
        id: "epsac-g-vectors",
        description: "Builds the EPSAC prediction matrix G of the CSTR from the LTI linearisation, the exact LTV sensitivities and perturbed simulations. Compares the step coefficients with the study.",
        plant: "van de Vusse CSTR",
        controller: "EPSAC prediction layer",
    },
    ExperimentGuide {
        id: "epsac-robot",
        description: "Nonlinear EPSAC moves the robot arm to φ = π/2, r = 0.8 m within its torque and position bounds. Checks settling and that no bound is violated.",
        plant: "1R-1P robot arm",
        controller: "EPSAC",
    },
    ExperimentGuide {
        id: "epsac-cstr-fig2",
        description: "The study's Fig. 2 scenario: reference changes, feed-temperature steps and a switch of the uncertain parameters. Checks c_B within 0.02 mol/l before every event.",
        plant: "van de Vusse CSTR",
        controller: "EPSAC (LTV)",
    },
    ExperimentGuide {
        id: "nmpc-robot",
        description: "Standard NMPC (single shooting, SQP with exact adjoint gradients) and EPSAC solve one robot problem. Checks equal closed-loop costs, and that EPSAC with exact sensitivities iterated to convergence gives NMPC's inputs.",
        plant: "1R-1P robot arm",
        controller: "NMPC and EPSAC",
    },
    ExperimentGuide {
        id: "nmpc-cstr-setpoint",
        description: "A c_B setpoint change solved by NMPC and EPSAC with a short and a long horizon. The long horizon has two local minima: checks which branch each controller takes and that NMPC takes the cheaper one.",
        plant: "van de Vusse CSTR",
        controller: "NMPC and EPSAC (LTV)",
    },
    ExperimentGuide {
        id: "nmpc-cstr-fig2",
        description: "The study's Fig. 2 scenario with Chen et al.'s NMPC settings (N2 = 200, Nu = 3, moves held for two samples). Checks c_B within 0.02 mol/l before every event and at steady state.",
        plant: "van de Vusse CSTR",
        controller: "NMPC",
    },
    ExperimentGuide {
        id: "ekf-cstr",
        description: "EPSAC and Chen et al.'s NMPC predicting from an extended Kalman filter's estimate (c_B, ϑ, ϑ_K measured with noise; c_A0 and k10 estimated as random walks) on the Fig. 2 scenario, and an unannounced feed-concentration step. Checks c_B within 0.02 mol/l before every event, the estimate within 0.01 mol/l, and ĉ_A0 converging to the plant's value.",
        plant: "van de Vusse CSTR",
        controller: "EPSAC (LTV) and NMPC, on the EKF",
    },
    ExperimentGuide {
        id: "ekf-cstr-campaign",
        description: "EPSAC on each of the 64 plants made of the \"+\"/\"−\" ends of Table 1's six uncertain parameters, with the EKF, EPSAC's own disturbance model and state feedback. Reports the fraction meeting 0.02 mol/l before every event, with the measured fractions as floors.",
        plant: "van de Vusse CSTR (64 parameter extremes)",
        controller: "EPSAC (LTV)",
    },
    ExperimentGuide {
        id: "ekf-cstr-campaign-nmpc",
        description: "The same 64-plant campaign with Chen et al.'s NMPC (N2 = 200, Nu = 3, moves held for two samples), on the EKF and with state feedback. Reports the fraction meeting 0.02 mol/l before every event, with the measured fractions as floors.",
        plant: "van de Vusse CSTR (64 parameter extremes)",
        controller: "NMPC",
    },
    ExperimentGuide {
        id: "equations-equivalence",
        description: "The CSTR and the two-tank plant written as equations in scenario files against the built-in plants: steady states, linearisation, step responses and whole closed loops.",
        plant: "van de Vusse CSTR, two tanks",
        controller: "EPSAC, LMGA",
    },
    ExperimentGuide {
        id: "unseen-plants",
        description: "Three plants from the literature that neither work uses, each with EPSAC and with the LMGA on settings that carry over (nothing tuned per plant). Checks settling within 2 % of the step, the bounds and that every step is solved.",
        plant: "Monod chemostat, quadruple tank, exothermic CSTR",
        controller: "EPSAC and LMGA (warm start, mutation_scale)",
    },
    ExperimentGuide {
        id: "scenarios-solved",
        description: "Runs every scenario file shipped under scenarios/ and counts the steps whose status is neither solved nor open. A shipped example must not fail silently.",
        plant: "all",
        controller: "all",
    },
];

/// The guide of experiment `id`.
pub fn guide(id: &str) -> Option<&'static ExperimentGuide> {
    GUIDES.iter().find(|g| g.id == id)
}

/// The introduction of the report.
pub const INTRODUCTION: &str = "\
## What this report is

strata reruns the experiments of two published works on nonlinear model predictive control
(NMPC) and compares every measured number with the published one:

- **A. Lexicographic multi-objective NMPC** (Zheng, Wu, Lin, He, *Model Predictive Control*,
  Sciyo 2010, ch. 9): goals such as \"level y1 between 40 and 60 %\" are ranked; a genetic
  algorithm (the **LMGA**; the **PSMGA** when a level weighs several goals) meets the higher
  goals first. Plant: a **two-tank** level process.
- **B. Standard NMPC versus nonlinear EPSAC** (Blet, Megías, Serrano, de Prada, IFAC 2002):
  **EPSAC** linearises the model along the predicted trajectory and solves a quadratic program
  per iteration. Plants: a **1R-1P robot arm** and the **van de Vusse CSTR**.

The project adds its own test set of **unseen plants** (a chemostat, the quadruple-tank process,
an exothermic CSTR) that neither work uses, to show what carries over. Where to read more:
`docs/problem.md` (how a scenario states the problem), `docs/goals-and-priorities.md` (goals,
priorities and the GA), `docs/epsac.md` (EPSAC), `docs/checks.md` (where every expected value
comes from), `docs/specification.md` (the decoded works).

Each section below is one experiment: what it runs, on which plant with which controller, a
table of checks, notes and figures.

## Glossary

- **Goal g_i**: a requirement on one signal over the prediction horizon — a range
  (`g1: y1 ∈ [40, 60] %`), a setpoint (`g3: y2 = 30 %`) or an extremum. Met when its objective
  J is 0 (fitness F = 1/(1 + J) = 1).
- **Priority order [A]**: g1 ≻ g2 ≻ g3 — keep tank 1 in its band first (y1 ∈ [40, 60] %),
  then tank 2 in its band (y2 ∈ [20, 40] %), then y2 = 30 % (the chapter, SPEC A).
- **Priority order [B]**: g2 ≻ g1 ≻ g3 — tank 2's band before tank 1's, then y2 = 30 %.
  The two orders give the same steady state but different transients (Figs 5–8).
- **p / N2**: prediction horizon in samples; **Nu**: control horizon (free moves per input);
  **β**: stair constant of the stair-like plan, u(k+j) = u(k+j−1) + β^j·Δu(k).
- **published / derived / chosen**: where an expected value comes from — printed in a work,
  computed from published equations, or a threshold chosen in this project.
";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_registered_experiment_has_a_guide() {
        for e in strata::catalogue::experiments() {
            let g = guide(e.id).unwrap_or_else(|| panic!("no guide for {}", e.id));
            assert!(!g.description.is_empty() && !g.plant.is_empty() && !g.controller.is_empty());
        }
        assert_eq!(GUIDES.len(), strata::catalogue::experiments().len());
    }
}

//! The lexicographic NMPC chapter's experiments (SPEC A.7, Figs 5-16), the GA-versus-grid
//! comparison and the two-input CSTR demonstration, each run from its scenario file under
//! `scenarios/`.

mod common;
mod exact;
mod grid;
mod horizon_one;
mod orders;
mod setpoints;
mod two_inputs;
mod unmeetable;

use super::Experiment;

/// Figs 6, 8, 11, 12, 13: the two priority orders at p = 20.
pub const ORDERS: Experiment = Experiment {
    id: "lexicographic-orders",
    title: "LMGA priority orders [A] and [B] at p = 20 (chapter Figs 6, 8, 11, 12, 13)",
    run: orders::run,
};

/// Figs 5, 7: p = 1 with the model as printed and with the alternative update order.
pub const HORIZON_ONE: Experiment = Experiment {
    id: "lexicographic-horizon-one",
    title: "LMGA at p = 1 (chapter Figs 5, 7): the printed model and the alternative update order",
    run: horizon_one::run,
};

/// Figs 9, 10: an unmeetable goal and model mismatch.
pub const UNMEETABLE: Experiment = Experiment {
    id: "lexicographic-unmeetable-mismatch",
    title: "LMGA with an unmeetable goal and with model mismatch (chapter Figs 9, 10)",
    run: unmeetable::run,
};

/// Figs 14-16: setpoint goals in order and in one weighted level (PSMGA).
pub const SETPOINTS: Experiment = Experiment {
    id: "lexicographic-psmga",
    title: "Two setpoint goals: lexicographic (Figs 13, 14) and partially stratified (PSMGA, Figs 15, 16)",
    run: setpoints::run,
};

/// The GA's combined fitness against a fine grid over Δu(k), orders [A] and [B].
pub const GA_VERSUS_GRID: Experiment = Experiment {
    id: "lexicographic-ga-vs-grid",
    title: "GA against an exact grid search over Δu(k), orders [A] and [B] at p = 20",
    run: grid::run,
};

/// Two inputs on the CSTR: equal priority and prioritised inputs (SPEC A.5).
pub const TWO_INPUTS: Experiment = Experiment {
    id: "lexicographic-two-inputs",
    title: "LMGA with two inputs on the CSTR: one vector individual, and input by input",
    run: two_inputs::run,
};

/// The figures with priority levels by the GA and by the exact EPSAC and NMPC.
pub const EXACT_LEVELS: Experiment = Experiment {
    id: "lexicographic-exact",
    title: "The GA against the exact lexicographic optimum: Figs 5, 6, 8, 9, 15 by LMGA/PSMGA, lexicographic EPSAC and lexicographic NMPC",
    run: exact::run,
};

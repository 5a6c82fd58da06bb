//! The benchmark problems: the shipped scenarios of the two works, each with the controllers
//! that solve it.

const FIG06: &str = include_str!("../../../../scenarios/two_tank/fig06.toml");
const FIG15: &str = include_str!("../../../../scenarios/two_tank/fig15.toml");
const ROBOT_EPSAC: &str = include_str!("../../../../scenarios/robot/epsac_setpoint.toml");
const ROBOT_NMPC: &str = include_str!("../../../../scenarios/robot/nmpc_setpoint.toml");
const CSTR_N20: &str = include_str!("../../../../scenarios/cstr/nmpc_setpoint_n20.toml");
const CSTR_N200: &str = include_str!("../../../../scenarios/cstr/nmpc_setpoint_n200.toml");
const CSTR_LEVELS: &str =
    include_str!("../../../../scenarios/cstr/lmga_two_inputs_prioritised.toml");

/// `text` (a file with a GA `[controller]` last but for its estimator) with that controller
/// replaced by the exact `kind` over the same plan; `estimator` is appended.
fn exact_levels(text: &str, kind: &str, estimator: &str) -> String {
    let head = text.split("[controller]").next().unwrap_or(text);
    format!("{head}[controller]\nkind = \"{kind}\"\n{estimator}")
}

/// One controller on one problem.
#[derive(Debug, Clone)]
pub struct BenchCase {
    /// `problem/controller`, e.g. `robot/nmpc`.
    pub id: String,
    /// The problem, e.g. `robot`.
    pub problem: String,
    /// What the problem is (horizons, settings).
    pub description: String,
    /// Where the scenario comes from, and how it was changed.
    pub source: String,
    /// The scenario text.
    pub text: String,
}

/// `text` with `[controller] kind = "nmpc"` replaced by `kind`.
fn with_kind(text: &str, kind: &str) -> String {
    text.replacen(
        "[controller]\nkind = \"nmpc\"",
        &format!("[controller]\nkind = \"{kind}\""),
        1,
    )
}

/// `text` with `setting` (a `key = value` line) added to its `[controller.nmpc]` table.
fn with_nmpc_setting(text: &str, setting: &str) -> String {
    text.replacen(
        "[controller.nmpc]\n",
        &format!("[controller.nmpc]\n{setting}\n"),
        1,
    )
}

/// The CSTR scenario `text` for `controller` (`epsac`, `nmpc`, `nmpc_forward`, `nmpc_panoc`,
/// `nmpc_rti`),
/// and the change made to the file, as `, key = value` (empty for `nmpc`, the file's own).
fn cstr_variant(text: &str, controller: &str) -> (String, &'static str) {
    match controller {
        "epsac" => (with_kind(text, "epsac"), ", kind = \"epsac\""),
        "nmpc_forward" => (
            with_nmpc_setting(text, "gradient = \"forward\""),
            ", gradient = \"forward\"",
        ),
        "nmpc_panoc" => (
            with_nmpc_setting(text, "nlp_solver = \"panoc\""),
            ", nlp_solver = \"panoc\"",
        ),
        "nmpc_rti" => (
            with_nmpc_setting(text, "nlp_solver = \"rti\""),
            ", nlp_solver = \"rti\"",
        ),
        _ => (text.to_string(), ""),
    }
}

fn case(
    problem: &str,
    controller: &str,
    description: &str,
    source: &str,
    text: String,
) -> BenchCase {
    BenchCase {
        id: format!("{problem}/{controller}"),
        problem: problem.into(),
        description: description.into(),
        source: source.into(),
        text,
    }
}

/// The benchmark problems with their controllers: the two-tank plant with LMGA (Fig. 6) and
/// PSMGA (Fig. 15) at the chapter's settings (M = 10, 20 generations); the robot with EPSAC
/// and NMPC (N2 = 10, Nu = 2, λ = 0.01); the CSTR setpoint change 1.09 → 0.8 with
/// (a) N2 = 20, Nu = 20 and (b) N2 = 200, Nu = 3, by EPSAC (LTV, iterated), NMPC (SQP, adjoint
/// and forward gradients), NMPC with the PANOC backend and NMPC's real-time iteration (also on
/// the robot). `quick` leaves out the PANOC run of
/// (b), the slowest case (about 8 s a closed loop). Priority levels solved exactly: Fig. 6 by
/// lexicographic EPSAC and NMPC over the GA's stair-like plan and predictions (the GA's
/// estimator), and the CSTR's three levels over two inputs by the LMGA as shipped and by
/// lexicographic NMPC over the same stair-like plan.
pub fn cases(quick: bool) -> Vec<BenchCase> {
    let ga_estimator = "\n[estimator]\nkind = \"one_step_compensation\"\n";
    let cstr_levels = "scenarios/cstr/lmga_two_inputs_prioritised.toml";
    let mut list = vec![
        case(
            "two_tank",
            "lmga",
            "two-tank Fig. 6, LMGA, M = 10, 20 generations, stair-like",
            "scenarios/two_tank/fig06.toml",
            FIG06.into(),
        ),
        case(
            "two_tank",
            "psmga",
            "two-tank Fig. 15, PSMGA, M = 10, 20 generations, stair-like",
            "scenarios/two_tank/fig15.toml",
            FIG15.into(),
        ),
        case(
            "two_tank",
            "epsac_levels",
            "two-tank Fig. 6, levels solved exactly by EPSAC, stair-like",
            "scenarios/two_tank/fig06.toml, kind = \"epsac\"",
            exact_levels(FIG06, "epsac", ga_estimator),
        ),
        case(
            "two_tank",
            "nmpc_levels",
            "two-tank Fig. 6, levels solved exactly by NMPC, stair-like",
            "scenarios/two_tank/fig06.toml, kind = \"nmpc\"",
            exact_levels(FIG06, "nmpc", ga_estimator),
        ),
        case(
            "cstr_levels",
            "lmga",
            "CSTR, 3 levels (θ band, c_B band, c_B setpoint), 2 inputs, LMGA by input, stair-like",
            cstr_levels,
            CSTR_LEVELS.into(),
        ),
        case(
            "cstr_levels",
            "nmpc_levels",
            "CSTR, 3 levels (θ band, c_B band, c_B setpoint), 2 inputs, exact NMPC, stair-like",
            &format!("{cstr_levels}, kind = \"nmpc\""),
            exact_levels(CSTR_LEVELS, "nmpc", ""),
        ),
        case(
            "robot",
            "epsac",
            "robot, N2 = 10, Nu = 2, λ = 0.01, 100 samples",
            "scenarios/robot/epsac_setpoint.toml",
            ROBOT_EPSAC.into(),
        ),
        case(
            "robot",
            "nmpc",
            "robot, N2 = 10, Nu = 2, λ = 0.01, 100 samples",
            "scenarios/robot/nmpc_setpoint.toml",
            ROBOT_NMPC.into(),
        ),
        case(
            "robot",
            "nmpc_rti",
            "robot, N2 = 10, Nu = 2, λ = 0.01, 100 samples, real-time iteration",
            "scenarios/robot/nmpc_setpoint.toml, nlp_solver = \"rti\"",
            format!("{ROBOT_NMPC}\n[controller.nmpc]\nnlp_solver = \"rti\"\n"),
        ),
    ];
    let n20 = "scenarios/cstr/nmpc_setpoint_n20.toml";
    let n200 = "scenarios/cstr/nmpc_setpoint_n200.toml";
    let problems = [
        ("cstr_n20", n20, CSTR_N20, (20, 20), true),
        ("cstr_n200", n200, CSTR_N200, (200, 3), !quick),
    ];
    for (problem, source, text, (n2, nu), with_panoc) in problems {
        let description = format!("CSTR c_B 1.09 → 0.8, N2 = {n2}, Nu = {nu}, λ = 0");
        for controller in ["epsac", "nmpc", "nmpc_forward", "nmpc_panoc", "nmpc_rti"] {
            if controller == "nmpc_panoc" && !with_panoc {
                continue;
            }
            let (variant, change) = cstr_variant(text, controller);
            list.push(case(
                problem,
                controller,
                &description,
                &format!("{source}{change}"),
                variant,
            ));
        }
    }
    list
}

/// One point of the per-step time against the prediction horizon.
#[derive(Debug, Clone)]
pub struct ScalingCase {
    /// The controller: `nmpc` (adjoint gradient), `nmpc_forward` or `epsac`.
    pub controller: String,
    /// Prediction horizon `N2`.
    pub prediction_horizon: usize,
    /// The scenario text.
    pub text: String,
}

/// Horizons of the scaling curve.
pub const SCALING_HORIZONS: [usize; 6] = [10, 20, 50, 100, 150, 200];

/// The CSTR setpoint change with Nu = 3 and `N2` from 10 to 200, over its first `samples`
/// samples (the setpoint change and its settling, where the solvers work), by NMPC with the
/// adjoint and the forward gradient and by EPSAC.
pub fn scaling_cases(samples: usize) -> Vec<ScalingCase> {
    let mut list = Vec::new();
    for controller in ["nmpc", "nmpc_forward", "epsac"] {
        for n2 in SCALING_HORIZONS {
            let text = CSTR_N200
                .replacen(
                    "prediction_horizon = 200 ",
                    &format!("prediction_horizon = {n2} "),
                    1,
                )
                .replacen(
                    "duration = 600.0 ",
                    &format!("duration = {}.0 ", 20 * samples),
                    1,
                );
            list.push(ScalingCase {
                controller: controller.into(),
                prediction_horizon: n2,
                text: cstr_variant(&text, controller).0,
            });
        }
    }
    list
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    #[test]
    fn every_case_builds_with_the_controller_its_id_names() {
        for c in cases(false).iter() {
            let built = Scenario::from_toml_str(&c.text, &c.id)
                .and_then(|s| s.build())
                .unwrap_or_else(|e| panic!("{}: {e}", c.id));
            let controller = built.controller.name().to_string();
            let kind = c.id.split('/').nth(1).unwrap_or_default();
            let expected = match kind {
                "nmpc" | "nmpc_forward" | "nmpc_levels" => "nmpc_sqp",
                "epsac_levels" => "epsac",
                "nmpc_panoc" => "nmpc_panoc",
                "nmpc_rti" => "nmpc_rti",
                other => other,
            };
            assert!(
                controller.starts_with(expected),
                "{}: controller {controller}",
                c.id
            );
        }
        for s in scaling_cases(3) {
            let built = Scenario::from_toml_str(&s.text, "scaling")
                .and_then(|s| s.build())
                .expect("builds");
            assert_eq!(built.simulation.steps(), 3);
            assert_eq!(
                built.problem.as_ref().map(|p| p.horizon.prediction),
                Some(s.prediction_horizon)
            );
        }
    }
}

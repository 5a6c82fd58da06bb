//! A scenario without `[model]` gives the controller an exact copy of the plant (its
//! parameters, substeps and integrator): the two step bit for bit alike. A model that differs
//! is written, and the built scenario says how it differs (`strata run` prints that line).

use strata::scenario::Scenario;

const LMGA_TWO_INPUTS: &str = include_str!("../../../scenarios/cstr/lmga_two_inputs.toml");

/// The shipped CSTR file (plant substeps 8, `[model]` with 4) without its `[model]` lines.
fn without_model(text: &str) -> String {
    let start = text.find("[model]").expect("a [model] section");
    let end = text[start..]
        .find("[initial]")
        .expect("[initial] after [model]")
        + start;
    format!("{}{}", &text[..start], &text[end..])
}

/// Whether the plant and the model of `text` make the same step, bit for bit, from `x`, `u`.
fn same_step(text: &str, x: &[f64], u: &[f64]) -> bool {
    let scenario = Scenario::from_toml_str(text, "t.toml").expect("a valid scenario");
    let built = scenario.plant().expect("a plant");
    let (p, m) = (built.plant.next_state(x, u), built.model.next_state(x, u));
    p.iter().zip(&m).all(|(a, b)| a.to_bits() == b.to_bits())
}

const CSTR_X: [f64; 4] = [2.14, 1.09, 114.2, 112.9];
const CSTR_U: [f64; 2] = [14.19, -1113.5];

#[test]
fn a_missing_model_is_an_exact_copy_of_the_plant() {
    let text = without_model(LMGA_TWO_INPUTS);
    assert!(!text.contains("[model]"));
    assert!(same_step(&text, &CSTR_X, &CSTR_U));
    let built = Scenario::from_toml_str(&text, "t.toml")
        .and_then(|s| s.build())
        .expect("builds");
    assert_eq!(built.model_difference, None);
    // The plant's parameters are copied as well.
    let perturbed = text.replace(
        "substeps = 8\n",
        "substeps = 8\n[plant.parameters]\nk10 = \"+\"\n",
    );
    assert!(same_step(&perturbed, &CSTR_X, &CSTR_U));
}

#[test]
fn a_written_model_that_differs_says_how() {
    // The shipped file writes its coarser model: 4 substeps against the plant's 8.
    assert!(!same_step(LMGA_TWO_INPUTS, &CSTR_X, &CSTR_U));
    let built = Scenario::from_toml_str(LMGA_TWO_INPUTS, "t.toml")
        .and_then(|s| s.build())
        .expect("builds");
    assert_eq!(
        built.model_difference.as_deref(),
        Some("substeps 4 (plant 8)")
    );
    let mismatch = LMGA_TWO_INPUTS.replace(
        "substeps = 4 ",
        "substeps = 8\nintegrator = \"euler\"\n[model.parameters]\nk10 = \"+\"\n#",
    );
    let built = Scenario::from_toml_str(&mismatch, "t.toml")
        .and_then(|s| s.build())
        .expect("builds");
    let difference = built.model_difference.expect("a difference");
    assert!(
        difference.starts_with("integrator euler (plant rk4), k10 "),
        "{difference}"
    );
    assert!(!difference.contains("substeps"), "{difference}");
}

#[test]
fn an_equation_plant_without_model_keeps_its_integrator_and_substeps() {
    let text = "name = \"t\"\nduration = 10.0\n[plant]\nkind = \"equations\"\nsample_time = 1.0\nsubsteps = 1\nintegrator = \"euler\"\nstates = [{ name = \"x\" }]\ninputs = [{ name = \"u\" }]\n[plant.der]\nx = \"-x*x + u\"\n[initial]\nstate = { x = 1.0 }\ninput = { u = 0.0 }\n[controller]\nkind = \"hold\"\n";
    assert!(same_step(text, &[1.0], &[0.5]));
    let built = Scenario::from_toml_str(text, "t.toml")
        .and_then(|s| s.build())
        .expect("builds");
    assert_eq!(built.model_difference, None);
    let coarse = text.replace("[initial]", "[model]\nsubsteps = 4\n[initial]");
    assert!(!same_step(&coarse, &[1.0], &[0.5]));
    let built = Scenario::from_toml_str(&coarse, "t.toml")
        .and_then(|s| s.build())
        .expect("builds");
    assert_eq!(
        built.model_difference.as_deref(),
        Some("substeps 4 (plant 1), integrator rk4 (plant euler)")
    );
}

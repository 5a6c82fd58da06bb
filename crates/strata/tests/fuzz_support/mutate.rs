//! The mutations of the scenario fuzzers, shared by the in-process fuzzer
//! (`crates/strata/tests/fuzz_scenarios.rs`) and the one that runs the binary
//! (`crates/strata-cli/tests/fuzz_binary.rs`): the shipped scenarios as TOML trees, and one
//! random change at a time.

use std::path::Path;

use rand::RngExt;
use rand_chacha::ChaCha8Rng;

/// The shipped scenarios (campaigns with `[sweep]` are many runs each and are left out).
pub fn shipped() -> Vec<(String, toml::Table)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let mut out = Vec::new();
    let mut dirs: Vec<_> = std::fs::read_dir(&root)
        .expect("scenarios/")
        .map(|e| e.expect("entry").path())
        .collect();
    dirs.sort();
    for dir in dirs {
        let mut files: Vec<_> = std::fs::read_dir(&dir)
            .expect("a directory")
            .map(|e| e.expect("entry").path())
            .filter(|p| p.extension().is_some_and(|e| e == "toml"))
            .collect();
        files.sort();
        for file in files {
            let text = std::fs::read_to_string(&file).expect("readable");
            let table: toml::Table = toml::from_str(&text).expect("a shipped file parses");
            if !table.contains_key("sweep") {
                out.push((file.display().to_string(), table));
            }
        }
    }
    assert!(out.len() >= 30, "{} scenarios", out.len());
    out
}

/// Every path to a value in the tree (keys and array indices).
#[derive(Debug, Clone)]
enum Step {
    Key(String),
    Index(usize),
}

fn paths(value: &toml::Value, here: &mut Vec<Step>, out: &mut Vec<Vec<Step>>) {
    out.push(here.clone());
    match value {
        toml::Value::Table(t) => {
            for (k, v) in t {
                here.push(Step::Key(k.clone()));
                paths(v, here, out);
                here.pop();
            }
        }
        toml::Value::Array(a) => {
            for (i, v) in a.iter().enumerate() {
                here.push(Step::Index(i));
                paths(v, here, out);
                here.pop();
            }
        }
        _ => {}
    }
}

fn at<'a>(value: &'a mut toml::Value, path: &[Step]) -> Option<&'a mut toml::Value> {
    let mut here = value;
    for step in path {
        here = match (step, here) {
            (Step::Key(k), toml::Value::Table(t)) => t.get_mut(k)?,
            (Step::Index(i), toml::Value::Array(a)) => a.get_mut(*i)?,
            _ => return None,
        };
    }
    Some(here)
}

const NUMBERS: [f64; 12] = [
    0.0,
    -1.0,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    1e308,
    -1e308,
    1e-310,
    0.5,
    1e9,
    -0.0,
    3.0,
];
const INTEGERS: [i64; 8] = [0, -1, 1, 2, i64::MAX, i64::MIN, 1_000_000_000, 100_001];
const STRINGS: [&str; 7] = ["", "x", "+", "-", "nominal", "nan", "y1"];

/// One random change somewhere in `root`.
pub fn mutate(root: &mut toml::Value, rng: &mut ChaCha8Rng) {
    let mut all = Vec::new();
    paths(root, &mut Vec::new(), &mut all);
    let path = &all[rng.random_range(0..all.len())];
    let Some(target) = at(root, path) else {
        return;
    };
    match target {
        toml::Value::Float(_) | toml::Value::Integer(_) => {
            *target = if rng.random::<bool>() {
                toml::Value::Float(NUMBERS[rng.random_range(0..NUMBERS.len())])
            } else {
                toml::Value::Integer(INTEGERS[rng.random_range(0..INTEGERS.len())])
            };
        }
        toml::Value::String(s) => match rng.random_range(0..3) {
            0 => *s = STRINGS[rng.random_range(0..STRINGS.len())].to_string(),
            1 => *target = toml::Value::Float(NUMBERS[rng.random_range(0..NUMBERS.len())]),
            _ => s.push_str("_x"),
        },
        toml::Value::Boolean(b) => *b = !*b,
        toml::Value::Array(a) => match rng.random_range(0..5) {
            0 if !a.is_empty() => {
                let i = rng.random_range(0..a.len());
                a.remove(i);
            }
            1 if !a.is_empty() => {
                let i = rng.random_range(0..a.len());
                let copy = a[i].clone();
                a.push(copy);
            }
            2 => a.clear(),
            3 => a.push(toml::Value::String("junk".into())),
            _ => *target = toml::Value::Integer(1),
        },
        toml::Value::Table(t) => {
            let keys: Vec<String> = t.keys().cloned().collect();
            match rng.random_range(0..4) {
                0 if !keys.is_empty() => {
                    let k = &keys[rng.random_range(0..keys.len())];
                    t.remove(k);
                }
                1 if !keys.is_empty() => {
                    let k = keys[rng.random_range(0..keys.len())].clone();
                    if let Some(v) = t.remove(&k) {
                        t.insert(format!("{k}s"), v);
                    }
                }
                2 if !keys.is_empty() => {
                    let k = keys[rng.random_range(0..keys.len())].clone();
                    let v = t[&k].clone();
                    t.insert(format!("{k}_copy"), v);
                }
                _ if !path.is_empty() => *target = toml::Value::Float(1.0),
                _ => {}
            }
        }
        toml::Value::Datetime(_) => *target = toml::Value::Integer(0),
    }
}

//! Bad scenario input never panics: a bounded, seeded fuzz of the scenario parser (random
//! mutations of the shipped scenarios and random text), plus the specific bad inputs of the
//! reliability issue, each with the key or line, the value and the allowed range.
use icepd::scenario::Scenario;
use icepd::sim::{self, Simulation};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use std::cell::RefCell;
use std::collections::HashSet;

const SEEDS: [&str; 3] = [
    include_str!("../../../scenarios/demo.toml"),
    include_str!("../../../scenarios/paper-5.1-level-ice.toml"),
    include_str!("../../../scenarios/paper-4.2-ice-16m.toml"),
];

/// Values that stress the parser and the validation: non-finite, zero, negative, huge, tiny,
/// of the wrong type, and just beyond documented limits.
const VALUES: &[&str] = &[
    "nan",
    "+nan",
    "-nan",
    "inf",
    "-inf",
    "+inf",
    "0",
    "0.0",
    "-0.0",
    "-1",
    "1",
    "2",
    "64",
    "65",
    "1e308",
    "-1e308",
    "1e-308",
    "5e-324",
    "1e9",
    "1e20",
    "9223372036854775807",
    "-9223372036854775808",
    "18446744073709551616",
    "0.5",
    "0.999",
    "6.0001",
    "\"x\"",
    "\"\"",
    "\"ship_bow\"",
    "\"cone\"",
    "\"sphere\"",
    "\"vertical_cylinder\"",
    "\"x+\"",
    "true",
    "false",
    "[]",
    "[1, 2]",
    "[\"x-\", \"x-\"]",
    "[nan]",
    "{}",
    "{ a = 1 }",
    "1979-05-27T07:32:00Z",
    "'''multi'''",
    "0x10",
    "1_000",
    "3.",
    ".5",
    "1e",
    "--1",
    "",
];

#[derive(Clone, Debug)]
enum Mutation {
    /// Replace the value of the k-th `key = value` line.
    Value(usize, usize),
    /// Replace the value by a random number.
    Number(usize, f64),
    DeleteLine(usize),
    DuplicateLine(usize),
    /// Insert a known key with a value after line k.
    InsertKey(usize, usize, usize),
    /// Overwrite, insert or delete a byte.
    SetByte(usize, u8),
    InsertByte(usize, u8),
    DeleteByte(usize),
    Truncate(usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let any_num = prop_oneof![
        any::<f64>(),
        (-1e6f64..1e6f64),
        (-10.0f64..10.0f64),
        any::<i64>().prop_map(|v| v as f64),
    ];
    prop_oneof![
        4 => (any::<usize>(), 0..VALUES.len()).prop_map(|(k, v)| Mutation::Value(k, v)),
        3 => (any::<usize>(), any_num).prop_map(|(k, v)| Mutation::Number(k, v)),
        1 => any::<usize>().prop_map(Mutation::DeleteLine),
        1 => any::<usize>().prop_map(Mutation::DuplicateLine),
        2 => (any::<usize>(), any::<usize>(), 0..VALUES.len())
            .prop_map(|(l, k, v)| Mutation::InsertKey(l, k, v)),
        1 => (any::<usize>(), any::<u8>()).prop_map(|(k, b)| Mutation::SetByte(k, b)),
        1 => (any::<usize>(), any::<u8>()).prop_map(|(k, b)| Mutation::InsertByte(k, b)),
        1 => any::<usize>().prop_map(Mutation::DeleteByte),
        1 => any::<usize>().prop_map(Mutation::Truncate),
    ]
}

/// Every key that a resolved scenario has, for insertions.
fn known_keys() -> Vec<String> {
    let s = Scenario::from_toml(SEEDS[0]).unwrap();
    let mut keys: Vec<String> = s
        .resolved_toml()
        .lines()
        .filter_map(|l| l.split_once(" = ").map(|(k, _)| k.trim().to_string()))
        .collect();
    keys.extend([
        "bogus_key".to_string(),
        "kind".into(),
        "speed_m_per_s".into(),
    ]);
    keys.sort();
    keys.dedup();
    keys
}

fn apply(text: &str, muts: &[Mutation], keys: &[String]) -> String {
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut bytes: Option<Vec<u8>> = None;
    for m in muts {
        // Byte-level mutations work on the joined text; line-level ones on lines.
        if let Some(b) = bytes.take() {
            lines = String::from_utf8_lossy(&b)
                .lines()
                .map(String::from)
                .collect();
        }
        let assignments: Vec<usize> = (0..lines.len())
            .filter(|&i| lines[i].contains('=') && !lines[i].trim_start().starts_with('#'))
            .collect();
        let set_value = |lines: &mut Vec<String>, k: usize, v: &str| {
            if assignments.is_empty() {
                return;
            }
            let i = assignments[k % assignments.len()];
            let key = lines[i].split('=').next().unwrap_or("").to_string();
            lines[i] = format!("{key}= {v}");
        };
        match m {
            Mutation::Value(k, v) => set_value(&mut lines, *k, VALUES[*v]),
            Mutation::Number(k, v) => set_value(&mut lines, *k, &format!("{v:?}")),
            Mutation::DeleteLine(k) if !lines.is_empty() => {
                let i = k % lines.len();
                lines.remove(i);
            }
            Mutation::DuplicateLine(k) if !lines.is_empty() => {
                let i = k % lines.len();
                let l = lines[i].clone();
                lines.insert(i, l);
            }
            Mutation::InsertKey(l, k, v) => {
                let i = l % (lines.len() + 1);
                lines.insert(i, format!("{} = {}", keys[k % keys.len()], VALUES[*v]));
            }
            Mutation::SetByte(k, _)
            | Mutation::InsertByte(k, _)
            | Mutation::DeleteByte(k)
            | Mutation::Truncate(k)
                if !lines.is_empty() =>
            {
                let mut t = lines.join("\n").into_bytes();
                let i = k % t.len().max(1);
                match m {
                    Mutation::SetByte(_, b) if !t.is_empty() => t[i] = *b,
                    Mutation::InsertByte(_, b) => t.insert(i.min(t.len()), *b),
                    Mutation::DeleteByte(_) if !t.is_empty() => {
                        t.remove(i);
                    }
                    Mutation::Truncate(_) => t.truncate(i),
                    _ => {}
                }
                bytes = Some(t);
            }
            _ => {}
        }
    }
    match bytes {
        Some(b) => String::from_utf8_lossy(&b).into_owned(),
        None => lines.join("\n"),
    }
}

/// The property: parsing returns Ok or a clean error; an accepted scenario of modest size also
/// builds (or is refused cleanly) and resolves without a panic.
fn check(text: &str, bad: &RefCell<HashSet<String>>, good: &RefCell<HashSet<String>>) {
    match Scenario::from_toml(text) {
        Err(e) => {
            let msg = e.to_string();
            assert!(!msg.trim().is_empty(), "empty error for {text:?}");
            if let Some(l) = e.line {
                assert!(
                    l >= 1 && l <= text.lines().count() + 1,
                    "line {l} for {text:?}"
                );
            }
            bad.borrow_mut().insert(text.to_string());
        }
        Ok(s) => {
            let mem = sim::memory_estimate(&s);
            if s.particle_count() <= 60_000 && s.structure_particle_estimate() <= 1e5 {
                match Simulation::new(&s) {
                    Ok(sim) => {
                        let r = sim.resolved();
                        assert!(
                            r.dt_s > 0.0 && r.memory_estimate_bytes == mem,
                            "dt {} memory {} vs {mem} for {text}",
                            r.dt_s,
                            r.memory_estimate_bytes
                        );
                        good.borrow_mut().insert(text.to_string());
                    }
                    Err(e) => {
                        assert!(!e.to_string().is_empty());
                        bad.borrow_mut().insert(text.to_string());
                    }
                }
            } else {
                good.borrow_mut().insert(text.to_string());
            }
        }
    }
}

fn runner(cases: u32) -> TestRunner {
    TestRunner::new_with_rng(
        Config {
            cases,
            failure_persistence: None,
            ..Config::default()
        },
        TestRng::deterministic_rng(RngAlgorithm::ChaCha),
    )
}

/// Cases of the mutation fuzz and of the random-text fuzz (the closing note quotes them).
const MUTATION_CASES: u32 = 6000;
const RANDOM_CASES: u32 = 2000;

#[test]
fn fuzzed_scenarios_never_panic() {
    let keys = known_keys();
    let bad = RefCell::new(HashSet::new());
    let good = RefCell::new(HashSet::new());
    let seeds: Vec<String> = SEEDS
        .iter()
        .map(|s| s.to_string())
        .chain(
            SEEDS
                .iter()
                .map(|s| Scenario::from_toml(s).unwrap().resolved_toml()),
        )
        .collect();
    let strategy = (0..seeds.len(), prop::collection::vec(mutation(), 1..5));
    runner(MUTATION_CASES)
        .run(&strategy, |(seed, muts)| {
            let text = apply(&seeds[seed], &muts, &keys);
            check(&text, &bad, &good);
            Ok(())
        })
        .unwrap();
    let mutated_bad = bad.borrow().len();
    // Random text: arbitrary strings, and lines of TOML-ish tokens.
    let token = prop_oneof![
        Just("[ice]".to_string()),
        Just("[run]".to_string()),
        Just("[structure]".to_string()),
        Just("[structure.shape]".to_string()),
        Just("=".to_string()),
        Just("\n".to_string()),
        prop::sample::select(keys.clone()),
        prop::sample::select(VALUES.iter().map(|v| v.to_string()).collect::<Vec<_>>()),
        "[a-z_\\[\\]=\" .0-9\n#{},+-]{0,12}",
    ];
    let random = prop_oneof![
        any::<String>(),
        prop::collection::vec(token, 0..40).prop_map(|t| t.join(" ")),
    ];
    runner(RANDOM_CASES)
        .run(&random, |text| {
            check(&text, &bad, &good);
            Ok(())
        })
        .unwrap();
    let (nb, ng) = (bad.borrow().len(), good.borrow().len());
    eprintln!(
        "scenario fuzz: {} cases ({MUTATION_CASES} mutations, {RANDOM_CASES} random texts): \
         {nb} distinct bad inputs refused cleanly ({mutated_bad} from mutations), {ng} distinct accepted",
        MUTATION_CASES + RANDOM_CASES
    );
    // The fuzz must really try bad inputs, and mutations must sometimes keep a scenario valid.
    assert!(nb > 4000, "only {nb} distinct bad inputs");
    assert!(ng > 50, "only {ng} distinct accepted inputs");
}

/// One demo scenario with a single value replaced.
fn demo_with(from: &str, to: &str) -> String {
    assert!(SEEDS[0].contains(from), "{from}");
    SEEDS[0].replacen(from, to, 1)
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).unwrap() + 1
}

#[test]
fn each_bad_value_is_named_with_its_line_value_and_range() {
    let cases: &[(&str, &str, &str, &str)] = &[
        // (replace, with, key in message, allowed-range text)
        (
            "thickness_m = 0.75",
            "thickness_m = nan",
            "ice.thickness_m",
            "finite number > 0",
        ),
        (
            "thickness_m = 0.75",
            "thickness_m = 0",
            "ice.thickness_m",
            "> 0",
        ),
        (
            "thickness_m = 0.75",
            "thickness_m = -0.75",
            "ice.thickness_m",
            "> 0",
        ),
        (
            "length_m = 10.0",
            "length_m = inf",
            "ice.length_m",
            "finite",
        ),
        ("\nlayers = 3", "\nlayers = 1", "ice.layers", "2..=64"),
        (
            "\nlayers = 3",
            "\nlayers = 3\nhorizon_ratio = 0.5",
            "ice.horizon_ratio",
            "must be in [1, 6]",
        ),
        (
            "start_gap_m = 0.1",
            "start_gap_m = -0.5",
            "structure.start_gap_m",
            "inside the ice",
        ),
        (
            "speed_kn = 3.0",
            "speed_kn = 0.0",
            "structure.speed_kn",
            "(0, 50) m/s",
        ),
        (
            "speed_kn = 3.0",
            "speed_kn = nan",
            "structure.speed_kn",
            "(0, 50) m/s",
        ),
        (
            "duration_s = 3.5",
            "duration_s = -inf",
            "run.duration_s",
            "> 0",
        ),
        (
            "density = 1035.0",
            "density = 900.0",
            "water.density",
            "float",
        ),
        (
            "draught_m = 2.5\nstem",
            "draught_m = 9.0\nstem",
            "structure.shape.draught_m",
            "draught_m <",
        ),
        (
            "[run]",
            "[run]\ncheckpoint_every_min = -1",
            "run.checkpoint_every_min",
            "≥ 0",
        ),
        ("[run]", "[run]\nsafety = 1.5", "run.safety", "(0, 1]"),
        // Units slips and values that cannot make a run (the CLI audit of session 25).
        (
            "\nlayers = 3",
            "\nlayers = 3\nyoungs_modulus_pa = 1.8",
            "ice.youngs_modulus_pa",
            "not GPa",
        ),
        (
            "gravity = 9.81",
            "gravity = 1e7",
            "water.gravity",
            "[0, 1000]",
        ),
        (
            "[run]",
            "[run]\nmean_window_start_s = 3.5",
            "run.mean_window_start_s",
            "[0, run.duration_s = 3.5)",
        ),
        (
            "[ship]\nlength_m = 50.0",
            "[ship]\nlength_m = 50.0\nflexural_strength_pa = 1.125",
            "ship.flexural_strength_pa",
            "not MPa",
        ),
        // Found by the fuzz: a subnormal contact radius made the stable step 0.
        (
            "[run]",
            "[contact]\nradius_factor = 5e-324\n\n[run]",
            "contact.radius_factor",
            "[0.1, 1.5]",
        ),
    ];
    for (from, to, key, allowed) in cases {
        let text = demo_with(from, to);
        let e = Scenario::from_toml(&text).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains(key) && msg.contains(allowed), "{to}: {msg}");
        let value = to.rsplit("= ").next().unwrap().split('\n').next().unwrap();
        // The message shows the value as a number is displayed (NaN, inf, 0 for 0.0).
        // Huge and tiny values in exponent form (5e-324, not 324 digits).
        let shown = value
            .parse::<f64>()
            .map_or(value.to_string(), |v| v.to_string());
        let shown = icepd::scenario::compact_number(&shown);
        assert!(msg.contains(&shown), "{to}: value {shown} missing in {msg}");
        let written = key.rsplit('.').next().unwrap();
        let expect_line = text
            .lines()
            .position(|l| l.trim_start().starts_with(written) && l.contains(value))
            .map(|i| i + 1);
        assert_eq!(e.line, expect_line, "{to}: {msg}");
    }
}

#[test]
fn syntax_and_type_errors_give_the_line_and_column() {
    let text = demo_with("\nlayers = 3", "\nlayers = = 3");
    let e = Scenario::from_toml(&text).unwrap_err();
    assert_eq!(e.line, Some(line_of(&text, "layers = = 3")), "{e}");
    assert!(
        e.to_string()
            .starts_with(&format!("line {}, column", e.line.unwrap())),
        "{e}"
    );
    let text = demo_with("\nlayers = 3", "\nlayers = \"three\"");
    let e = Scenario::from_toml(&text).unwrap_err();
    assert_eq!(e.line, Some(line_of(&text, "three")), "{e}");
    let text = demo_with("[run]", "[run]\nduraton_s = 3");
    let e = Scenario::from_toml(&text).unwrap_err();
    assert!(e.to_string().contains("duraton_s"), "{e}");
    assert_eq!(e.line, Some(line_of(&text, "duraton_s")), "{e}");
}

#[test]
fn huge_inputs_are_refused_before_anything_is_allocated() {
    // 10^12 particles: refused by the particle limit (u32 indices), in microseconds.
    let text =
        demo_with("length_m = 10.0", "length_m = 1e6").replace("width_m = 14.0", "width_m = 1e6");
    let e = Scenario::from_toml(&text).unwrap_err();
    assert!(e.to_string().contains("at most"), "{e}");
    // A structure of ~10^13 surface particles.
    let text = demo_with("breadth_m = 10.0\ndepth", "breadth_m = 1e7\ndepth");
    let e = Scenario::from_toml(&text);
    assert!(e.is_err(), "{e:?}");
}

//! A structure-aware fuzzer of the URDF reader (proptest, seeded): valid descriptions of random
//! chains and trees are mutated (elements dropped, duplicated or nested, attributes made
//! non-numeric, huge or NaN, references broken, cycles added), and the reader must return `Ok` or
//! `Err`, never panic; every robot it returns must have finite kinematics. `PROPTEST_CASES` sets
//! the cases per property (256 by default; a longer campaign: `PROPTEST_CASES=20000 cargo test
//! --release --test urdf_fuzz`).

use comoto_core::{Robot, UrdfOptions};
use nalgebra::Point3;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

/// A joint of a generated description.
#[derive(Debug, Clone)]
struct JointSpec {
    kind: &'static str,
    parent: usize,
    xyz: [f64; 3],
    rpy: [f64; 3],
    axis: [f64; 3],
    limits: (f64, f64, f64),
}

fn joint_spec(child: usize) -> impl Strategy<Value = JointSpec> {
    let kind = prop_oneof![Just("revolute"), Just("prismatic"), Just("continuous"), Just("fixed")];
    let coordinate = -1.0..1.0f64;
    // Mostly chains (an arm), sometimes branches (a tree whose end may be ambiguous).
    let parent = prop_oneof![4 => Just(child - 1), 1 => 0..child];
    (kind, parent, [coordinate.clone(), coordinate.clone(), coordinate.clone()], [-3.2..3.2f64, -3.2..3.2f64, -3.2..3.2f64],
     [coordinate.clone(), coordinate.clone(), coordinate], (-3.0..0.0f64, 0.0..3.0f64, 0.1..5.0f64))
        .prop_map(|(kind, parent, xyz, rpy, axis, limits)| JointSpec { kind, parent, xyz, rpy, axis, limits })
}

/// A valid description: links `l0..l{n}`, each joint hanging link `k + 1` below an earlier one.
fn description() -> impl Strategy<Value = String> {
    (1usize..7).prop_flat_map(|n| (1..=n).map(joint_spec).collect::<Vec<_>>()).prop_map(|joints| {
        let mut text = String::from("<robot name=\"fuzz\">");
        for k in 0..=joints.len() {
            let shape = match k % 3 {
                0 => "<box size=\"0.1 0.1 0.1\"/>",
                1 => "<cylinder radius=\"0.05\" length=\"0.2\"/>",
                _ => "<mesh filename=\"part.stl\"/>",
            };
            text += &format!("<link name=\"l{k}\"><collision><origin xyz=\"0 0 0.05\"/><geometry>{shape}</geometry></collision></link>");
        }
        for (k, j) in joints.iter().enumerate() {
            let [x, y, z] = j.xyz;
            let [r, p, w] = j.rpy;
            let [a, b, c] = j.axis;
            let (lo, hi, v) = j.limits;
            text += &format!(
                "<joint name=\"j{k}\" type=\"{}\"><parent link=\"l{}\"/><child link=\"l{}\"/><origin xyz=\"{x} {y} {z}\" rpy=\"{r} {p} {w}\"/>\
                 <axis xyz=\"{a} {b} {c}\"/><limit lower=\"{lo}\" upper=\"{hi}\" velocity=\"{v}\" effort=\"10\"/></joint>",
                j.kind, j.parent, k + 1
            );
        }
        text + "</robot>"
    })
}

/// Replacements of an attribute value that a careless reader would trip on.
const BAD_VALUES: [&str; 10] = ["nan", "inf", "-inf", "1e308", "-1e308", "1e400", "abc", "", "1 2", "0x10"];

/// A mutation of a description's text.
#[derive(Debug, Clone)]
enum Mutation {
    /// Replace the `k`-th number with a bad value.
    Value(usize, usize),
    /// Drop the `k`-th element (from its `<` to its matching `>`).
    Drop(usize),
    /// Duplicate the `k`-th element.
    Duplicate(usize),
    /// Point a parent or child reference at a link that does not exist, or at the root (a cycle).
    Reference(usize, bool),
    /// Nest the `k`-th element inside itself many times.
    Nest(usize, usize),
    /// Cut the text at the `k`-th byte.
    Truncate(usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (0..200usize, 0..BAD_VALUES.len()).prop_map(|(k, v)| Mutation::Value(k, v)),
        (0..60usize).prop_map(Mutation::Drop),
        (0..60usize).prop_map(Mutation::Duplicate),
        (0..12usize, any::<bool>()).prop_map(|(k, cycle)| Mutation::Reference(k, cycle)),
        (0..60usize, 1..40usize).prop_map(|(k, depth)| Mutation::Nest(k, depth)),
        (0..4000usize).prop_map(Mutation::Truncate),
    ]
}

/// Byte ranges of the elements (`<...>` tags) of `text`.
fn tags(text: &str) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut start = None;
    for (i, c) in text.char_indices() {
        match c {
            '<' => start = Some(i),
            '>' => {
                if let Some(s) = start.take() {
                    out.push((s, i + 1));
                }
            }
            _ => {}
        }
    }
    out
}

fn apply(text: &str, mutation: &Mutation) -> String {
    let tags = tags(text);
    let numbers: Vec<_> = text.match_indices(|c: char| c.is_ascii_digit()).map(|(i, _)| i).collect();
    let references: Vec<_> = text.match_indices("link=\"l").map(|(i, _)| i).collect();
    let pick = |k: usize| tags[k % tags.len()];
    // What is left of an earlier mutation may have nothing of the kind to mutate.
    let empty = match mutation {
        Mutation::Value(..) => numbers.is_empty(),
        Mutation::Reference(..) => references.is_empty(),
        Mutation::Truncate(_) => false,
        _ => tags.is_empty(),
    };
    if empty {
        return text.to_string();
    }
    match *mutation {
        Mutation::Value(k, v) => {
            let at = numbers[k % numbers.len()];
            let end = text[at..].find(|c: char| !(c.is_ascii_digit() || c == '.' || c == 'e' || c == '-')).map_or(text.len(), |e| at + e);
            format!("{}{}{}", &text[..at], BAD_VALUES[v], &text[end..])
        }
        Mutation::Drop(k) => {
            let (s, e) = pick(k);
            format!("{}{}", &text[..s], &text[e..])
        }
        Mutation::Duplicate(k) => {
            let (s, e) = pick(k);
            format!("{}{}{}", &text[..e], &text[s..e], &text[e..])
        }
        Mutation::Reference(k, cycle) => {
            let target = if cycle { "l0" } else { "nowhere" };
            let at = references[k % references.len()] + 6;
            let end = at + text[at..].find('"').unwrap_or(0);
            format!("{}{target}{}", &text[..at], &text[end..])
        }
        Mutation::Nest(k, depth) => {
            let (s, e) = pick(k);
            let tag = &text[s..e];
            format!("{}{}{}", &text[..s], tag.repeat(depth), &text[e..])
        }
        Mutation::Truncate(k) => text[..k.min(text.len())].to_string(),
    }
}

/// Reads `text`; a robot it returns must have finite kinematics and Jacobians at its limits and
/// in between.
fn check(text: &str) -> Result<(), TestCaseError> {
    let mut load_mesh = |_: &std::path::Path| -> Result<Vec<Point3<f64>>, String> {
        Ok(vec![Point3::new(0.0, 0.0, 0.0), Point3::new(0.1, 0.0, 0.0), Point3::new(0.0, 0.1, 0.0), Point3::new(0.0, 0.0, 0.1)])
    };
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| Robot::from_urdf_str(text, &UrdfOptions::default(), &mut load_mesh)));
    let Ok(result) = outcome else {
        return Err(TestCaseError::fail(format!("the reader panicked on:\n{text}")));
    };
    if let Ok(robot) = result {
        let (lower, upper): (Vec<f64>, Vec<f64>) = robot.joints().iter().map(|j| (j.lower.max(-10.0), j.upper.min(10.0))).unzip();
        for s in [0.0, 0.5, 1.0] {
            let q: Vec<f64> = lower.iter().zip(&upper).map(|(lo, hi)| lo + s * (hi - lo)).collect();
            let frames = robot.fk(&q).map_err(|e| TestCaseError::fail(format!("fk failed ({e}) on:\n{text}")))?;
            prop_assert!(frames.iter().all(|f| f.translation.vector.iter().chain(f.rotation.coords.iter()).all(|v| v.is_finite())),
                         "non-finite kinematics on:\n{text}");
            let jacobian = robot.jacobian(&q, robot.tip_link(), &Point3::origin()).map_err(|e| TestCaseError::fail(format!("jacobian failed ({e}) on:\n{text}")))?;
            prop_assert!(jacobian.iter().all(|v| v.is_finite()), "non-finite Jacobian on:\n{text}");
        }
    }
    Ok(())
}

fn runner() -> TestRunner {
    let cases = std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(256);
    TestRunner::new_with_rng(Config { cases, failure_persistence: None, ..Config::default() }, TestRng::from_seed(RngAlgorithm::ChaCha, &[7; 32]))
}

#[test]
fn valid_descriptions_load_with_finite_kinematics() {
    runner().run(&description(), |text| check(&text)).unwrap();
}

#[test]
fn mutated_descriptions_are_read_or_refused_never_a_panic() {
    runner().run(&(description(), proptest::collection::vec(mutation(), 1..4)), |(text, mutations)| {
        let text = mutations.iter().fold(text, |t, m| apply(&t, m));
        check(&text)
    }).unwrap();
}

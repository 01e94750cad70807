//! The `plant dyn-eval` command, run as a user would.

/// sffr14's degrees of freedom (the reference robot these tests fly).
const N: usize = 14;
use std::io::Write;
use std::process::{Command, Stdio};

fn plant() -> Command {
    Command::new(env!("CARGO_BIN_EXE_plant"))
}

fn run_stdin(input: &str) -> std::process::Output {
    let mut child =
        plant().arg("dyn-eval").stdin(Stdio::piped()).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    child.stdin.take().unwrap().write_all(input.as_bytes()).unwrap();
    child.wait_with_output().unwrap()
}

#[test]
fn evaluates_the_example_file() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/states.json");
    let out = plant().args(["dyn-eval", path]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let results = v["results"].as_array().unwrap();
    assert_eq!(results.len(), 2);
    let r0 = &results[0];
    assert_eq!(r0["H"].as_array().unwrap().len(), 14);
    assert_eq!(r0["H"][0][0].as_f64().unwrap(), 155.0);
    // At rest with no input nothing moves.
    assert!(r0["qdd"].as_array().unwrap().iter().all(|x| x.as_f64().unwrap().abs() < 1e-12));
    assert_eq!(r0["kinetic_energy"].as_f64().unwrap(), 0.0);
    // H qdd + bias = tau for the moving state.
    let r1 = &results[1];
    let h: Vec<Vec<f64>> = serde_json::from_value(r1["H"].clone()).unwrap();
    let b: Vec<f64> = serde_json::from_value(r1["bias"].clone()).unwrap();
    let a: Vec<f64> = serde_json::from_value(r1["qdd"].clone()).unwrap();
    let input: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let tau: Vec<f64> = serde_json::from_value(input["states"][1]["tau"].clone()).unwrap();
    for i in 0..N {
        let lhs: f64 = (0..N).map(|j| h[i][j] * a[j]).sum::<f64>() + b[i];
        assert!((lhs - tau[i]).abs() < 1e-9, "row {i}: {lhs} vs {}", tau[i]);
    }
}

#[test]
fn bad_input_is_a_clear_error_with_exit_2() {
    let cases = [
        ("not json", "input is not valid JSON"),
        (r#"{"states":[{"q":[1,2],"v":[],"tau":[]}]}"#, "state 0: 'q' has 2 numbers, expected 15"),
        (
            r#"{"states":[{"q":[0,0,0,0,0,0,2,0,0,0,0,0,0,0,0],"v":[0,0,0,0,0,0,0,0,0,0,0,0,0,0],"tau":[0,0,0,0,0,0,0,0,0,0,0,0,0,0]}]}"#,
            "state 0: quaternion q[3..7] has norm 2",
        ),
        (r#"{"states":[], "extra": 1}"#, "unknown field `extra`"),
    ];
    for (input, msg) in cases {
        let out = run_stdin(input);
        assert_eq!(out.status.code(), Some(2), "{input}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(msg), "{input}: {err}");
        assert!(!err.contains("panicked"));
    }
    let out = plant().args(["dyn-eval", "/nonexistent.json"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
}

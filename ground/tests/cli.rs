//! The `ground` binary as an operator runs it: bad input is one clear line
//! and exit code 2. (Its integration tests also make `cargo test` build the
//! binary that the workspace's cross-process tests start.)

use std::process::Command;

fn ground() -> Command {
    Command::new(env!("CARGO_BIN_EXE_ground"))
}

#[test]
fn bad_endpoints_and_files_are_exit_2_with_one_line() {
    let dir = std::env::temp_dir().join(format!("sffr-ground-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.mcap");
    std::fs::write(&bad, b"not an mcap file").unwrap();
    let rep = dir.join("r");
    let cases: [(&[&str], &str); 3] = [
        (&["report", bad.to_str().unwrap(), "--out", rep.to_str().unwrap()], "not a readable MCAP file"),
        (&["monitor", "--headless", "--zenoh", "udp/1.2.3.4:7447", "--config", concat!(env!("CARGO_MANIFEST_DIR"), "/../launch.toml")], "tcp/"),
        (&["bridge", "--listen", "nowhere", "--config", concat!(env!("CARGO_MANIFEST_DIR"), "/../launch.toml")], "tcp/"),
    ];
    for (args, msg) in cases {
        let out = ground().args(args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(msg) && err.trim_end().lines().count() == 1, "{args:?}: {err}");
    }
    let _ = std::fs::remove_dir_all(dir);
}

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
    const CFG: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../launch.toml");
    let missing = format!("link.ca_cert={}", dir.join("no-ca.pem").display());
    let cases: [(&[&str], &str); 8] = [
        (&["report", bad.to_str().unwrap(), "--out", rep.to_str().unwrap()], "not a readable MCAP file"),
        (&["monitor", "--headless", "--zenoh", "udp/1.2.3.4:7447", "--config", CFG], "tcp/"),
        (&["bridge", "--listen", "nowhere", "--config", CFG], "tcp/"),
        // Plain TCP off loopback without the opt-in; TLS without its files.
        (&["bridge", "--listen", "tcp/0.0.0.0:7447", "--config", CFG], "plain TCP on a non-loopback address"),
        (&["monitor", "--headless", "--zenoh", "tcp/192.0.2.1:7447", "--config", CFG], "link.allow_insecure = true"),
        (&["bridge", "--listen", "tls/127.0.0.1:7447", "--config", CFG], "needs [link] ca_cert, cert and key"),
        (
            &[
                "bridge",
                "--listen",
                "tls/127.0.0.1:7447",
                "--config",
                CFG,
                "--set",
                &missing,
                "--set",
                "link.cert=c.pem",
                "--set",
                "link.key=k.pem",
            ],
            "link.ca_cert =",
        ),
        // Telecommands never cross plain TCP unless the mission file says so.
        (
            &["command", "safe", "--zenoh", "tcp/127.0.0.1:7447", "--config", CFG],
            "telecommands cross only a mutual-TLS link",
        ),
    ];
    for (args, msg) in cases {
        let out = ground().args(args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(msg) && err.trim_end().lines().count() == 1, "{args:?}: {err}");
    }
    let _ = std::fs::remove_dir_all(dir);
}

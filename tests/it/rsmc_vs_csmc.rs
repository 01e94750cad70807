//! The paper's qualitative result as a regression check on short runs of
//! the in-process simulator: with every gain shared, RSMC spends far less
//! energy than CSMC in both estimator modes, and on the identified model
//! tracks at least as tightly.

use msgs::LaunchConfig;
/// sffr14's degrees of freedom (the reference robot these tests fly).
const N: usize = 14;
use sffr::sim::{run, SimOptions};
use std::path::Path;

fn summary(overrides: &[&str]) -> msgs::summary::Summary {
    let sets: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let cfg = LaunchConfig::from_toml("", "test", &sets).unwrap();
    run(&cfg, Path::new("."), SimOptions { timing: false, timeseries_every: 0, progress: false }).unwrap().summary
}

#[test]
fn rsmc_uses_less_energy_than_csmc_in_both_estimator_modes() {
    for est in ["rpem", "model"] {
        let e = format!("mission.estimator={est}");
        let c = summary(&["mission.duration_s=10", &e, "mission.controller=csmc"]);
        let r = summary(&["mission.duration_s=10", &e, "mission.controller=rsmc"]);
        assert!(!c.diverged && !r.diverged, "{est}");
        assert!(r.energy_j * 3.0 < c.energy_j, "{est}: RSMC {} J vs CSMC {} J", r.energy_j, c.energy_j);
        let tv_r: f64 = r.total_variation.iter().sum();
        let tv_c: f64 = c.total_variation.iter().sum();
        assert!(tv_r < tv_c, "{est}: chattering (total variation) RSMC {tv_r} vs CSMC {tv_c}");
        // ... and on the identified model tracks at least as tightly on
        // every output. On the explicit flight model it does not: the second
        // arm's joints (outputs 10-12) track worse (measured over these 10 s:
        // RSMC 5.4e-5, 4.9e-5, 6.8e-4 rad RMS vs CSMC 1.0e-5, 1.0e-5,
        // 5.0e-6), so there only a bound holds.
        for i in 0..N {
            let (rr, rc) = (r.tracking_rms[i], c.tracking_rms[i]);
            match est {
                "rpem" => assert!(rr <= rc, "{est}: output {} RMS RSMC {rr:e} vs CSMC {rc:e}", i + 1),
                _ => assert!(rr < 1e-3, "{est}: output {} RMS RSMC {rr:e}", i + 1),
            }
        }
    }
}

#[test]
fn rpem_rsmc_tracks_the_sine_on_every_output() {
    let s = summary(&["mission.scenario=sine", "mission.duration_s=10"]);
    let cfg = LaunchConfig::default();
    for i in 0..N {
        assert!(s.tracking_max[i] < 0.01 * cfg.sine.amplitude[i], "output {}: {}", i + 1, s.tracking_max[i]);
    }
}

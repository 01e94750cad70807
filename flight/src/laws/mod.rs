//! The control laws. Every law is one type behind [`ControlLaw`], in a file
//! of its own with its gains (a serde struct with documented defaults, read
//! from the mission file's `[laws.<name>]` table), registered by one line
//! in [`REGISTRY`]. `docs/design/adding-a-law.md` walks through adding one.
//!
//! What the laws share (the controller does it for every law): the sliding
//! distance `s = ė + λ⊙e` (paper Eq. 17), the switching gain K from the
//! MIMO sliding condition with the law's reaching gain η (Eqs. 21-27), and
//! the one-step input solve (rpem mode, Eq. 33) or the inversion through
//! the flight model (model mode, Eqs. 52-55). A law decides η(s), the
//! robust term w (the law asks the plant for ṡ = −w) and, in model mode,
//! the commanded output acceleration.
//!
//! * [`smc`]: `rsmc` (η regulated by the ERP, Eq. 30/31) and `csmc`
//!   (constant η0): w = K ⊙ sgn(s).
//! * [`boundary_layer`]: `bl-smc`, w = K ⊙ sat(s/Φ).
//! * [`super_twisting`]: `st-smc`, second-order sliding.
//! * [`computed_torque`]: `ctc-pd`, computed torque with PD on e.
//! * [`tanh_smc`]: `tanh-smc`, the minimal example law of the docs.

use crate::controller::Gains;
use msgs::config::{ControllerKind, LaunchConfig};
use reference::state::State;
use reference::types::{Desired, VecN};
use serde::de::DeserializeOwned;

pub mod boundary_layer;
pub mod computed_torque;
pub mod smc;
pub mod super_twisting;
pub mod tanh_smc;

/// One control law; its internal state ([`State`], none for most laws)
/// goes into the flight's warm-restart checkpoint.
pub trait ControlLaw: Send + State {
    /// The reaching gain η_i for sliding distance `s` (output units / s²):
    /// the conventional constant η0 unless the law regulates it.
    fn eta(&self, g: &Gains, i: usize, s: f64) -> f64 {
        let _ = s;
        g.eta0[i]
    }

    /// The robust term w for sliding distances `s` and switching gains `k`
    /// (output units / s²); may keep state, advanced by `period_s`.
    fn robust_term(&mut self, s: &VecN, k: &VecN, period_s: f64) -> VecN;

    /// Model mode: the commanded output acceleration (output units / s²).
    /// Default: q̈_des − λ⊙ė − w (the sliding-mode law through the model).
    fn output_acceleration(&mut self, g: &Gains, desired: &Desired, e: &VecN, ed: &VecN, w: &VecN) -> VecN {
        let _ = e;
        desired.qdd - g.lambda.component_mul(ed) - w
    }

    /// The outputs changed (release): forget any internal state.
    fn reset(&mut self) {}
}

/// Why a law could not be built from the mission file.
#[derive(Debug, thiserror::Error)]
pub enum LawError {
    #[error("laws.{law}: {message}")]
    Gains { law: &'static str, message: String },
}

/// A registered law: its name (from `mission.controller`), whether it
/// needs the flight model (no identified model), and its constructor.
pub struct LawEntry {
    pub kind: ControllerKind,
    pub model_based: bool,
    pub build: fn(&LaunchConfig) -> Result<Box<dyn ControlLaw>, LawError>,
}

/// Every law, one line each.
pub const REGISTRY: &[LawEntry] = &[
    LawEntry { kind: ControllerKind::Rsmc, model_based: false, build: smc::build_rsmc },
    LawEntry { kind: ControllerKind::Csmc, model_based: false, build: smc::build_csmc },
    LawEntry { kind: ControllerKind::BlSmc, model_based: false, build: boundary_layer::build },
    LawEntry { kind: ControllerKind::StSmc, model_based: false, build: super_twisting::build },
    LawEntry { kind: ControllerKind::CtcPd, model_based: true, build: computed_torque::build },
    LawEntry { kind: ControllerKind::TanhSmc, model_based: false, build: tanh_smc::build },
];

/// The registry entry of `kind`.
pub fn entry(kind: ControllerKind) -> &'static LawEntry {
    REGISTRY.iter().find(|e| e.kind == kind).expect("every mission.controller value is registered (tested)")
}

/// The law `mission.controller` names, with its gains.
pub fn build(cfg: &LaunchConfig) -> Result<Box<dyn ControlLaw>, LawError> {
    (entry(cfg.mission.controller).build)(cfg)
}

/// Build the law flown and every law whose `[laws.<name>]` table the
/// mission file gives: bad input is found at load time, before a mission
/// starts (a law's defaults may be sized for another robot).
pub fn check(cfg: &LaunchConfig) -> Result<(), LawError> {
    for e in REGISTRY {
        if e.kind == cfg.mission.controller || cfg.laws.contains_key(e.kind.name()) {
            (e.build)(cfg)?;
        }
    }
    Ok(())
}

/// The robot's outputs: `control.lambda` has one entry per output (its
/// length is checked against the robot at load, `LaunchConfig::check_sizes`).
pub fn outputs(cfg: &LaunchConfig) -> usize {
    cfg.control.lambda.len()
}

/// A law's gains: its `[laws.<name>]` table, or its defaults.
pub fn gains<T: DeserializeOwned + Default>(cfg: &LaunchConfig, kind: ControllerKind) -> Result<T, LawError> {
    match cfg.laws.get(kind.name()) {
        None => Ok(T::default()),
        Some(t) => toml::Value::Table(t.clone()).try_into().map_err(|e: toml::de::Error| LawError::Gains {
            law: kind.name(),
            message: e.message().trim().to_string(),
        }),
    }
}

/// `v` has one finite, positive (or, with `allow_zero`, non-negative)
/// entry per one of the `n` outputs, or one entry for them all.
pub fn check_per_output(law: &'static str, key: &str, v: &[f64], allow_zero: bool, n: usize) -> Result<VecN, LawError> {
    let bad = |message: String| LawError::Gains { law, message: format!("{key}: {message}") };
    if v.len() != n && v.len() != 1 {
        return Err(bad(format!("needs {n} entries (one per output) or one for all, got {}", v.len())));
    }
    if let Some(i) = v.iter().position(|&x| !x.is_finite() || x < 0.0 || (!allow_zero && x == 0.0)) {
        return Err(bad(format!("entry {} must be {}", i + 1, if allow_zero { "≥ 0" } else { "> 0" })));
    }
    Ok(if v.len() == n { VecN::from_column_slice(v) } else { VecN::from_element(n, v[0]) })
}

/// sgn(x), 0 at 0.
pub fn sgn(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

#[cfg(test)]
mod double_integrator {
    //! The laws on a double integrator with a known disturbance.
    use super::*;
    use reference::types::VecN;
    /// sffr14's degrees of freedom (the reference robot these tests fly).
    const N: usize = 14;

    #[test]
    fn ctc_pd_tracks_a_double_integrator_without_disturbance() {
        // ẍ = a (the computed-torque inversion is exact without disturbance).
        let (dt, w) = (1e-3, VecN::from_element(N, 2.0));
        let (mut x, mut xd) = (0.3, 0.0);
        let mut t: f64 = 0.0;
        let mut worst_tail = 0.0f64;
        while t < 12.0 {
            let (r, rd, rdd) = ((0.5 * t).sin(), 0.5 * (0.5 * t).cos(), -0.25 * (0.5 * t).sin());
            let a = computed_torque::ctc_pd_accel(
                &VecN::from_element(N, rdd),
                &VecN::from_element(N, x - r),
                &VecN::from_element(N, xd - rd),
                &w,
            )[0];
            x += dt * xd + 0.5 * dt * dt * a;
            xd += dt * a;
            t += dt;
            if t > 8.0 {
                worst_tail = worst_tail.max((x - (0.5 * t).sin()).abs());
            }
        }
        // e(t) ~ 0.3 (1 + ωt) e^{−ωt} ≈ 2e-6 at 8 s with ω = 2, plus the
        // O(dt) error of holding a over each 1 ms step: 3000× below e(0).
        assert!(worst_tail < 1e-4, "tracking error {worst_tail}");
    }

    /// Double integrator ẍ = u + d with a known disturbance d(t) and the
    /// sliding variable s = ẋ + λx: ṡ = u + d + λẋ. The law u = −λẋ − w
    /// (no knowledge of d) leaves ṡ = d − w. Returns (s, |Δw|) histories.
    fn run(law: &mut dyn ControlLaw, t_end: f64) -> (Vec<f64>, Vec<f64>) {
        let (dt, lam) = (1e-3, 1.0);
        let k = VecN::from_element(N, 0.5);
        let (mut x, mut xd) = (0.2, 0.0);
        let mut s_hist = Vec::new();
        let mut dw = Vec::new();
        let mut w_prev = 0.0;
        let mut t = 0.0;
        while t < t_end {
            let d = 0.1 * (2.0 * t).sin() + 0.05; // |ḋ| ≤ 0.2 ≤ L = 0.3
            let s = xd + lam * x;
            let w = law.robust_term(&VecN::from_element(N, s), &k, dt)[0];
            let u = -lam * xd - w;
            let xdd = u + d;
            x += dt * xd + 0.5 * dt * dt * xdd;
            xd += dt * xdd;
            s_hist.push(s);
            dw.push((w - w_prev).abs());
            w_prev = w;
            t += dt;
        }
        (s_hist, dw)
    }

    #[test]
    fn bl_smc_converges_into_its_boundary_layer_without_switching() {
        let (s, dw) = run(&mut boundary_layer::BoundaryLayer { phi: VecN::from_element(N, 0.01) }, 10.0);
        let tail = &s[8000..];
        assert!(tail.iter().all(|x| x.abs() < 0.01), "|s| max {}", tail.iter().fold(0.0f64, |a, x| a.max(x.abs())));
        // Inside the layer w is linear in s: no jumps of size 2K.
        assert!(dw[8000..].iter().all(|&d| d < 0.05), "max |Δw| {}", dw[8000..].iter().fold(0.0f64, |a, &x| a.max(x)));
    }

    #[test]
    fn st_smc_reaches_s_zero_in_finite_time_with_a_continuous_term() {
        let (s, dw) = run(
            &mut super_twisting::SuperTwisting::new(
                VecN::from_element(N, 1.5 * 0.3f64.sqrt()),
                VecN::from_element(N, 1.1 * 0.3),
            ),
            10.0,
        );
        // s from 0.2 to the sampling accuracy band O(T²)-O(T) within a few seconds.
        let reach = s.iter().position(|x| x.abs() < 1e-3).expect("s reaches its band");
        assert!(reach < 5000, "reached at {} ms", reach);
        let tail = &s[6000..];
        assert!(tail.iter().all(|x| x.abs() < 2e-3), "|s| max {}", tail.iter().fold(0.0f64, |a, x| a.max(x.abs())));
        // No sgn-rate chattering: w moves by far less than 2K per step.
        let max_dw = dw[6000..].iter().fold(0.0f64, |a, &x| a.max(x));
        assert!(max_dw < 0.1 * 2.0 * 0.5, "max |Δw| {max_dw}");
        // CSMC on the same plant switches by 2K every few steps.
        let (_, dw_c) = run(&mut smc::SlidingMode { regulated: false, band: None }, 10.0);
        assert!(dw_c[6000..].iter().filter(|&&d| d > 0.9).count() > 100);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_controller_is_registered_once() {
        for k in ControllerKind::ALL {
            assert_eq!(REGISTRY.iter().filter(|e| e.kind == *k).count(), 1, "{k}");
        }
    }

    #[test]
    fn the_mission_files_law_tables_are_the_defaults() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../launch.toml");
        let cfg = LaunchConfig::load(std::path::Path::new(path), &[]).unwrap();
        assert_eq!(
            gains::<boundary_layer::BoundaryLayerGains>(&cfg, ControllerKind::BlSmc).unwrap(),
            Default::default()
        );
        assert_eq!(
            gains::<super_twisting::SuperTwistingGains>(&cfg, ControllerKind::StSmc).unwrap(),
            Default::default()
        );
        assert_eq!(
            gains::<computed_torque::ComputedTorqueGains>(&cfg, ControllerKind::CtcPd).unwrap(),
            Default::default()
        );
        assert_eq!(gains::<tanh_smc::TanhGains>(&cfg, ControllerKind::TanhSmc).unwrap(), Default::default());
        assert_eq!(gains::<smc::RsmcGains>(&cfg, ControllerKind::Rsmc).unwrap(), Default::default());
        check(&cfg).unwrap();
    }

    #[test]
    fn bad_gains_name_the_law_table_and_key() {
        let cfg = LaunchConfig::from_toml("[laws.bl-smc]\nboundary_layer = [1.0, 2.0]\n", "m.toml", &[]).unwrap();
        let e = check(&cfg).unwrap_err().to_string();
        assert_eq!(e, "laws.bl-smc: boundary_layer: needs 14 entries (one per output) or one for all, got 2");
        let cfg = LaunchConfig::from_toml("[laws.st-smc]\nk3 = 1.0\n", "m.toml", &[]).unwrap();
        assert!(check(&cfg).unwrap_err().to_string().starts_with("laws.st-smc: unknown field `k3`"));
        let cfg = LaunchConfig::from_toml("[laws.rsmc]\nnoise_band_sigmas = -1.0\n", "m.toml", &[]).unwrap();
        assert_eq!(check(&cfg).unwrap_err().to_string(), "laws.rsmc: noise_band_sigmas: must be ≥ 0, got -1");
    }
}

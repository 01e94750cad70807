//! The settings grid: each law's robustness knob over a log grid, as
//! mission-file overrides.

use super::*;

/// The knob values (factors on each law's configured gains) of a sweep
/// with `points` per knob.
#[derive(Clone, Debug)]
pub struct Grid {
    /// η0 (CSMC, RSMC), Φ (boundary layer), L (super-twisting): 1e-2 … 1e1.
    pub gain: Vec<f64>,
    /// RSMC's s*_act: 1e-1 … 1e1.
    pub s_act: Vec<f64>,
    /// Computed torque's ω: 0.25 … 2.
    pub omega: Vec<f64>,
    /// RSMC-NB, RSMC with the noise band of this many σ̂
    /// (`laws.rsmc.noise_band_sigmas`), η0 swept at s*_act as configured;
    /// 0 leaves it out.
    pub noise_band_sigmas: f64,
}

/// `n` log-spaced values from `a` to `b` (`n` ≤ 1: the gains as configured).
pub(super) fn log_grid(a: f64, b: f64, n: usize) -> Vec<f64> {
    if n <= 1 {
        return vec![1.0];
    }
    (0..n).map(|k| a * (b / a).powf(k as f64 / (n - 1) as f64)).collect()
}

impl Grid {
    pub fn new(points: usize) -> Self {
        Self {
            gain: log_grid(1e-2, 1e1, points),
            s_act: log_grid(1e-1, 1e1, points.clamp(1, 3)),
            omega: log_grid(0.25, 2.0, points),
            noise_band_sigmas: 1.5,
        }
    }
}

/// One law at one knob setting.
#[derive(Clone, Debug, Serialize)]
pub struct Setting {
    /// The curve's name: a controller, or `rsmc-nb` (RSMC with its noise band).
    pub law: &'static str,
    /// `mission.controller`.
    pub controller: &'static str,
    /// The knob as written in tables, e.g. `η0 × 0.1`.
    pub knob: String,
    pub overrides: Vec<String>,
}

pub(super) fn list(v: &[f64]) -> String {
    format!("[{}]", v.iter().map(|x| format!("{x:.6e}")).collect::<Vec<_>>().join(","))
}

pub(super) fn scaled(v: &[f64], f: f64) -> String {
    list(&v.iter().map(|x| x * f).collect::<Vec<_>>())
}

pub(super) fn law_err(law: &'static str) -> impl Fn(flight::laws::LawError) -> ParetoError {
    move |e| ParetoError::Law { law, why: e.to_string() }
}

/// Every law's settings on the grid, from the gains of `cfg`.
pub fn settings(cfg: &LaunchConfig, grid: &Grid, laws: &[ControllerKind]) -> Result<Vec<Setting>, ParetoError> {
    let mut out = Vec::new();
    let c = &cfg.control;
    for &k in laws {
        let law = k.name();
        let set = |knob: String, o: Vec<String>| Setting { law, controller: law, knob, overrides: o };
        match k {
            ControllerKind::Rsmc => {
                for &g in &grid.s_act {
                    for &f in &grid.gain {
                        out.push(set(
                            format!("η0 × {f:.3}, s*_act × {g:.2}"),
                            vec![
                                format!("control.eta0={}", scaled(&c.eta0, f)),
                                format!("control.s_act={}", scaled(&c.s_act, g)),
                            ],
                        ));
                    }
                }
                if grid.noise_band_sigmas > 0.0 {
                    let n = grid.noise_band_sigmas;
                    for &f in &grid.gain {
                        out.push(Setting {
                            law: "rsmc-nb",
                            controller: law,
                            knob: format!("η0 × {f:.3}, band {n} σ̂"),
                            overrides: vec![
                                format!("control.eta0={}", scaled(&c.eta0, f)),
                                format!("laws.rsmc.noise_band_sigmas={n}"),
                            ],
                        });
                    }
                }
            }
            ControllerKind::Csmc => {
                for &f in &grid.gain {
                    out.push(set(format!("η0 × {f:.3}"), vec![format!("control.eta0={}", scaled(&c.eta0, f))]));
                }
            }
            ControllerKind::BlSmc => {
                let g: BoundaryLayerGains = gains(cfg, k).map_err(law_err(law))?;
                for &f in &grid.gain {
                    out.push(set(
                        format!("Φ × {f:.3}"),
                        vec![format!("laws.bl-smc.boundary_layer={}", scaled(&g.boundary_layer, f))],
                    ));
                }
            }
            ControllerKind::StSmc => {
                // k1 = 1.5 √L, k2 = 1.1 L: scaling L by f scales k1 by √f.
                let g: SuperTwistingGains = gains(cfg, k).map_err(law_err(law))?;
                for &f in &grid.gain {
                    out.push(set(
                        format!("L × {f:.3}"),
                        vec![
                            format!("laws.st-smc.k1={}", scaled(&g.k1, f.sqrt())),
                            format!("laws.st-smc.k2={}", scaled(&g.k2, f)),
                        ],
                    ));
                }
            }
            ControllerKind::CtcPd => {
                let g: ComputedTorqueGains = gains(cfg, k).map_err(law_err(law))?;
                for &f in &grid.omega {
                    out.push(set(format!("ω × {f:.3}"), vec![format!("laws.ctc-pd.omega={}", scaled(&g.omega, f))]));
                }
            }
            ControllerKind::TanhSmc => {}
        }
    }
    Ok(out)
}

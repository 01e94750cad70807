//! The paper's direct model (§5): RPEM general models from the applied
//! actuator outputs to the sliding distances, over the inputs declared
//! prominent for each output — either one multi-input model per output
//! ([`Structure::PerOutput`]) or one SISO model per prominent sub-system
//! (i, j) as the paper states them ([`Structure::PerPair`]). Gives the
//! one-step predictor split `ŝ(t+1) = ŝ0(t+1) + B̂1 u(t)`
//! (docs/design/reference.md §4.3) and the Table-1 statistics (per model).
//!
//! Each model is identified on the *increment* of its output,
//! `y_i(t) = Δs_i(t) − T Σ_{j ∉ prominent} B_ij u_j(t−1)`: the integrator
//! factor (1 − q⁻¹) of s is fixed and known rather than identified, and
//! the non-prominent inputs' known effect enters per step, so no
//! open-loop running sum (unbounded state) reaches the regressor and the
//! predictions do not depend on an absolute level. A per-pair model of
//! (i, j) also takes off the other prominent inputs' effect at their
//! pairs' current identified gains, so it sees input j alone.

use crate::rpem::{Orders, Rpem, RpemError};
use nalgebra::{DMatrix, DVector};
use reference::types::{MatN, VecN};

pub use msgs::config::ModelStructure as Structure;

/// Running mean and variance (Welford).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stats {
    pub n: u64,
    pub mean: f64,
    m2: f64,
}

impl Stats {
    pub fn push(&mut self, x: f64) {
        self.n += 1;
        let d = x - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (x - self.mean);
    }
    pub fn variance(&self) -> f64 {
        if self.n > 1 {
            self.m2 / (self.n - 1) as f64
        } else {
            0.0
        }
    }
}

/// RPEM settings shared by all outputs.
#[derive(Clone, Debug)]
pub struct DirectModelParams {
    pub orders: Orders,
    pub prominent: Vec<Vec<usize>>,
    /// Drift covariance per step, relative to each parameter's prior
    /// magnitude squared (the scale of P(0)).
    pub r1: f64,
    pub r2: f64,
    /// P(0), relative to each parameter's prior magnitude squared.
    pub p0: f64,
    /// Variance cap per parameter, × its P(0).
    pub p_cap: f64,
    pub variance_forgetting: f64,
    /// Control period T (s).
    pub period_s: f64,
    pub structure: Structure,
    /// P updated every k-th cycle ([`Rpem::with_covariance_every`]); 1: the paper.
    pub covariance_every: u32,
}

#[derive(Clone, Debug)]
pub struct DirectModel {
    pub params: DirectModelParams,
    /// The estimators: one per output (`per-output`, `models[i]` is output
    /// i's) or one per prominent pair (`per-pair`, outputs in order).
    pub models: Vec<Rpem>,
    /// Per model: its output i.
    pub output_of: Vec<usize>,
    /// Per model: its inputs (0-based).
    pub inputs_of: Vec<Vec<usize>>,
    /// Per model: one-step prediction error statistics (Table 1).
    pub stats: Vec<Stats>,
    /// Per output: tracked innovation variance (of its primary model).
    pub innovation_var: VecN,
    /// Per output: tracked lag-1 autocovariance of the same innovation
    /// (white sensor noise on s, differenced, shows as −σ²).
    pub innovation_cov1: VecN,
    e_last: VecN,
    /// T·B_ij of the non-prominent inputs (zero on prominent entries).
    pub coupling: MatN,
    /// Per output, its dominant input: the prominent input of largest prior
    /// gain (the one whose identified gain is worth comparing to the truth).
    pub dominant: Vec<usize>,
    /// Per output, the model whose free response gives ŝ0_i: the only one
    /// (`per-output`) or the dominant pair's (`per-pair`).
    pub primary: Vec<usize>,
    /// B̂1 of the last prediction (the prior's before the first): the
    /// other pairs' gains a per-pair model takes off its output, and the
    /// input gain the law solves with.
    b1_last: MatN,
    /// s(t) of the last cycle, for the increment.
    s_last: VecN,
    u_scratch: Vec<f64>,
    b1_scratch: Vec<f64>,
}

impl DirectModel {
    /// The prior of one output from the nominal input gain row `gain`
    /// (output acceleration per unit actuator output): the ultra-local
    /// model on the increment `Δ²s(t+1) = T·B Δu(t)` — A = (1 − q⁻¹),
    /// B_j = T·b_j (1 − q⁻¹) on y = Δs (na = 0: A = 1, B_j = T·b_j) — with
    /// C = D = F = 1. Returns θ(0), P(0) and the diagonal of R1, both in
    /// each parameter's own scale squared (its prior magnitude, or the
    /// largest input gain of the output for the other input coefficients,
    /// or 1 for the others).
    pub fn prior(p: &DirectModelParams, inputs: &[usize], gain: &[f64]) -> (DVector<f64>, DMatrix<f64>, DVector<f64>) {
        let o = p.orders;
        let n = o.n_params(inputs.len());
        let mut theta = DVector::zeros(n);
        let mut scale = DVector::from_element(n, 1.0);
        if o.na >= 1 {
            theta[0] = -1.0;
        }
        let bmax = inputs.iter().map(|&j| (p.period_s * gain[j]).abs()).fold(0.0, f64::max).max(1e-12);
        for (m, &j) in inputs.iter().enumerate() {
            let b = p.period_s * gain[j];
            let off = o.na + m * o.nb;
            theta[off] = b;
            if o.nb >= 2 && o.na >= 1 {
                theta[off + 1] = -b;
            }
            for k in 0..o.nb {
                scale[off + k] = bmax;
            }
        }
        let scale2 = DVector::from_fn(n, |k, _| theta[k].abs().max(scale[k]).powi(2));
        let p0 = DMatrix::from_diagonal(&(&scale2 * p.p0));
        (theta, p0, scale2 * p.r1)
    }

    /// The RPEMs of `params.structure` with their priors from the nominal
    /// gain `gain`.
    pub fn new(params: DirectModelParams, gain: &MatN) -> Result<Self, RpemError> {
        let (mut models, mut output_of, mut inputs_of) = (Vec::new(), Vec::new(), Vec::new());
        let n = gain.n();
        for i in 0..n {
            let row = VecN::from_fn(n, |j| gain[(i, j)]);
            let groups: Vec<Vec<usize>> = match params.structure {
                Structure::PerOutput => vec![params.prominent[i].clone()],
                Structure::PerPair => params.prominent[i].iter().map(|&j| vec![j]).collect(),
            };
            for inputs in groups {
                let (theta, p0, r1) = Self::prior(&params, &inputs, &row);
                models.push(
                    Rpem::new(params.orders, inputs.len(), theta, p0, r1, params.r2)?
                        .with_cap(params.p_cap)
                        .with_covariance_every(params.covariance_every),
                );
                output_of.push(i);
                inputs_of.push(inputs);
            }
        }
        let max_in = inputs_of.iter().map(Vec::len).max().unwrap_or(0);
        let coupling = Self::coupling_of(&params, gain);
        let dominant = (0..n).map(|i| Self::dominant_of(&params.prominent[i], gain, i)).collect();
        let mut me = Self {
            coupling,
            dominant,
            primary: vec![0; n],
            b1_last: gain * params.period_s,
            s_last: VecN::zeros(n),
            innovation_var: VecN::from_element(n, params.r2),
            innovation_cov1: VecN::zeros(n),
            e_last: VecN::zeros(n),
            stats: vec![Stats::default(); models.len()],
            models,
            output_of,
            inputs_of,
            params,
            u_scratch: vec![0.0; max_in],
            b1_scratch: vec![0.0; max_in],
        };
        for i in 0..n {
            me.primary[i] = me.primary_of(i);
        }
        Ok(me)
    }

    /// Output i's model that holds its dominant input.
    fn primary_of(&self, i: usize) -> usize {
        (0..self.models.len())
            .find(|&m| self.output_of[m] == i && self.inputs_of[m].contains(&self.dominant[i]))
            .expect("every output has a model")
    }

    fn dominant_of(inputs: &[usize], gain: &MatN, i: usize) -> usize {
        inputs.iter().copied().max_by(|&a, &b| gain[(i, a)].abs().total_cmp(&gain[(i, b)].abs())).unwrap_or(i)
    }

    fn coupling_of(params: &DirectModelParams, gain: &MatN) -> MatN {
        let mut c = gain * params.period_s;
        for (i, p) in params.prominent.iter().enumerate() {
            for &j in p {
                c[(i, j)] = 0.0;
            }
        }
        c
    }

    /// Replace the known couplings (non-prominent entries of T·`gain`),
    /// e.g. re-evaluated from the flight model at the current state.
    pub(crate) fn set_couplings(&mut self, gain: &MatN) {
        self.coupling = Self::coupling_of(&self.params, gain);
    }

    /// New priors for `outputs` (when they change meaning, e.g. the arms
    /// switching from joint angles to end-effector positions), restarting
    /// from the current `s` and last inputs `u`.
    pub(crate) fn reprior(&mut self, outputs: &[usize], gain: &MatN, s: &VecN, u: &VecN) {
        let coupling = Self::coupling_of(&self.params, gain);
        for &i in outputs {
            let row = VecN::from_fn(gain.n(), |j| gain[(i, j)]);
            for j in 0..gain.n() {
                self.coupling[(i, j)] = coupling[(i, j)];
            }
            self.dominant[i] = Self::dominant_of(&self.params.prominent[i], gain, i);
            for j in 0..gain.n() {
                self.b1_last[(i, j)] = gain[(i, j)] * self.params.period_s;
            }
            // The output restarts at rest in its new meaning: no increment.
            self.s_last[i] = s[i];
            for m in (0..self.models.len()).filter(|&m| self.output_of[m] == i) {
                let inputs = &self.inputs_of[m];
                let (theta, p0, _) = Self::prior(&self.params, inputs, &row);
                for (q, &j) in inputs.iter().enumerate() {
                    self.u_scratch[q] = u[j];
                }
                self.models[m].set_prior(&theta, &p0, 0.0, &self.u_scratch[..inputs.len()]);
            }
            self.primary[i] = self.primary_of(i);
            self.innovation_var[i] = self.params.r2;
            self.innovation_cov1[i] = 0.0;
            self.e_last[i] = 0.0;
        }
    }

    /// After a gap in the data (SAFE): every model's estimate kept, its
    /// histories restarted at rest from `s` under the inputs `u`; the next
    /// [`update`](Self::update) must be skipped (no increment across the gap).
    pub fn restart(&mut self, s: &VecN, u: &VecN) {
        for m in 0..self.models.len() {
            for (q, &j) in self.inputs_of[m].iter().enumerate() {
                self.u_scratch[q] = u[j];
            }
            let n = self.inputs_of[m].len();
            self.models[m].restart_history(0.0, &self.u_scratch[..n]);
        }
        self.s_last = *s;
        self.e_last.fill(0.0);
    }

    /// Feed `s(t)` and the inputs applied over the last period; updates
    /// every model and the statistics. Returns each output's prediction
    /// error (its primary model's).
    pub fn update(&mut self, s: &VecN, u_prev: &VecN, record: bool) -> VecN {
        let mut eps = s.zeros_like();
        let lam = self.params.variance_forgetting;
        let known = &self.coupling * u_prev;
        for m in 0..self.models.len() {
            let i = self.output_of[m];
            let inputs = &self.inputs_of[m];
            for (q, &j) in inputs.iter().enumerate() {
                self.u_scratch[q] = u_prev[j];
            }
            let mut y = s[i] - self.s_last[i] - known[i];
            // The output's other prominent inputs (per-pair models only).
            for &k in &self.params.prominent[i] {
                if !inputs.contains(&k) {
                    y -= self.b1_last[(i, k)] * u_prev[k];
                }
            }
            let e = self.models[m].update(y, &self.u_scratch[..inputs.len()]);
            if record {
                self.stats[m].push(e);
            }
            if self.primary[i] == m {
                eps[i] = e;
                self.innovation_var[i] = lam * self.innovation_var[i] + (1.0 - lam) * e * e;
                self.innovation_cov1[i] = lam * self.innovation_cov1[i] + (1.0 - lam) * e * self.e_last[i];
                self.e_last[i] = e;
            }
        }
        self.s_last = *s;
        eps
    }

    /// `ŝ0(t+1)` from the current models and `s(t)`; B̂1 then in
    /// [`DirectModel::b1`].
    pub fn predict(&mut self, s: &VecN) -> VecN {
        self.s_last = *s;
        let mut s0 = *s;
        let b1 = &mut self.b1_last;
        b1.copy_from(&self.coupling);
        for m in 0..self.models.len() {
            let i = self.output_of[m];
            let n_in = self.inputs_of[m].len();
            let y0 = self.models[m].predict(&mut self.b1_scratch[..n_in]);
            if self.primary[i] == m {
                s0[i] += y0;
            }
            for (q, &j) in self.inputs_of[m].iter().enumerate() {
                b1[(i, j)] = self.b1_scratch[q];
            }
        }
        s0
    }

    /// B̂1 of the last [`predict`](Self::predict) (the prior's before the first).
    pub fn b1(&self) -> &MatN {
        &self.b1_last
    }

    /// Output i's innovation variance less its differenced-sensor-noise
    /// part: white noise n on s makes Δs carry n(t) − n(t−1), variance 2σ²
    /// and lag-1 autocovariance −σ², so the rest is `var + 2·min(cov1, 0)`.
    pub(crate) fn model_error_var(&self, i: usize) -> f64 {
        (self.innovation_var[i] + 2.0 * self.innovation_cov1[i].min(0.0)).max(0.0)
    }

    /// Absolute bounds on each entry of `b1` (the last B̂1): `sigmas`·√P of
    /// an identified gain, `coupling_rel`·|entry| of a known coupling.
    pub(crate) fn gain_bounds(&self, b1: &MatN, sigmas: f64, coupling_rel: f64, out: &mut MatN) {
        *out = b1.abs() * coupling_rel;
        for (m, model) in self.models.iter().enumerate() {
            let i = self.output_of[m];
            for (q, &j) in self.inputs_of[m].iter().enumerate() {
                out[(i, j)] = sigmas * model.b1_variance(q).max(0.0).sqrt();
            }
        }
    }

    /// Updates that hit a variance cap, over all outputs.
    pub fn cap_events(&self) -> u64 {
        self.models.iter().map(|m| m.cap_events).sum()
    }

    /// Total resets to the prior after divergence, over all outputs.
    pub fn resets(&self) -> u64 {
        self.models.iter().map(|m| m.resets).sum()
    }
}

reference::state_fields!(Stats { n, mean, m2 });
reference::state_fields!(DirectModel {
    models,
    stats,
    innovation_var,
    innovation_cov1,
    e_last,
    coupling,
    dominant,
    primary,
    b1_last,
    s_last,
} unsaved { params, output_of, inputs_of, u_scratch, b1_scratch });

//! The paper's direct model (§5): per output i, an RPEM general model from
//! the applied actuator outputs to the sliding distance s_i, over the
//! inputs declared prominent for it. Gives the one-step predictor split
//! `ŝ(t+1) = ŝ0(t+1) + B̂1 u(t)` (docs/reference.md §4.3) and the Table-1 statistics.

use crate::rpem::{Orders, Rpem, RpemError};
use crate::types::{M14, V14, N};
use nalgebra::{DMatrix, DVector};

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
    pub r1: f64,
    pub r2: f64,
    pub p0: f64,
    pub variance_forgetting: f64,
    /// Control period T (s).
    pub period_s: f64,
}

#[derive(Clone, Debug)]
pub struct DirectModel {
    pub params: DirectModelParams,
    pub models: Vec<Rpem>,
    /// Per output: one-step prediction error statistics (Table 1).
    pub stats: [Stats; N],
    /// Per output: tracked innovation variance.
    pub innovation_var: V14,
    /// T·B_ij of the non-prominent inputs (zero on prominent entries).
    pub coupling: M14,
    /// Accumulated known coupling κ per output.
    kappa: V14,
    u_scratch: Vec<f64>,
    b1_scratch: Vec<f64>,
}

impl DirectModel {
    /// The prior of one output from the nominal input gain row `gain`
    /// (output acceleration per unit actuator output): the ultra-local
    /// double-difference model `Δ²s(t+1) = T·B Δu(t)` — A = (1 − q⁻¹)²,
    /// B_j = T·b_j (1 − q⁻¹) — with C = D = F = 1.
    pub fn prior(p: &DirectModelParams, inputs: &[usize], gain: &[f64; N]) -> (DVector<f64>, DMatrix<f64>) {
        let o = p.orders;
        let n = o.n_params(inputs.len());
        let mut theta = DVector::zeros(n);
        let mut scale = DVector::from_element(n, 1.0);
        match o.na {
            0 => {}
            1 => theta[0] = -1.0,
            _ => {
                theta[0] = -2.0;
                theta[1] = 1.0;
            }
        }
        let bmax = inputs.iter().map(|&j| (p.period_s * gain[j]).abs()).fold(0.0, f64::max).max(1e-12);
        for (m, &j) in inputs.iter().enumerate() {
            let b = p.period_s * gain[j];
            let off = o.na + m * o.nb;
            theta[off] = b;
            if o.nb >= 2 && o.na >= 2 {
                theta[off + 1] = -b;
            }
            for k in 0..o.nb {
                scale[off + k] = bmax;
            }
        }
        let p0 = DMatrix::from_diagonal(&DVector::from_fn(n, |k, _| p.p0 * theta[k].abs().max(scale[k]).powi(2)));
        (theta, p0)
    }

    /// One RPEM per output with its prior from the nominal gain `gain`.
    pub fn new(params: DirectModelParams, gain: &M14) -> Result<Self, RpemError> {
        let mut models = Vec::with_capacity(N);
        for i in 0..N {
            let row: [f64; N] = std::array::from_fn(|j| gain[(i, j)]);
            let inputs = &params.prominent[i];
            let (theta, p0) = Self::prior(&params, inputs, &row);
            models.push(Rpem::new(params.orders, inputs.len(), theta, p0, params.r1, params.r2)?);
        }
        let max_in = params.prominent.iter().map(Vec::len).max().unwrap_or(0);
        let coupling = Self::coupling_of(&params, gain);
        Ok(Self {
            coupling,
            kappa: V14::zeros(),
            innovation_var: V14::from_element(params.r2),
            params,
            models,
            stats: [Stats::default(); N],
            u_scratch: vec![0.0; max_in],
            b1_scratch: vec![0.0; max_in],
        })
    }

    fn coupling_of(params: &DirectModelParams, gain: &M14) -> M14 {
        let mut c = gain * params.period_s;
        for (i, p) in params.prominent.iter().enumerate() {
            for &j in p {
                c[(i, j)] = 0.0;
            }
        }
        c
    }

    /// New priors for `outputs` (when they change meaning, e.g. the arms
    /// switching from joint angles to end-effector positions), restarting
    /// from the current `s` and last inputs `u`.
    pub fn reprior(&mut self, outputs: std::ops::Range<usize>, gain: &M14, s: &V14, u: &V14) {
        let coupling = Self::coupling_of(&self.params, gain);
        for i in outputs {
            let row: [f64; N] = std::array::from_fn(|j| gain[(i, j)]);
            let inputs = &self.params.prominent[i];
            let (theta, p0) = Self::prior(&self.params, inputs, &row);
            for (m, &j) in inputs.iter().enumerate() {
                self.u_scratch[m] = u[j];
            }
            self.coupling.set_row(i, &coupling.row(i));
            self.kappa[i] = 0.0;
            self.models[i].set_prior(&theta, &p0, s[i], &self.u_scratch[..inputs.len()]);
            self.innovation_var[i] = self.params.r2;
        }
    }

    /// Feed `s(t)` and the inputs applied over the last period; updates
    /// every model and the statistics. Returns the prediction errors.
    pub fn update(&mut self, s: &V14, u_prev: &V14, record: bool) -> V14 {
        let mut eps = V14::zeros();
        let lam = self.params.variance_forgetting;
        self.kappa += self.coupling * u_prev;
        for i in 0..N {
            let inputs = &self.params.prominent[i];
            for (m, &j) in inputs.iter().enumerate() {
                self.u_scratch[m] = u_prev[j];
            }
            let e = self.models[i].update(s[i] - self.kappa[i], &self.u_scratch[..inputs.len()]);
            eps[i] = e;
            self.innovation_var[i] = lam * self.innovation_var[i] + (1.0 - lam) * e * e;
            if record {
                self.stats[i].push(e);
            }
        }
        eps
    }

    /// `(ŝ0(t+1), B̂1)` from the current models.
    pub fn predict(&mut self) -> (V14, M14) {
        let mut s0 = self.kappa;
        let mut b1 = self.coupling;
        for i in 0..N {
            let n_in = self.params.prominent[i].len();
            s0[i] += self.models[i].predict(&mut self.b1_scratch[..n_in]);
            for (m, &j) in self.params.prominent[i].iter().enumerate() {
                b1[(i, j)] = self.b1_scratch[m];
            }
        }
        (s0, b1)
    }

    /// Total resets to the prior after divergence, over all outputs.
    pub fn resets(&self) -> u64 {
        self.models.iter().map(|m| m.resets).sum()
    }
}

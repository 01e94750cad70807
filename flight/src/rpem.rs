//! Recursive prediction-error method (RPEM) with a Kalman-filter gain for
//! the general multi-input linear model (paper Eqs. 32-38; Ljung, System
//! Identification, §11.4):
//!
//! ```text
//! A(q) y(t) = Σ_j B_j(q)/F_j(q) u_j(t − nk) + C(q)/D(q) e(t)
//! ```
//!
//! with monic `A, C, D, F_j`. Auxiliary signals: `w_j = B_j/F_j u_j`,
//! `v = A y − Σ w_j`, prediction error `ε = D/C v`. The predictor
//! `ŷ = θᵀφ` uses the regressor
//! `φ = [−y(t−k), u_j(t−nk−k+1), −w_j(t−k), ε(t−k), −v(t−k)]`, and the
//! gradient `ψ = dŷ/dθ` is the same regressor with each signal filtered:
//! `y` by `D/C`, `u_j` and `w_j` by `D/(C F_j)`, `ε` and `v` by `1/C`.
//! The update is the Kalman filter of a random-walk parameter (drift
//! covariance R1, diagonal, in each parameter's own scale; innovation
//! variance R2), projected so that `C`, `D` and every `F_j` stay stable.
//! P is kept as `D Q D` with D diagonal: the covariance cap (a diagonal
//! congruence `P ← S P S`, so low excitation cannot wind P up) then only
//! rescales D, and the Riccati update is a symmetric rank-1 downdate of Q
//! (`Q ← Q − b bᵀ + D⁻¹R1D⁻¹`, b = D⁻¹Pψ/√s: two flops an entry, exactly
//! symmetric) instead of a downdate and a congruence of P (five). D is
//! folded back into Q when an entry leaves [2⁻¹⁶, 1]. A variance far beyond
//! its cap, or a non-finite θ or P, is divergence and resets to the prior.
//!
//! Parameter layout: `[a (na), b_1..b_m (nb each), f_1..f_m (nf each),
//! c (nc), d (nd)]`. Sized at construction; `update` and `predict` do not
//! allocate.

mod kernels;

use nalgebra::{DMatrix, DVector};

/// Longest history kept per signal; orders are limited to fit.
const H: usize = 10;
/// Largest supported polynomial order (and nk).
pub(crate) const MAX_ORDER: usize = 4;

/// `[na nb nc nd nf nk]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Orders {
    pub na: usize,
    pub nb: usize,
    pub nc: usize,
    pub nd: usize,
    pub nf: usize,
    pub nk: usize,
}

impl Orders {
    /// The default mission's orders (`estimator.rpem.orders`): compiled
    /// as constants into the update and the prediction (the rest of the
    /// orders take the same code with run-time bounds).
    pub const DEFAULT: Orders = Orders { na: 2, nb: 3, nc: 1, nd: 1, nf: 1, nk: 1 };

    pub fn from_array(o: [usize; 6]) -> Self {
        Self { na: o[0], nb: o[1], nc: o[2], nd: o[3], nf: o[4], nk: o[5] }
    }
    /// Number of parameters for `m` inputs.
    pub fn n_params(&self, m: usize) -> usize {
        self.na + m * (self.nb + self.nf) + self.nc + self.nd
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RpemError {
    #[error("RPEM orders {0:?}: each of na, nb, nc, nd, nf must be ≤ {MAX_ORDER}, nb ≥ 1 and 1 ≤ nk ≤ {MAX_ORDER}")]
    Orders(Orders),
    #[error("RPEM needs at least one input")]
    NoInput,
    #[error("RPEM prior has {got} parameters, the model has {expected}")]
    PriorSize { got: usize, expected: usize },
}

/// A signal's recent raw and filtered values, newest first.
#[derive(Clone, Copy, Debug, Default)]
struct Hist {
    raw: [f64; H],
    filt: [f64; H],
}

impl Hist {
    /// Shift in the sample `x` and its filtered value
    /// `x(t) + Σ d_k x(t−k) − Σ g_k x̃(t−k)` (the filter `D/G`).
    fn push_filtered(&mut self, x: f64, d: &[f64], g: &[f64]) {
        self.raw = shifted_in(&self.raw, x);
        let mut xf = x;
        for (k, dk) in d.iter().enumerate() {
            xf += dk * self.raw[k + 1];
        }
        for (k, gk) in g.iter().enumerate() {
            xf -= gk * self.filt[k];
        }
        self.filt = shifted_in(&self.filt, xf);
    }
}

/// `[x, h[0], …, h[H−2]]`. Built as a value: `copy_within` on ten floats
/// is a `memmove` call, and an update makes up to 18 of them.
#[inline(always)]
fn shifted_in(h: &[f64; H], x: f64) -> [f64; H] {
    std::array::from_fn(|i| if i == 0 { x } else { h[i - 1] })
}

/// Are all roots of `1 + p1 z⁻¹ + … + pn z⁻ⁿ` strictly inside the unit
/// circle? Schur-Cohn step-down on reflection coefficients.
pub fn is_stable(p: &[f64]) -> bool {
    let n = p.len();
    match n {
        0 => return true,
        1 => return p[0].abs() < 1.0,
        _ => {}
    }
    let mut a = [0.0; 2 * MAX_ORDER + 1];
    a[0] = 1.0;
    a[1..=n].copy_from_slice(p);
    for k in (1..=n).rev() {
        let r = a[k] / a[0];
        if !(r.abs() < 1.0) {
            return false;
        }
        let mut b = [0.0; 2 * MAX_ORDER + 1];
        for i in 0..k {
            b[i] = (a[i] - r * a[k - i]) / (1.0 - r * r);
        }
        a = b;
    }
    true
}

/// Where each polynomial sits in θ (`[a, b_1..b_m, f_1..f_m, c, d]`):
/// the orders and the number of inputs. The update and the prediction
/// take it by value and are inlined into a call for [`Orders::DEFAULT`]
/// and one for any other orders, so that for the default the compiler
/// sees constants and unrolls every polynomial loop (a fifth of the
/// control step on this host, measured); the arithmetic is the same.
#[derive(Clone, Copy, Debug)]
struct Shape {
    o: Orders,
    n_in: usize,
}

impl Shape {
    #[inline(always)]
    fn off_b(self, j: usize) -> usize {
        self.o.na + j * self.o.nb
    }
    #[inline(always)]
    fn off_f(self, j: usize) -> usize {
        self.o.na + self.n_in * self.o.nb + j * self.o.nf
    }
    #[inline(always)]
    fn off_c(self) -> usize {
        self.o.na + self.n_in * (self.o.nb + self.o.nf)
    }
    #[inline(always)]
    fn off_d(self) -> usize {
        self.off_c() + self.o.nc
    }
    #[inline(always)]
    fn a(self, t: &[f64]) -> &[f64] {
        &t[..self.o.na]
    }
    #[inline(always)]
    fn b(self, t: &[f64], j: usize) -> &[f64] {
        &t[self.off_b(j)..self.off_b(j) + self.o.nb]
    }
    #[inline(always)]
    fn f(self, t: &[f64], j: usize) -> &[f64] {
        &t[self.off_f(j)..self.off_f(j) + self.o.nf]
    }
    #[inline(always)]
    fn c(self, t: &[f64]) -> &[f64] {
        &t[self.off_c()..self.off_c() + self.o.nc]
    }
    #[inline(always)]
    fn d(self, t: &[f64]) -> &[f64] {
        &t[self.off_d()..self.off_d() + self.o.nd]
    }
    /// C, D and every F_j stable (the projection's condition).
    #[inline(always)]
    fn stable(self, t: &[f64]) -> bool {
        is_stable(self.c(t)) && is_stable(self.d(t)) && (0..self.n_in).all(|j| is_stable(self.f(t, j)))
    }
    /// Coefficients of `C·F_j` without the leading 1 (degree nc + nf).
    #[inline(always)]
    fn cf(self, t: &[f64], j: usize) -> ([f64; 2 * MAX_ORDER], usize) {
        let (c, f) = (self.c(t), self.f(t, j));
        let mut out = [0.0; 2 * MAX_ORDER];
        let n = c.len() + f.len();
        // (1 + Σ c_k z⁻ᵏ)(1 + Σ f_k z⁻ᵏ)
        for (k, ck) in c.iter().enumerate() {
            out[k] += ck;
        }
        for (k, fk) in f.iter().enumerate() {
            out[k] += fk;
        }
        for (i, ci) in c.iter().enumerate() {
            for (k, fk) in f.iter().enumerate() {
                out[i + k + 1] += ci * fk;
            }
        }
        (out, n)
    }
}

/// The estimator for one output.
#[derive(Clone, Debug)]
pub struct Rpem {
    pub orders: Orders,
    n_in: usize,
    /// Parameters θ (layout above).
    theta: DVector<f64>,
    /// The parameter covariance is `P = D Q D` ([`Rpem::covariance`]):
    /// Q symmetric, full storage…
    q: DMatrix<f64>,
    /// …and D's diagonal, in (2⁻¹⁶, 1].
    dq: DVector<f64>,
    /// Drift covariance R1 (diagonal, per parameter).
    r1: DVector<f64>,
    /// Innovation variance R2.
    r2: f64,
    prior_theta: DVector<f64>,
    prior_p: DMatrix<f64>,
    y: Hist,
    u: Vec<Hist>,
    w: Vec<Hist>,
    e: Hist,
    v: Hist,
    phi: DVector<f64>,
    psi: DVector<f64>,
    p_psi: DVector<f64>,
    /// Scratch of the update: Dψ, D⁻¹Pψ = Q Dψ, b = D⁻¹Pψ/√s; and
    /// D⁻¹R1D⁻¹, kept in step with D.
    psi_d: DVector<f64>,
    a_t: DVector<f64>,
    b_t: DVector<f64>,
    r1_t: DVector<f64>,
    theta_old: DVector<f64>,
    /// Updates rejected or shortened by the stability projection.
    pub projections: u64,
    /// Resets to the prior after divergence (non-finite θ or P, or a
    /// variance beyond `DIVERGENCE_FACTOR` × its cap).
    pub resets: u64,
    /// Updates after which some variance hit its cap (applied by the diagonal pass of the kernels).
    pub cap_events: u64,
    /// Largest variance each parameter may have (P_kk ≤ cap_k).
    p_cap: DVector<f64>,
    /// P is updated every `covariance_every`-th update (1: every one, the
    /// paper's estimator); `since_covariance` counts the updates since.
    covariance_every: u32,
    since_covariance: u32,
}

impl Rpem {
    /// Parameters θ (layout above).
    pub fn theta(&self) -> &DVector<f64> {
        &self.theta
    }

    /// Fault injection for the divergence tests: θ_k set to `value` (a
    /// NaN, as corrupted memory would leave it). No binary calls it;
    /// not behind a cargo feature, which would build the flight crate
    /// twice in every test run (with it for the tests, without for `cargo run`).
    pub fn corrupt_theta(&mut self, k: usize, value: f64) {
        self.theta[k] = value;
    }

    /// New estimator for `n_inputs` inputs with prior `theta0`, `p0`, drift
    /// covariance `r1` (the diagonal of R1) and innovation variance `r2`.
    /// Each variance is capped at its prior's (see [`Rpem::with_cap`]).
    pub fn new(
        orders: Orders,
        n_inputs: usize,
        theta0: DVector<f64>,
        p0: DMatrix<f64>,
        r1: DVector<f64>,
        r2: f64,
    ) -> Result<Self, RpemError> {
        let o = orders;
        if [o.na, o.nb, o.nc, o.nd, o.nf].iter().any(|&x| x > MAX_ORDER) || o.nb == 0 || o.nk == 0 || o.nk > MAX_ORDER {
            return Err(RpemError::Orders(orders));
        }
        if n_inputs == 0 {
            return Err(RpemError::NoInput);
        }
        let n = o.n_params(n_inputs);
        if theta0.len() != n || p0.nrows() != n || p0.ncols() != n || r1.len() != n {
            return Err(RpemError::PriorSize { got: theta0.len(), expected: n });
        }
        Ok(Self {
            orders,
            n_in: n_inputs,
            theta: theta0.clone(),
            q: p0.clone(),
            dq: DVector::from_element(n, 1.0),
            psi_d: DVector::zeros(n),
            a_t: DVector::zeros(n),
            b_t: DVector::zeros(n),
            r1_t: r1.clone(),
            r1,
            r2,
            prior_theta: theta0,
            y: Hist::default(),
            u: vec![Hist::default(); n_inputs],
            w: vec![Hist::default(); n_inputs],
            e: Hist::default(),
            v: Hist::default(),
            phi: DVector::zeros(n),
            psi: DVector::zeros(n),
            p_psi: DVector::zeros(n),
            theta_old: DVector::zeros(n),
            projections: 0,
            resets: 0,
            cap_events: 0,
            p_cap: p0.diagonal(),
            prior_p: p0,
            covariance_every: 1,
            since_covariance: 0,
        })
    }

    /// Cap each variance at `cap_factor` × its prior variance instead.
    pub fn with_cap(mut self, cap_factor: f64) -> Self {
        self.p_cap = self.prior_p.diagonal() * cap_factor;
        self
    }

    /// Update P only every `k`-th update (θ still every update, with the P
    /// in hand; a divergence resets at once): a speed option beside the
    /// paper's estimator (k = 1). Its cost in accuracy is measured in
    /// docs/history/performance-2026-12-21.md (docs/design/rpem.md).
    pub fn with_covariance_every(mut self, k: u32) -> Self {
        self.covariance_every = k.max(1);
        self
    }

    pub fn n_inputs(&self) -> usize {
        self.n_in
    }

    fn shape(&self) -> Shape {
        Shape { o: self.orders, n_in: self.n_in }
    }

    /// Variance of input j's first B coefficient (the one-step gain b1_j).
    pub(crate) fn b1_variance(&self, j: usize) -> f64 {
        self.variance(self.shape().off_b(j))
    }

    /// Variance of parameter k, `P[k, k]`.
    pub fn variance(&self, k: usize) -> f64 {
        self.dq[k] * self.dq[k] * self.q[(k, k)]
    }

    /// The covariance P (allocates: for telemetry and tests, not the loop).
    pub fn covariance(&self) -> DMatrix<f64> {
        let n = self.theta.len();
        DMatrix::from_fn(n, n, |r, c| self.dq[r] * self.q[(r, c)] * self.dq[c])
    }

    /// Overwrite `P[r, c]` and `P[c, r]`: fault injection.
    pub fn set_covariance(&mut self, r: usize, c: usize, value: f64) {
        let v = value / (self.dq[r] * self.dq[c]);
        self.q[(r, c)] = v;
        self.q[(c, r)] = v;
    }

    /// The polynomial coefficients (without the leading 1) of A, B_j, F_j, C, D.
    pub fn a(&self) -> &[f64] {
        self.shape().a(self.theta.as_slice())
    }
    pub fn b(&self, j: usize) -> &[f64] {
        self.shape().b(self.theta.as_slice(), j)
    }
    pub fn f(&self, j: usize) -> &[f64] {
        self.shape().f(self.theta.as_slice(), j)
    }
    pub fn c(&self) -> &[f64] {
        self.shape().c(self.theta.as_slice())
    }
    pub fn d(&self) -> &[f64] {
        self.shape().d(self.theta.as_slice())
    }

    /// Fill `phi` (or `psi` when `filtered`) for predicting y at the next
    /// step, with the histories as they stand.
    #[inline(always)]
    fn regressor(&self, sh: Shape, out: &mut DVector<f64>, filtered: bool, u_now_known: bool) {
        let o = sh.o;
        fn series(h: &Hist, filtered: bool) -> &[f64; H] {
            if filtered {
                &h.filt
            } else {
                &h.raw
            }
        }
        let pick = |h| series(h, filtered);
        let (a, rest) = out.as_mut_slice().split_at_mut(o.na);
        let (b, rest) = rest.split_at_mut(self.n_in * o.nb);
        let (f, rest) = rest.split_at_mut(self.n_in * o.nf);
        let (c, d) = rest.split_at_mut(o.nc);
        let y = pick(&self.y);
        for (x, &h) in a.iter_mut().zip(y) {
            *x = -h;
        }
        // u_j(t − nk − k + 1) relative to the predicted instant t: u's
        // history [0] is the newest input stored, and with u(t) not yet
        // known (prediction) its slot is 0 and the rest shift by one.
        for (bj, u) in b.chunks_exact_mut(o.nb).zip(&self.u) {
            let h = pick(u);
            for (k, x) in bj.iter_mut().enumerate() {
                let lag = o.nk + k;
                *x = if u_now_known {
                    h[lag - 1]
                } else if lag == 1 {
                    0.0
                } else {
                    h[lag - 2]
                };
            }
        }
        if o.nf > 0 {
            for (fj, w) in f.chunks_exact_mut(o.nf).zip(&self.w) {
                for (x, &h) in fj.iter_mut().zip(pick(w)) {
                    *x = -h;
                }
            }
        }
        for (x, &h) in c.iter_mut().zip(pick(&self.e)) {
            *x = h;
        }
        for (x, &h) in d.iter_mut().zip(pick(&self.v)) {
            *x = -h;
        }
    }

    /// One step: the new output `y(t)` and the inputs `u(t−1)` applied over
    /// the last interval. Returns the a-priori prediction error ε(t) (0 for
    /// a non-finite `y`).
    ///
    /// Every history advances by exactly one sample whatever happens (a
    /// rejected sample, a reset), so regressors stay aligned in time: a
    /// non-finite `y` is replaced by its prediction.
    pub fn update(&mut self, y: f64, u_prev: &[f64]) -> f64 {
        match self.orders {
            Orders::DEFAULT => self.update_in(Shape { o: Orders::DEFAULT, n_in: self.n_in }, y, u_prev),
            _ => self.update_in(self.shape(), y, u_prev),
        }
    }

    #[inline(always)]
    fn update_in(&mut self, sh: Shape, y: f64, u_prev: &[f64]) -> f64 {
        self.store_inputs(sh, u_prev);
        let mut phi = std::mem::take(&mut self.phi);
        let mut psi = std::mem::take(&mut self.psi);
        self.regressor(sh, &mut phi, false, true);
        self.regressor(sh, &mut psi, true, true);
        let y_hat = self.theta.dot(&phi);
        let eps = y - y_hat;
        let (s, healthy) = self.parameter_step(sh, &psi, eps);
        self.phi = phi;
        self.psi = psi;
        self.since_covariance += 1;
        if self.since_covariance >= self.covariance_every || !healthy || !self.theta.iter().all(|x| x.is_finite()) {
            self.since_covariance = 0;
            self.covariance_step(s, healthy);
        }
        // The sample the histories get: y, or its prediction when y is unusable.
        let y = if y.is_finite() {
            y
        } else if y_hat.is_finite() {
            y_hat
        } else {
            self.y.raw[0]
        };
        self.advance_histories(sh, y);
        if eps.is_finite() {
            eps
        } else {
            0.0
        }
    }

    /// Store u(t−1) with its D/(C F_j) filtered value under the current θ.
    #[inline(always)]
    fn store_inputs(&mut self, sh: Shape, u_prev: &[f64]) {
        let (d, nd) = sh.d(self.theta.as_slice()).to_owned_small();
        for j in 0..self.n_in {
            let (g, ng) = sh.cf(self.theta.as_slice(), j);
            self.u[j].push_filtered(u_prev[j], &d[..nd], &g[..ng]);
        }
    }

    /// θ's Kalman-filter step on the prediction error `eps` (Eqs. 33-35),
    /// P = D Q D: Pψ = D Q (Dψ), ψᵀPψ = (Dψ)ᵀ Q (Dψ); a step that leaves
    /// C, D or F unstable is shortened until they are stable, or not taken.
    /// Returns `s = R2 + ψᵀPψ` and whether the step was healthy.
    #[inline(always)]
    fn parameter_step(&mut self, sh: Shape, psi: &DVector<f64>, eps: f64) -> (f64, bool) {
        for ((pd, &x), &d) in self.psi_d.as_mut_slice().iter_mut().zip(psi.as_slice()).zip(self.dq.as_slice()) {
            *pd = x * d;
        }
        kernels::symmetric_times(self.q.as_slice(), self.psi_d.as_slice(), self.a_t.as_mut_slice());
        let s = self.r2 + self.psi_d.dot(&self.a_t);
        for ((pp, &a), &d) in self.p_psi.as_mut_slice().iter_mut().zip(self.a_t.as_slice()).zip(self.dq.as_slice()) {
            *pp = a * d;
        }
        let healthy = s.is_finite() && s > 0.0 && eps.is_finite();
        if !healthy {
            return (s, false);
        }
        self.theta_old.copy_from(&self.theta);
        let gain = eps / s;
        self.theta.axpy(gain, &self.p_psi, 1.0);
        if sh.stable(self.theta.as_slice()) {
            return (s, true);
        }
        self.projections += 1;
        let mut step = 0.5;
        for _ in 0..10 {
            self.theta.copy_from(&self.theta_old);
            self.theta.axpy(gain * step, &self.p_psi, 1.0);
            if sh.stable(self.theta.as_slice()) {
                return (s, true);
            }
            step *= 0.5;
        }
        self.theta.copy_from(&self.theta_old);
        (s, true)
    }

    /// P's update after a step with `s` (see [`Rpem::parameter_step`]):
    /// the diagonal pass, then Q's downdate, or the reset on divergence.
    fn covariance_step(&mut self, s: f64, healthy: bool) {
        let diverged = !healthy || !self.theta.as_slice().iter().all(|x| x.is_finite());
        let pass = if diverged { None } else { self.diagonal_pass(s) };
        let Some((capped, renormalize)) = pass else {
            self.reset();
            return;
        };
        self.cap_events += capped as u64;
        kernels::downdate(self.q.as_mut_slice(), self.b_t.as_slice());
        if renormalize {
            // Fold D into Q: P unchanged, D back to 1.
            let ds = self.dq.as_slice();
            for (col, &dc) in self.q.as_mut_slice().chunks_exact_mut(ds.len()).zip(ds) {
                for (x, &dr) in col.iter_mut().zip(ds) {
                    *x *= dr * dc;
                }
            }
            self.dq.fill(1.0);
            self.r1_t.copy_from(&self.r1);
        }
    }

    /// The updated diagonal first ([`kernels::diagonal`]): the divergence
    /// check (a NaN in P reaches its diagonal within an update, so the
    /// diagonal and θ are what is checked) and the cap's new D come from
    /// it. None when P diverged (Q is then reset, whatever this wrote);
    /// else whether a cap bound, and whether D fell below its floor.
    fn diagonal_pass(&mut self, s: f64) -> Option<(bool, bool)> {
        let root = 1.0 / s.sqrt();
        for (b, &a) in self.b_t.as_mut_slice().iter_mut().zip(self.a_t.as_slice()) {
            *b = a * root;
        }
        let f = kernels::diagonal(
            self.q.as_mut_slice(),
            self.b_t.as_slice(),
            self.p_cap.as_slice(),
            self.r1.as_slice(),
            self.r1_t.as_mut_slice(),
            self.dq.as_mut_slice(),
        );
        (!f.diverged).then_some((f.capped, f.renormalize))
    }

    /// The a-posteriori auxiliary signals at t with the (updated or reset)
    /// θ, each history advanced by the sample `y`.
    #[inline(always)]
    fn advance_histories(&mut self, sh: Shape, y: f64) {
        let (o, t) = (sh.o, self.theta.as_slice());
        let ((d, nd), (c, nc)) = (sh.d(t).to_owned_small(), sh.c(t).to_owned_small());
        let (d, c) = (&d[..nd], &c[..nc]);
        let mut w_sum = 0.0;
        for j in 0..self.n_in {
            let mut w = 0.0;
            for (k, bk) in sh.b(t, j).iter().enumerate() {
                w += bk * self.u[j].raw[o.nk - 1 + k];
            }
            for (k, fk) in sh.f(t, j).iter().enumerate() {
                w -= fk * self.w[j].raw[k];
            }
            w_sum += w;
            let (g, ng) = sh.cf(t, j);
            self.w[j].push_filtered(w, d, &g[..ng]);
        }
        let mut v = y;
        for (k, ak) in sh.a(t).iter().enumerate() {
            v += ak * self.y.raw[k];
        }
        v -= w_sum;
        let mut e = v;
        for (k, dk) in d.iter().enumerate() {
            e += dk * self.v.raw[k];
        }
        for (k, ck) in c.iter().enumerate() {
            e -= ck * self.e.raw[k];
        }
        self.y.push_filtered(y, d, c);
        self.e.push_filtered(e, &[], c);
        self.v.push_filtered(v, &[], c);
    }

    /// One-step prediction of y(t+1) split as `ŷ0 + Σ_j b1_j u_j(t)`:
    /// returns `ŷ0` (all known terms, u(t) = 0) and writes the first input
    /// coefficients `b1_j` (nk = 1; zero for nk > 1).
    pub fn predict(&mut self, b1: &mut [f64]) -> f64 {
        match self.orders {
            Orders::DEFAULT => self.predict_in(Shape { o: Orders::DEFAULT, n_in: self.n_in }, b1),
            _ => self.predict_in(self.shape(), b1),
        }
    }

    #[inline(always)]
    fn predict_in(&mut self, sh: Shape, b1: &mut [f64]) -> f64 {
        let mut phi = std::mem::take(&mut self.phi);
        self.regressor(sh, &mut phi, false, false);
        let y0 = self.theta.dot(&phi);
        self.phi = phi;
        for (j, out) in b1.iter_mut().enumerate().take(self.n_in) {
            *out = if sh.o.nk == 1 { self.theta[sh.off_b(j)] } else { 0.0 };
        }
        y0
    }

    /// Back to the prior (θ, P), histories kept.
    pub fn reset(&mut self) {
        self.theta.copy_from(&self.prior_theta);
        self.q.copy_from(&self.prior_p);
        self.dq.fill(1.0);
        self.r1_t.copy_from(&self.r1);
        self.resets += 1;
    }

    /// Replace the prior (and reset to it), e.g. when an output changes
    /// meaning. The histories restart as if the system had rested at
    /// output `y_now` under inputs `u_now`, so the first predictions after
    /// the switch are not driven by a jump from zero.
    /// `r1` and the caps scale with the new prior's variances.
    pub(crate) fn set_prior(&mut self, theta0: &DVector<f64>, p0: &DMatrix<f64>, y_now: f64, u_now: &[f64]) {
        for k in 0..p0.nrows() {
            let old = self.prior_p[(k, k)];
            let ratio = if old > 0.0 { p0[(k, k)] / old } else { 1.0 };
            self.r1[k] *= ratio;
            self.p_cap[k] *= ratio;
        }
        self.prior_theta.copy_from(theta0);
        self.prior_p.copy_from(p0);
        self.theta.copy_from(theta0);
        self.q.copy_from(p0);
        self.dq.fill(1.0);
        self.r1_t.copy_from(&self.r1);
        self.restart_history(y_now, u_now);
    }

    /// Estimate kept, histories restarted as if the system had rested at
    /// `y_now` under `u_now`: after a gap in the data (SAFE), the first
    /// update must not read the jump across the gap as one step's response.
    pub(crate) fn restart_history(&mut self, y_now: f64, u_now: &[f64]) {
        self.y = Hist { raw: [y_now; H], filt: [y_now; H] };
        for (h, &u) in self.u.iter_mut().zip(u_now) {
            *h = Hist { raw: [u; H], filt: [u; H] };
        }
        self.w.iter_mut().for_each(|h| *h = Hist::default());
        self.e = Hist::default();
        self.v = Hist::default();
    }
}

/// Small copy of a polynomial's coefficients on the stack.
trait SmallCopy {
    fn to_owned_small(&self) -> ([f64; MAX_ORDER], usize);
}

impl SmallCopy for [f64] {
    fn to_owned_small(&self) -> ([f64; MAX_ORDER], usize) {
        let mut out = [0.0; MAX_ORDER];
        out[..self.len()].copy_from_slice(self);
        (out, self.len())
    }
}

reference::state_fields!(Hist { raw, filt });
// The scratch of an update (φ, ψ, Pψ, Dψ, a, b, θ_old) is rebuilt before it is read.
reference::state_fields!(Rpem {
    theta,
    q,
    dq,
    r1,
    r2,
    r1_t,
    prior_theta,
    prior_p,
    p_cap,
    y,
    u,
    w,
    e,
    v,
    projections,
    resets,
    cap_events,
    since_covariance,
} unsaved { orders, n_in, phi, psi, p_psi, psi_d, a_t, b_t, theta_old, covariance_every });

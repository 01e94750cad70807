//! One RPEM update + prediction for the default orders [2 3 1 1 1 1] with
//! 3 inputs (16 parameters), the size of most outputs' direct models; and
//! the control step's input solve `B̂1 u = r` (14 × 14, LU).

use criterion::{criterion_group, criterion_main, Criterion};
use flight::rpem::{Orders, Rpem};
use nalgebra::{DMatrix, DVector};
/// sffr14's degrees of freedom (the reference robot these tests fly).
const N: usize = 14;
use std::hint::black_box;

fn rpem(c: &mut Criterion) {
    let o = Orders::from_array([2, 3, 1, 1, 1, 1]);
    let n = o.n_params(3);
    let mut theta = DVector::zeros(n);
    theta[0] = -2.0;
    theta[1] = 1.0;
    let mut est =
        Rpem::new(o, 3, theta, DMatrix::identity(n, n) * 1e-4, DVector::from_element(n, 1e-12), 1e-10).unwrap();
    let mut t = 0.0f64;
    let mut b1 = [0.0; 3];
    c.bench_function("rpem_update_predict_16_params", |b| {
        b.iter(|| {
            t += 0.004;
            let y = (t * 0.7).sin() * 1e-3;
            let u = [t.sin(), (1.3 * t).cos(), (0.4 * t).sin()];
            black_box(est.update(black_box(y), &u));
            black_box(est.predict(&mut b1))
        })
    });
}

fn input_solve(c: &mut Criterion) {
    // A diagonally dominant B̂1 with couplings, the shape the RPEM gives.
    let b1 = reference::MatN::from_fn(N, |i, j| {
        if i == j {
            1.0 + 0.1 * i as f64
        } else {
            0.05 * ((i * 7 + j * 3) % 11) as f64 - 0.25
        }
    });
    let r = reference::VecN::from_fn(N, |i| (i as f64 * 0.37).sin());
    c.bench_function("input_solve_14", |b| {
        b.iter(|| black_box(flight::controller::solve_input(black_box(&b1), black_box(&r), 1e-9)))
    });
}

criterion_group!(benches, rpem, input_solve);
criterion_main!(benches);

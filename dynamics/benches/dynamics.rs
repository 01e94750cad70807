//! Dynamics micro-benchmarks for sffr14 over random states (criterion).

use criterion::{criterion_group, criterion_main, Criterion};
use dynamics::{aba, bias, crba, Data, Model, Rk4};
use std::hint::black_box;

fn dynamics(c: &mut Criterion) {
    let m = Model::sffr14();
    let mut d = Data::new(&m);
    let set = dynamics::samples::sample_states(&m, 64, 0x9E3779B97F4A7C15);
    let mut i = 0;
    let mut next = || {
        i = (i + 1) % set.len();
        &set[i]
    };
    c.bench_function("crba_H", |b| {
        b.iter(|| {
            let (s, _) = next();
            black_box(crba(&m, &mut d, black_box(s.q.as_slice()))[(0, 0)])
        })
    });
    c.bench_function("bias_rnea", |b| {
        b.iter(|| {
            let (s, _) = next();
            black_box(bias(&m, &mut d, black_box(s.q.as_slice()), s.v.as_slice())[0])
        })
    });
    c.bench_function("forward_dynamics_aba", |b| {
        b.iter(|| {
            let (s, tau) = next();
            black_box(aba(&m, &mut d, black_box(s.q.as_slice()), s.v.as_slice(), tau.as_slice()).unwrap()[0])
        })
    });
    let mut rk4 = Rk4::new(&m);
    let mut st = set[0].0.clone();
    c.bench_function("rk4_step_1ms", |b| {
        b.iter(|| {
            let (s, tau) = next();
            st.q.copy_from(&s.q);
            st.v.copy_from(&s.v);
            rk4.step(&m, &mut st, black_box(tau.as_slice()), 1e-3).unwrap();
            black_box(st.v[0])
        })
    });
}

criterion_group!(benches, dynamics);
criterion_main!(benches);

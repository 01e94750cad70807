//! Control-step cost: RPEM + RSMC against model-based RSMC (the paper's
//! run-time claim), on the closed-loop capture mission. Only the
//! controller's step is timed; the plant runs between samples.

use criterion::{criterion_group, criterion_main, Criterion};
use msgs::LaunchConfig;
use sffr::sim::Lockstep;
use std::hint::black_box;
use std::path::Path;
use std::time::{Duration, Instant};

fn bench_mode(c: &mut Criterion, estimator: &str) {
    let cfg = LaunchConfig::from_toml("", "bench", &[format!("mission.estimator={estimator}")]).expect("bench mission");
    let cycles = (cfg.mission.duration() / cfg.control_period()) as usize;
    let new = || Lockstep::new(&cfg, Path::new(".")).expect("lockstep");
    let mut ls = new();
    let mut k = 0;
    c.bench_function(&format!("control_step_{estimator}_rsmc"), |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            for _ in 0..iters {
                if k == cycles {
                    ls = new();
                    k = 0;
                }
                let t = Instant::now();
                let cmd = black_box(ls.control());
                total += t.elapsed();
                ls.advance(&cmd).expect("plant step");
                k += 1;
            }
            total
        })
    });
}

fn control_step(c: &mut Criterion) {
    bench_mode(c, "rpem");
    bench_mode(c, "model");
}

criterion_group!(benches, control_step);
criterion_main!(benches);

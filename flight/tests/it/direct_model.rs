//! The direct model's two structures on a system with known input gains:
//! Δs_i(t) = T Σ_j G_ij u_j(t−1) + noise, every input excited.

use flight::direct_model::{DirectModel, DirectModelParams, Structure};
use flight::rpem::Orders;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
/// sffr14's degrees of freedom (the reference robot these tests fly).
const N: usize = 14;
use reference::{MatN, VecN};

const T: f64 = 0.004;

/// A diagonally dominant gain with a few prominent cross-terms.
fn gains() -> MatN {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    MatN::from_fn(N, |i, j| {
        let x: f64 = rng.random_range(0.5..1.5);
        if i == j {
            10.0 * x
        } else if (i + 1) % 14 == j {
            -3.0 * x
        } else {
            0.05 * x
        }
    })
}

fn params(structure: Structure) -> DirectModelParams {
    DirectModelParams {
        orders: Orders::from_array([2, 3, 1, 1, 1, 1]),
        prominent: (0..N).map(|i| vec![i, (i + 1) % 14]).collect(),
        r1: 1e-8,
        r2: 1e-10,
        p0: 1e-2,
        p_cap: 1.0,
        variance_forgetting: 0.995,
        period_s: T,
        structure,
        covariance_every: 1,
    }
}

/// Runs `steps` cycles from a prior 20 % off the true gain; returns the
/// model and the last B̂1.
fn identify(structure: Structure, steps: usize) -> (DirectModel, MatN) {
    let g = gains();
    let mut model = DirectModel::new(params(structure), &(g * 0.8)).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut s = VecN::zeros(N);
    let mut u_prev = VecN::zeros(N);
    let mut b1 = MatN::zeros(N);
    for k in 0..steps {
        if k > 0 {
            model.update(&s, &u_prev, true);
        }
        model.predict(&s);
        b1 = *model.b1();
        let u = VecN::from_fn(N, |_| rng.random_range(-1.0..1.0));
        let noise = VecN::from_fn(N, |_| 1e-6 * rng.random_range(-1.0..1.0));
        s += &g * u * T + noise;
        u_prev = u;
    }
    (model, b1)
}

#[test]
fn per_output_has_one_model_per_output() {
    let (model, _) = identify(Structure::PerOutput, 10);
    assert_eq!(model.models.len(), 14);
    assert!(model.inputs_of.iter().all(|i| i.len() == 2));
}

/// The paper's sub-systems: one SISO model of 8 parameters (na 2, nb 3,
/// nc 1, nd 1, nf 1) per prominent (i, j).
#[test]
fn per_pair_has_one_siso_model_per_prominent_pair() {
    let (model, _) = identify(Structure::PerPair, 10);
    assert_eq!(model.models.len(), 28);
    assert!(model.models.iter().all(|m| m.n_inputs() == 1 && m.theta().len() == 8));
    for i in 0..N {
        let m = model.primary[i];
        assert_eq!((model.output_of[m], model.inputs_of[m][0]), (i, i), "output {i}'s primary is its dominant pair");
    }
}

/// Both structures find every prominent gain within 5 % from a prior 20 %
/// off; the known couplings stay as given.
#[test]
fn both_structures_identify_the_prominent_gains() {
    let g = gains();
    for structure in [Structure::PerOutput, Structure::PerPair] {
        let (model, b1) = identify(structure, 4000);
        for i in 0..N {
            for &j in &model.params.prominent[i] {
                let rel = (b1[(i, j)] / (T * g[(i, j)]) - 1.0).abs();
                assert!(rel < 0.05, "{structure:?} ({i}, {j}): {rel:.3} off");
            }
            let k = (i + 5) % 14;
            assert!((b1[(i, k)] - 0.8 * T * g[(i, k)]).abs() < 1e-15, "coupling ({i}, {k}) kept");
        }
        assert_eq!(model.resets(), 0);
    }
}

/// Per pair, each sub-system has its own prediction-error statistics
/// (Table 1); per output, every pair of an output shares its model's.
#[test]
fn table_1_statistics_are_per_pair_only_per_pair() {
    let (pair, _) = identify(Structure::PerPair, 2000);
    let (out, _) = identify(Structure::PerOutput, 2000);
    assert_eq!(pair.stats.len(), 28);
    assert_eq!(out.stats.len(), 14);
    for i in 0..N {
        let ms: Vec<usize> = (0..28).filter(|&m| pair.output_of[m] == i).collect();
        assert_eq!(ms.len(), 2);
        let (a, b) = (pair.stats[ms[0]], pair.stats[ms[1]]);
        assert!(a.n == b.n && a.n > 1000);
        assert_ne!(a.mean, b.mean, "output {i}: the two pairs' errors are their own");
    }
}

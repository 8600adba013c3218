//! A synthetic shear dataset, for want of measurements (the dissertation gives none):
//! samples of a documented ground truth plus Gaussian noise, from a seed.
//!
//! The ground truth (N): the spines catch best with the gripper square to the surface
//! and more on rougher rock,
//! `f_g(α, β, γ, λ) = 80 · (0.25 + 0.75 λ) · exp(−(α² + β²) / (2 · 0.35²)) · (0.7 + 0.3 cos 2γ)`,
//! over α, β ∈ [−0.6, 0.6] rad (tilt about the surface's x and y), γ ∈ [−π/2, π/2] (turn
//! about its normal), λ ∈ [0.2, 1.1]; the measurement noise σ = [`NOISE`] N.

use super::gp::ShearSample;
use worlds::SplitMix64;

/// The ground truth's peak, N (square on λ = 1): section 3.1 has SCALER (10.3 kg) climb
/// with over 3 kg of payload, three grasps holding while a limb moves, so a grasp holds
/// over 130 N / 3 ≈ 43 N with margin to spare; 80 N gives that on rough rock.
pub const AMPLITUDE: f64 = 80.0;

/// The measurement noise of the synthetic data, N.
pub const NOISE: f64 = 2.0;

/// The range of each state the synthetic data spans: `[α, β, γ, λ]` lows and highs.
pub const RANGE: [[f64; 2]; 4] = [[-0.6, 0.6], [-0.6, 0.6], [-std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2], [0.2, 1.1]];

/// The ground truth, N.
pub fn truth(s: &[f64; 4]) -> f64 {
    let [a, b, g, l] = *s;
    AMPLITUDE * (0.25 + 0.75 * l) * (-(a * a + b * b) / (2.0 * 0.35 * 0.35)).exp() * (0.7 + 0.3 * (2.0 * g).cos())
}

/// `n` samples, states uniform in [`RANGE`], shears the truth plus noise (never below 0).
pub fn samples(n: usize, seed: u64) -> Vec<ShearSample> {
    let mut rng = SplitMix64(seed ^ 0x5348_4541_5200_0000);
    (0..n)
        .map(|_| {
            let state: [f64; 4] = std::array::from_fn(|k| RANGE[k][0] + (RANGE[k][1] - RANGE[k][0]) * rng.unit());
            ShearSample { state, shear: (truth(&state) + NOISE * rng.normal()).max(0.0) }
        })
        .collect()
}

/// The comment lines the shipped file carries: what it is and how to make it again.
pub fn header(n: usize, seed: u64) -> Vec<String> {
    vec![
        "SYNTHETIC spine-gripper shear dataset: not measured. chimney ships it for want of".into(),
        "measurements (the dissertation gives none); replace it with yours, same columns.".into(),
        format!("Samples of planners::grasp::synthetic::truth plus Gaussian noise (sigma {NOISE} N), {n} samples, seed {seed}:"),
        "f = 80 (0.25 + 0.75 lambda) exp(-(alpha^2 + beta^2) / (2 0.35^2)) (0.7 + 0.3 cos 2 gamma), N.".into(),
        format!("Regenerate: cargo run --release -- grasp-data --samples {n} --seed {seed} --out robots/scaler/grasp_shear.csv"),
        "Columns: alpha, beta, gamma (gripper rotations about the surface's x, y, z, rad), lambda (surface".into(),
        "friction coefficient), shear (adhesion limit, N).".into(),
    ]
}

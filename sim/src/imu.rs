//! The IMU as the controller reads it: the body's orientation, late by the sensor's
//! latency, turned by a constant bias, a gyro drift that walks at random, and white
//! noise on each reading; all per axis, as a rotation vector applied in the body frame,
//! seeded. Without `[faults]` IMU terms it reads the true orientation.

use nalgebra::{UnitQuaternion, Vector3};
use std::collections::VecDeque;
use worlds::{Faults, SplitMix64};

#[derive(Debug, Clone)]
pub struct Imu {
    rng: SplitMix64,
    noise: f64,
    drift_rate: f64,
    latency: f64,
    bias: Vector3<f64>,
    /// The drift's random walk so far, rad.
    pub drift: Vector3<f64>,
    /// True orientations of the last `latency` s, oldest first: (time, orientation).
    history: VecDeque<(f64, UnitQuaternion<f64>)>,
    last: Option<f64>,
}

impl Imu {
    /// The IMU of a scenario with `faults`, seeded by `seed`.
    pub fn new(faults: &Faults, seed: u64) -> Self {
        let mut rng = SplitMix64(seed ^ 0x14D0_5E75);
        let bias = Vector3::from_fn(|_, _| faults.imu_bias * rng.normal());
        Imu { rng, noise: faults.imu_noise, drift_rate: faults.imu_drift, latency: faults.imu_latency, bias, drift: Vector3::zeros(), history: VecDeque::new(), last: None }
    }

    fn perfect(&self) -> bool {
        self.noise == 0.0 && self.drift_rate == 0.0 && self.latency == 0.0 && self.bias == Vector3::zeros()
    }

    /// The true orientation at run time `t` (every physics step): the drift walks on.
    pub fn sample(&mut self, t: f64, truth: UnitQuaternion<f64>) {
        if self.perfect() {
            self.history.clear();
            self.history.push_back((t, truth));
            return;
        }
        let dt = self.last.map_or(0.0, |l| (t - l).max(0.0));
        self.last = Some(t);
        if self.drift_rate > 0.0 && dt > 0.0 {
            let s = self.drift_rate * dt.sqrt();
            self.drift += Vector3::new(self.rng.normal(), self.rng.normal(), self.rng.normal()) * s;
        }
        self.history.push_back((t, truth));
        // Keep the newest sample at least `latency` old.
        while self.history.len() > 1 && self.history[1].0 <= t - self.latency + 1e-12 {
            self.history.pop_front();
        }
    }

    /// What the IMU reports now.
    pub fn read(&mut self) -> UnitQuaternion<f64> {
        let Some(&(_, q)) = self.history.front() else { return UnitQuaternion::identity() };
        if self.perfect() {
            return q;
        }
        let white = Vector3::new(self.rng.normal(), self.rng.normal(), self.rng.normal()) * self.noise;
        q * UnitQuaternion::from_scaled_axis(self.bias + self.drift + white)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn faults(f: impl FnOnce(&mut Faults)) -> Faults {
        let mut x = Faults::default();
        f(&mut x);
        x
    }

    #[test]
    fn a_perfect_imu_reads_the_truth() {
        let mut imu = Imu::new(&Faults::default(), 1);
        let q = UnitQuaternion::from_euler_angles(0.1, -0.2, 0.3);
        imu.sample(0.0, q);
        assert_eq!(imu.read(), q);
    }

    #[test]
    fn latency_reports_the_orientation_that_long_ago() {
        let mut imu = Imu::new(&faults(|f| f.imu_latency = 0.010), 1);
        for k in 0..=50 {
            imu.sample(k as f64 * 1e-3, UnitQuaternion::from_euler_angles(0.0, 0.0, k as f64 * 1e-3));
        }
        // At 50 ms the reading is the yaw of 40 ms.
        let (_, _, yaw) = imu.read().euler_angles();
        assert!((yaw - 0.040).abs() < 1e-9, "yaw {yaw}");
    }

    #[test]
    fn noise_and_drift_have_their_spread() {
        // White noise: the spread of one axis over many readings is imu_noise.
        let mut imu = Imu::new(&faults(|f| f.imu_noise = 0.01), 3);
        imu.sample(0.0, UnitQuaternion::identity());
        let n = 20_000;
        let xs: Vec<f64> = (0..n).map(|_| imu.read().scaled_axis().x).collect();
        let sd = (xs.iter().map(|x| x * x).sum::<f64>() / n as f64).sqrt();
        assert!((sd - 0.01).abs() < 0.0005, "noise sd {sd}");
        // Drift: after T s a random walk of rate σ has spread σ√T; over 400 walks of 1 s
        // at 1 kHz the RMS of one axis is within 10 % of it.
        let mut sq = 0.0;
        for seed in 0..400 {
            let mut imu = Imu::new(&faults(|f| f.imu_drift = 0.002), seed);
            for k in 0..=1000 {
                imu.sample(k as f64 * 1e-3, UnitQuaternion::identity());
            }
            sq += imu.drift.y * imu.drift.y;
        }
        let rms = (sq / 400.0).sqrt();
        assert!((rms - 0.002).abs() < 0.0002, "drift RMS after 1 s {rms}");
    }
}

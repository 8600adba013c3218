//! The spine gripper's Gaussian process (section 3.4, eq 3.3-3.6; issue #13 item 2),
//! fitted once to the shipped synthetic dataset and judged against the ground truth it
//! was drawn from: the hyperparameters maximise the log marginal likelihood (its
//! gradient is the finite differences' and vanishes there), the fitted noise is the
//! data's, the mean is near the truth, the variance is calibrated and grows away from
//! the data, and the cautious bound (mean − 2σ) lies below the truth. The shipped file is
//! what its documented command writes, and bad datasets are clear errors.

use planners::grasp::{dataset, synthetic, Hyperparameters, ShearGp};
use std::path::Path;

fn shipped() -> std::path::PathBuf {
    Path::new(robots::ROBOTS_DIR).join("scaler/grasp_shear.csv")
}

#[test]
fn the_shipped_dataset_is_what_its_command_writes() {
    // `chimney grasp-data --samples 200 --seed 1` (its header says so).
    let text = std::fs::read_to_string(shipped()).unwrap();
    assert!(text.starts_with("# SYNTHETIC") && text.contains("grasp-data --samples 200 --seed 1"));
    assert_eq!(text, dataset::write(&synthetic::samples(200, 1), &synthetic::header(200, 1)));
    assert_eq!(dataset::read(&shipped()).unwrap().len(), 200);
}

#[test]
fn the_gripper_gp_fits_the_shear_data_as_eq_3_5_and_3_6_predict() {
    let data = dataset::read(&shipped()).unwrap();
    let gp = ShearGp::fit(&data).unwrap();
    let h = gp.hyper;
    println!("σ_f {:.3} N, ℓ {:.3}, σ_n {:.3} N, log p {:.3}", h.sigma_f, h.length, h.sigma_n, gp.log_likelihood);
    // The noise the data was drawn with (2 N), to its sampling spread at n = 200 (5 %).
    assert!((h.sigma_n - synthetic::NOISE).abs() < 0.15 * synthetic::NOISE, "σ_n {}", h.sigma_n);
    // A maximum of the log marginal likelihood: each log-hyperparameter moved ±0.05
    // lowers it, and its gradient there is nil beside its size a step away.
    let at = |d: [f64; 3]| gp.log_likelihood_at(&Hyperparameters { sigma_f: h.sigma_f * d[0].exp(), length: h.length * d[1].exp(), sigma_n: h.sigma_n * d[2].exp() }).unwrap();
    for k in 0..3 {
        for s in [-0.05, 0.05] {
            let mut d = [0.0; 3];
            d[k] = s;
            assert!(at(d) < gp.log_likelihood, "moving parameter {k} by {s} raised log p");
        }
    }
    // The analytic gradient (Rasmussen & Williams eq 5.9) against central differences,
    // away from the optimum.
    let off = Hyperparameters { sigma_f: h.sigma_f * 1.3, length: h.length * 0.7, sigma_n: h.sigma_n * 1.4 };
    let g = gp.log_likelihood_gradient_at(&off).unwrap();
    let e = 1e-5;
    for k in 0..3 {
        let shift = |s: f64| {
            let mut t = [off.sigma_f.ln(), off.length.ln(), off.sigma_n.ln()];
            t[k] += s;
            gp.log_likelihood_at(&Hyperparameters { sigma_f: t[0].exp(), length: t[1].exp(), sigma_n: t[2].exp() }).unwrap()
        };
        let fd = (shift(e) - shift(-e)) / (2.0 * e);
        assert!((g[k] - fd).abs() < 1e-5 * fd.abs().max(1.0), "parameter {k}: {} vs {fd}", g[k]);
    }
    let g0 = gp.log_likelihood_gradient_at(&h).unwrap();
    assert!(g0.iter().all(|x| x.abs() < 1e-3 * g.iter().map(|y| y.abs()).fold(0.0, f64::max)), "gradient at the optimum {g0:?}");
    // At 1000 states the fit never saw: the mean within the noise of the truth, the
    // truth within 2σ of the mean (eq 3.6's σ, the latent function's) at about 95 %, and
    // the cautious bound mean − 2σ below the truth as often.
    let fresh = synthetic::samples(1000, 77);
    let (mut sq, mut within, mut below) = (0.0, 0, 0);
    for s in &fresh {
        let truth = synthetic::truth(&s.state);
        let (mean, var) = gp.predict(&s.state);
        sq += (mean - truth).powi(2);
        within += usize::from((mean - truth).abs() <= 2.0 * var.sqrt());
        below += usize::from(gp.cautious(&s.state, 2.0) <= truth);
    }
    let rms = (sq / fresh.len() as f64).sqrt();
    println!("fresh states: mean {rms:.3} N RMS off the truth, truth within 2σ at {:.1} %, mean − 2σ below it at {:.1} %", within as f64 / 10.0, below as f64 / 10.0);
    // (Measured 1.99 N at the truth's 80 N peak, the data's noise 2 N.)
    assert!(rms < 1.2 * synthetic::NOISE, "RMS {rms} N");
    assert!(within >= 900 && below >= 950, "{within} within 2σ, {below} cautious bounds below the truth, of 1000");
    // Far from the data (rock rougher than any measured, λ = 3), the GP knows less.
    let (_, inside) = gp.predict(&[0.0, 0.0, 0.0, 0.6]);
    let (_, outside) = gp.predict(&[0.0, 0.0, 0.0, 3.0]);
    assert!(outside > 10.0 * inside, "variance {inside} inside the data, {outside} far outside");
    // A grasp's adhesion limit drawn from the posterior: the same seed the same draws,
    // their mean and spread eq 3.5's and 3.6's (standard errors at 4000 draws: 1.6 %
    // of σ for the mean, 2.2 % for σ).
    let state = [0.2, -0.1, 0.4, 0.7];
    let (mean, var) = gp.predict(&state);
    let draws = |seed: u64| -> Vec<f64> {
        let mut rng = worlds::SplitMix64(seed);
        (0..4000).map(|_| gp.draw(&state, &mut rng)).collect()
    };
    let (a, b) = (draws(5), draws(5));
    assert_eq!(a, b);
    let m = a.iter().sum::<f64>() / a.len() as f64;
    let sd = (a.iter().map(|x| (x - m).powi(2)).sum::<f64>() / a.len() as f64).sqrt();
    println!("draws at {state:?}: mean {m:.3} (eq 3.5 {mean:.3}) N, σ {sd:.3} (eq 3.6 {:.3}) N", var.sqrt());
    assert!((m - mean).abs() < 0.07 * var.sqrt() && (sd / var.sqrt() - 1.0).abs() < 0.1);
    // Eq 3.5 at the training states: the mean follows the data, shrunk toward the prior
    // mean by the noise (residuals about σ_n, not zero).
    let resid = (data.iter().map(|s| (gp.predict(&s.state).0 - s.shear).powi(2)).sum::<f64>() / data.len() as f64).sqrt();
    assert!(resid < h.sigma_n && resid > 0.3 * h.sigma_n, "training residual {resid} N");
}

#[test]
fn bad_datasets_name_the_line_and_column() {
    let good = "# a comment\nalpha,beta,gamma,lambda,shear\n0.1,0.0,0.2,0.8,20.0\n0.0,0.1,0.0,0.5,15.0\n-0.1,0.2,0.3,0.9,18.0\n";
    assert_eq!(dataset::parse(good).unwrap().len(), 3);
    // Columns in another order, and an extra one, are read by name.
    let reordered = "shear,lambda,gamma,beta,alpha,note\n20.0,0.8,0.2,0.0,0.1,7\n15.0,0.5,0.0,0.1,0.0,7\n18.0,0.9,0.3,0.2,-0.1,7\n";
    assert_eq!(dataset::parse(reordered).unwrap(), dataset::parse(good).unwrap());
    let err = |t: &str| dataset::parse(t).unwrap_err();
    let (line, m) = err(&good.replace("lambda,", ""));
    assert!(line == 2 && m.contains("no column `lambda`"), "{line} {m}");
    let (line, m) = err(&good.replace("0.0,0.1,0.0,0.5,15.0", "0.0,0.1,NaN,0.5,15.0"));
    assert!(line == 4 && m.contains("column `gamma`") && m.contains("NaN"), "{line} {m}");
    let (line, m) = err(&good.replace("0.0,0.1,0.0,0.5,15.0", "0.0,0.1,0.0,15.0"));
    assert!(line == 4 && m.contains("4 fields"), "{line} {m}");
    let (line, m) = err(&good.replace("15.0\n", "-1.0\n"));
    assert!(line == 4 && m.contains("negative"), "{line} {m}");
    let (_, m) = err("alpha,beta,gamma,lambda,shear\n0.1,0.0,0.2,0.8,20.0\n");
    assert!(m.contains("at least 3"), "{m}");
    // Through a file: the error names it and the line.
    let path = std::env::temp_dir().join(format!("chimney-bad-shear-{}.csv", std::process::id()));
    std::fs::write(&path, good.replace("0.2,0.8,20.0", "0.2,x,20.0")).unwrap();
    let e = dataset::read(&path).unwrap_err().to_string();
    assert!(e.contains(&format!("{}:3", path.display())) && e.contains("column `lambda`"), "{e}");
}

//! Feasible-region maps as PNG (Fig 5.7): the first swept parameter on x (α), the second
//! on y (μ), each grid cell coloured by its outcome. Text is left out (no font is
//! shipped): the axes run from the smallest value at the bottom left; the CSV beside the
//! map has the numbers.

use crate::batch::{PointOutcome, PointResult};
use std::path::Path;

/// Map size, pixels.
pub const WIDTH: u32 = 800;
pub const HEIGHT: u32 = 600;
const MARGIN: u32 = 40;

pub fn outcome_color(o: PointOutcome) -> [u8; 3] {
    match o {
        PointOutcome::Feasible | PointOutcome::Success => [60, 170, 80],
        PointOutcome::InfeasibleForce => [210, 60, 50],
        PointOutcome::InfeasibleKinematics => [150, 150, 150],
        PointOutcome::Failure => [240, 150, 40],
        PointOutcome::Error => [20, 20, 20],
    }
}

/// The two axes: names and sorted distinct values of the first two parameters.
pub fn axes(results: &[PointResult]) -> Option<((String, Vec<f64>), (String, Vec<f64>))> {
    let first = results.first()?;
    let mut names: Vec<&String> = first.params.keys().collect();
    // Fig 5.7's axes first when they are there.
    names.sort_by_key(|n| match n.as_str() {
        "alpha_deg" => 0,
        "mu" => 1,
        _ => 2,
    });
    let values = |n: &str| {
        let mut v: Vec<f64> = results.iter().filter_map(|r| r.params.get(n).copied()).collect();
        v.sort_by(f64::total_cmp);
        v.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
        v
    };
    // Replicate seeds are pooled in a cell, never an axis while another parameter varies.
    if names.len() > 1 {
        names.retain(|n| n.as_str() != "seed");
    }
    let x = names.first()?.to_string();
    let y = names.get(1).map(|s| s.to_string()).unwrap_or_default();
    let (vx, vy) = (values(&x), if y.is_empty() { vec![0.0] } else { values(&y) });
    Some(((x, vx), (y, vy)))
}

/// Draws cells coloured by `color(results in the cell)` and writes the PNG. A cell holds
/// several results when a parameter beyond the two axes varies (replicate seeds).
fn draw(path: &Path, results: &[PointResult], color: impl Fn(&[&PointResult]) -> [u8; 3]) -> std::io::Result<()> {
    let mut img = vec![255u8; (WIDTH * HEIGHT * 3) as usize];
    if let Some(((xn, xs), (yn, ys))) = axes(results) {
        let (pw, ph) = (WIDTH - 2 * MARGIN, HEIGHT - 2 * MARGIN);
        let (cw, ch) = (pw as f64 / xs.len() as f64, ph as f64 / ys.len() as f64);
        let mut cells: std::collections::BTreeMap<(usize, usize), Vec<&PointResult>> = Default::default();
        for r in results {
            let (Some(x), y) = (r.params.get(&xn), r.params.get(&yn).copied().unwrap_or(0.0)) else { continue };
            let Some(i) = xs.iter().position(|v| (v - x).abs() < 1e-12) else { continue };
            let j = ys.iter().position(|v| (v - y).abs() < 1e-12).unwrap_or(0);
            cells.entry((i, j)).or_default().push(r);
        }
        for ((i, j), rs) in cells {
            let c = color(&rs);
            let (x0, x1) = (MARGIN + (i as f64 * cw) as u32, MARGIN + ((i + 1) as f64 * cw) as u32);
            // y grows upward: row 0 at the bottom.
            let (y1, y0) = (HEIGHT - MARGIN - (j as f64 * ch) as u32, HEIGHT - MARGIN - ((j + 1) as f64 * ch) as u32);
            for py in y0..y1.saturating_sub(1) {
                for px in x0..x1.saturating_sub(1) {
                    let k = ((py * WIDTH + px) * 3) as usize;
                    img[k..k + 3].copy_from_slice(&c);
                }
            }
        }
        // Axes.
        for px in MARGIN - 2..WIDTH - MARGIN {
            for py in HEIGHT - MARGIN..HEIGHT - MARGIN + 2 {
                let k = ((py * WIDTH + px) * 3) as usize;
                img[k..k + 3].copy_from_slice(&[0, 0, 0]);
            }
        }
        for py in MARGIN..HEIGHT - MARGIN + 2 {
            for px in MARGIN - 2..MARGIN {
                let k = ((py * WIDTH + px) * 3) as usize;
                img[k..k + 3].copy_from_slice(&[0, 0, 0]);
            }
        }
    }
    let file = std::io::BufWriter::new(std::fs::File::create(path)?);
    let mut enc = png::Encoder::new(file, WIDTH, HEIGHT);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut w = enc.write_header().map_err(std::io::Error::other)?;
    w.write_image_data(&img).map_err(std::io::Error::other)?;
    Ok(())
}

/// The feasible-region map: green feasible (or success), red infeasible-force, grey
/// infeasible-kinematics, orange failure, black error. A cell of several points (the
/// seeds of a `seed` parameter, or any parameter beyond the first two, pooled) is the
/// success-rate map: from orange (none succeeded) to green (all did), black if any point
/// is an error.
pub fn feasibility_map(path: &Path, results: &[PointResult]) -> std::io::Result<()> {
    draw(path, results, |rs| match rs {
        [r] => outcome_color(r.outcome),
        _ if rs.iter().any(|r| r.outcome == PointOutcome::Error) => outcome_color(PointOutcome::Error),
        _ => rate_color(success_rate(rs)),
    })
}

/// The share of `rs` that succeeded (or were feasible).
pub fn success_rate(rs: &[&PointResult]) -> f64 {
    rs.iter().filter(|r| r.outcome.good()).count() as f64 / rs.len().max(1) as f64
}

/// Orange at 0, green at 1, linearly between.
pub fn rate_color(rate: f64) -> [u8; 3] {
    let (a, b) = (outcome_color(PointOutcome::Failure), outcome_color(PointOutcome::Success));
    std::array::from_fn(|k| (a[k] as f64 + rate.clamp(0.0, 1.0) * (b[k] as f64 - a[k] as f64)).round() as u8)
}

/// Where plan and simulation agree: green both good, grey both bad, red planned
/// feasible but failed in simulation, blue planned infeasible but held.
pub fn agreement_map(path: &Path, plan: &[PointResult], sim: &[PointResult]) -> std::io::Result<()> {
    let by_index: std::collections::BTreeMap<usize, &PointResult> = sim.iter().map(|r| (r.index, r)).collect();
    let joined: Vec<PointResult> = plan.iter().filter(|p| by_index.contains_key(&p.index)).cloned().collect();
    draw(path, &joined, |ps| {
        let p = ps[0];
        let s = by_index[&p.index];
        match (p.outcome.good(), s.outcome.good()) {
            (true, true) => [60, 170, 80],
            (false, false) => [150, 150, 150],
            (true, false) => [210, 60, 50],
            (false, true) => [60, 90, 220],
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::batch::PointOutcome::{Failure, Success};
    use worlds::SweepMode;

    fn point(index: usize, x: f64, seed: f64, outcome: PointOutcome) -> PointResult {
        let params = [("imu_noise".to_string(), x), ("seed".to_string(), seed)].into_iter().collect();
        PointResult { index, mode: SweepMode::Simulate, params, outcome, reason: String::new(), metrics: Default::default(), wall_time: 0.0 }
    }

    #[test]
    fn replicate_seeds_shade_a_cell_by_its_success_rate() {
        // Two cells of imu_noise; the seed is never an axis. Cell 0: 2 of 2 succeed;
        // cell 1: 1 of 2.
        let rs = vec![point(0, 0.0, 0.0, Success), point(1, 0.0, 1.0, Success), point(2, 0.01, 0.0, Success), point(3, 0.01, 1.0, Failure)];
        let ((x, xs), (y, _)) = axes(&rs).unwrap();
        assert_eq!((x.as_str(), xs.len(), y.as_str()), ("imu_noise", 2, ""));
        let only_noise = rs.clone();
        assert_eq!(rate_color(1.0), outcome_color(Success));
        assert_eq!(rate_color(0.0), outcome_color(Failure));
        let dir = std::env::temp_dir().join(format!("chimney-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("map.png");
        feasibility_map(&path, &only_noise).unwrap();
        let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&path).unwrap()));
        let mut reader = decoder.read_info().unwrap();
        let mut img = vec![0; reader.output_buffer_size().unwrap()];
        reader.next_frame(&mut img).unwrap();
        let at = |px: u32, py: u32| -> [u8; 3] {
            let k = ((py * WIDTH + px) * 3) as usize;
            [img[k], img[k + 1], img[k + 2]]
        };
        // Left half: all succeeded; right half: half did (the colour halfway).
        assert_eq!(at(WIDTH / 4, HEIGHT / 2), outcome_color(Success));
        assert_eq!(at(3 * WIDTH / 4, HEIGHT / 2), rate_color(0.5));
    }
}

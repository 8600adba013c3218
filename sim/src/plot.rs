//! Feasible-region maps (Fig 5.7), as PNG and SVG: the first swept parameter on x (α),
//! the second on y (μ), each grid cell coloured by its outcome, with axes, tick values, a
//! legend and the sweep's name ([plotters](https://docs.rs/plotters); its text drawn
//! with DejaVu Sans, shipped in `sim/assets/fonts` with its licence, so that a fresh
//! machine needs no system fonts). The CSV beside the map has the numbers.

use crate::batch::{PointOutcome, PointResult};
use plotters::prelude::*;
use std::path::Path;

/// Map size, pixels.
pub const WIDTH: u32 = 900;
pub const HEIGHT: u32 = 600;
/// The legend's column on the right, pixels.
const LEGEND: u32 = 210;
const FONT: &str = "sans-serif";
static DEJAVU_SANS: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");

pub fn outcome_color(o: PointOutcome) -> [u8; 3] {
    match o {
        PointOutcome::Feasible | PointOutcome::Success => [60, 170, 80],
        PointOutcome::InfeasibleForce => [210, 60, 50],
        PointOutcome::InfeasibleKinematics => [150, 150, 150],
        PointOutcome::Failure => [240, 150, 40],
        PointOutcome::Error => [20, 20, 20],
    }
}

/// The legend's words for an outcome.
fn outcome_label(o: PointOutcome) -> &'static str {
    match o {
        PointOutcome::Feasible => "feasible",
        PointOutcome::Success => "success",
        PointOutcome::InfeasibleForce => "infeasible: force",
        PointOutcome::InfeasibleKinematics => "infeasible: kinematics",
        PointOutcome::Failure => "failure (simulated)",
        PointOutcome::Error => "error",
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

/// What a map shows: its title, the axes' names and values, each cell's colour (by the
/// indices of its x and y values) and the legend.
struct Map {
    title: String,
    x: (String, Vec<f64>),
    y: (String, Vec<f64>),
    cells: Vec<((usize, usize), [u8; 3])>,
    legend: Vec<([u8; 3], String)>,
}

/// An axis's name as the dissertation writes it.
fn axis_label(name: &str) -> String {
    match name {
        "alpha_deg" => "α, walls' angle (°)".into(),
        "mu" => "μ, friction coefficient".into(),
        "mu_left" => "μ of the left wall".into(),
        "mu_right" => "μ of the right wall".into(),
        "wall_distance" => "wall distance (m)".into(),
        "payload" => "payload (kg)".into(),
        "imu_noise" => "IMU noise (rad)".into(),
        "packet_corruption" => "packet corruption (share)".into(),
        other => other.into(),
    }
}

/// Cell edges about sorted values: halfway between neighbours, as far out at the ends
/// (a single value: ±0.5).
fn edges(v: &[f64]) -> Vec<f64> {
    match v.len() {
        0 => vec![-0.5, 0.5],
        1 => vec![v[0] - 0.5, v[0] + 0.5],
        n => {
            let mut e = vec![v[0] - 0.5 * (v[1] - v[0])];
            e.extend(v.windows(2).map(|w| 0.5 * (w[0] + w[1])));
            e.push(v[n - 1] + 0.5 * (v[n - 1] - v[n - 2]));
            e
        }
    }
}

fn font_registered() -> Result<(), String> {
    static REGISTERED: std::sync::OnceLock<Result<(), String>> = std::sync::OnceLock::new();
    REGISTERED.get_or_init(|| plotters::style::register_font(FONT, FontStyle::Normal, DEJAVU_SANS).map_err(|_| "the shipped font does not load".to_string())).clone()
}

fn render<DB: DrawingBackend>(root: DrawingArea<DB, plotters::coord::Shift>, map: &Map) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(e)?;
    let root = root.titled(&map.title, (FONT, 22)).map_err(e)?;
    let (plot, legend) = root.split_horizontally(WIDTH - LEGEND);
    let (xe, ye) = (edges(&map.x.1), edges(&map.y.1));
    let one_dimensional = map.y.0.is_empty();
    let mut chart = ChartBuilder::on(&plot)
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(if one_dimensional { 12 } else { 64 })
        .build_cartesian_2d(xe[0]..xe[xe.len() - 1], ye[0]..ye[ye.len() - 1])
        .map_err(e)?;
    let mut mesh = chart.configure_mesh();
    mesh.disable_mesh().x_desc(axis_label(&map.x.0)).label_style((FONT, 14)).axis_desc_style((FONT, 16)).x_labels(map.x.1.len().min(12)).x_label_formatter(&|v| format!("{v:.3}").trim_end_matches('0').trim_end_matches('.').to_string());
    if one_dimensional {
        mesh.y_labels(0);
    } else {
        mesh.y_desc(axis_label(&map.y.0)).y_labels(map.y.1.len().min(12)).y_label_formatter(&|v| format!("{v:.3}").trim_end_matches('0').trim_end_matches('.').to_string());
    }
    mesh.draw().map_err(e)?;
    chart
        .draw_series(map.cells.iter().map(|&((i, j), [r, g, b])| Rectangle::new([(xe[i], ye[j]), (xe[i + 1], ye[j + 1])], RGBColor(r, g, b).filled())))
        .map_err(e)?;
    // Thin white lines between cells.
    chart.draw_series(map.cells.iter().map(|&((i, j), _)| Rectangle::new([(xe[i], ye[j]), (xe[i + 1], ye[j + 1])], WHITE.stroke_width(1)))).map_err(e)?;
    for (k, ([r, g, b], label)) in map.legend.iter().enumerate() {
        let y = 30 + 28 * k as i32;
        legend.draw(&Rectangle::new([(8, y), (26, y + 18)], RGBColor(*r, *g, *b).filled())).map_err(e)?;
        legend.draw(&Text::new(label.clone(), (34, y + 2), (FONT, 15))).map_err(e)?;
    }
    Ok(())
}

/// Writes `map` as a PNG at `path` and as an SVG beside it (same name, `.svg`).
fn write(path: &Path, map: &Map) -> std::io::Result<()> {
    font_registered().map_err(std::io::Error::other)?;
    let mut img = vec![255u8; (WIDTH * HEIGHT * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut img, (WIDTH, HEIGHT)).into_drawing_area();
        render(root.clone(), map).map_err(std::io::Error::other)?;
        root.present().map_err(|e| std::io::Error::other(e.to_string()))?;
    }
    let file = std::io::BufWriter::new(std::fs::File::create(path)?);
    let mut enc = png::Encoder::new(file, WIDTH, HEIGHT);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut w = enc.write_header().map_err(std::io::Error::other)?;
    w.write_image_data(&img).map_err(std::io::Error::other)?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, HEIGHT)).into_drawing_area();
        render(root.clone(), map).map_err(std::io::Error::other)?;
        root.present().map_err(|e| std::io::Error::other(e.to_string()))?;
    }
    std::fs::write(path.with_extension("svg"), svg)
}

/// The map of `results` with cells coloured by `color(results in the cell)`. A cell
/// holds several results when a parameter beyond the two axes varies (replicate seeds).
fn map(title: String, results: &[PointResult], color: impl Fn(&[&PointResult]) -> [u8; 3], legend: Vec<([u8; 3], String)>) -> Map {
    let Some(((xn, xs), (yn, ys))) = axes(results) else {
        return Map { title, x: (String::new(), vec![]), y: (String::new(), vec![]), cells: vec![], legend };
    };
    let mut cells: std::collections::BTreeMap<(usize, usize), Vec<&PointResult>> = Default::default();
    for r in results {
        let (Some(x), y) = (r.params.get(&xn), r.params.get(&yn).copied().unwrap_or(0.0)) else { continue };
        let Some(i) = xs.iter().position(|v| (v - x).abs() < 1e-12) else { continue };
        let j = ys.iter().position(|v| (v - y).abs() < 1e-12).unwrap_or(0);
        cells.entry((i, j)).or_default().push(r);
    }
    let cells = cells.into_iter().map(|(ij, rs)| (ij, color(&rs))).collect();
    Map { title, x: (xn, xs), y: (yn, ys), cells, legend }
}

/// The feasible-region map: green feasible (or success), red infeasible-force, grey
/// infeasible-kinematics, orange failure, black error. A cell of several points (the
/// seeds of a `seed` parameter, or any parameter beyond the first two, pooled) is the
/// success-rate map: from orange (none succeeded) to green (all did), black if any point
/// is an error.
pub fn feasibility_map(path: &Path, name: &str, results: &[PointResult]) -> std::io::Result<()> {
    let pooled = {
        let mut cells = std::collections::BTreeMap::<Vec<u64>, usize>::new();
        if let Some(((xn, _), (yn, _))) = axes(results) {
            for r in results {
                *cells.entry([&xn, &yn].iter().map(|n| r.params.get(*n).copied().unwrap_or(0.0).to_bits()).collect()).or_default() += 1;
            }
        }
        cells.values().any(|&n| n > 1)
    };
    let mut legend: Vec<([u8; 3], String)> = Vec::new();
    if pooled {
        for rate in [1.0, 0.5, 0.0] {
            legend.push((rate_color(rate), format!("{:.0} % succeeded", rate * 100.0)));
        }
    }
    let mut seen: Vec<PointOutcome> = results.iter().map(|r| r.outcome).collect();
    seen.sort();
    seen.dedup();
    for o in seen {
        if !pooled || o == PointOutcome::Error {
            legend.push((outcome_color(o), outcome_label(o).into()));
        }
    }
    let mode = results.first().map_or("", |r| match r.mode {
        worlds::SweepMode::Plan => "planned",
        worlds::SweepMode::Simulate => "simulated",
    });
    let title = format!("{name}: {} points, {mode}", results.len());
    write(
        path,
        &map(
            title,
            results,
            |rs| match rs {
                [r] => outcome_color(r.outcome),
                _ if rs.iter().any(|r| r.outcome == PointOutcome::Error) => outcome_color(PointOutcome::Error),
                _ => rate_color(success_rate(rs)),
            },
            legend,
        ),
    )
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
pub fn agreement_map(path: &Path, name: &str, plan: &[PointResult], sim: &[PointResult]) -> std::io::Result<()> {
    let by_index: std::collections::BTreeMap<usize, &PointResult> = sim.iter().map(|r| (r.index, r)).collect();
    let joined: Vec<PointResult> = plan.iter().filter(|p| by_index.contains_key(&p.index)).cloned().collect();
    const AGREE: [([u8; 3], &str); 4] = [([60, 170, 80], "both good"), ([150, 150, 150], "both bad"), ([210, 60, 50], "planned, failed in sim"), ([60, 90, 220], "infeasible, held in sim")];
    let legend = AGREE.iter().map(|(c, l)| (*c, l.to_string())).collect();
    let title = format!("{name}: plan vs simulation, {} points", joined.len());
    write(
        path,
        &map(
            title,
            &joined,
            |ps| {
                let p = ps[0];
                let s = by_index[&p.index];
                match (p.outcome.good(), s.outcome.good()) {
                    (true, true) => AGREE[0].0,
                    (false, false) => AGREE[1].0,
                    (true, false) => AGREE[2].0,
                    (false, true) => AGREE[3].0,
                }
            },
            legend,
        ),
    )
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
        feasibility_map(&path, "noise", &only_noise).unwrap();
        let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&path).unwrap()));
        let mut reader = decoder.read_info().unwrap();
        let mut img = vec![0; reader.output_buffer_size().unwrap()];
        reader.next_frame(&mut img).unwrap();
        assert_eq!((reader.info().width, reader.info().height), (WIDTH, HEIGHT));
        // Where each colour is: the mean x of its pixels inside the plot (the legend's
        // swatches are right of it).
        let mean_x = |c: [u8; 3]| {
            let (mut sum, mut n) = (0u64, 0u64);
            for py in 0..HEIGHT {
                for px in 0..WIDTH - LEGEND {
                    let k = ((py * WIDTH + px) * 3) as usize;
                    if img[k..k + 3] == c {
                        sum += px as u64;
                        n += 1;
                    }
                }
            }
            (n > 0).then(|| sum as f64 / n as f64)
        };
        // Left cell: all succeeded; right cell: half did (the colour halfway).
        let (all, half) = (mean_x(outcome_color(Success)).expect("the all-success cell"), mean_x(rate_color(0.5)).expect("the half cell"));
        assert!(all < (WIDTH - LEGEND) as f64 / 2.0 && half > (WIDTH - LEGEND) as f64 / 2.0, "{all} {half}");
        // Text is drawn: axis name, tick values, legend and title, in the SVG as text and
        // in the PNG as dark pixels (the shipped font) beside the axes.
        let svg = std::fs::read_to_string(path.with_extension("svg")).unwrap();
        for text in ["IMU noise (rad)", "0.01", "100 % succeeded", "50 % succeeded", "noise: 4 points, simulated"] {
            assert!(svg.contains(text), "the SVG lacks `{text}`");
        }
        let dark = img.chunks(3).filter(|p| p.iter().all(|&v| v < 80)).count();
        assert!(dark > 500, "only {dark} dark pixels: no text?");
    }

    #[test]
    fn cell_edges_lie_halfway_between_values() {
        assert_eq!(edges(&[0.0, 1.0, 3.0]), vec![-0.5, 0.5, 2.0, 4.0]);
        assert_eq!(edges(&[2.0]), vec![1.5, 2.5]);
    }
}

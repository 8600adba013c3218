//! A flight of stairs on the ground: the terrain the coupled planner walks up in
//! Fig 5.12 (top left) and section 5.2.4.1 of the dissertation. It is given by its first
//! riser's place, the steps' rise and run, and how many there are, and expands on load
//! into one box a step (`<name>/<k>`, step `k` from the ground up to its tread at
//! `(k + 1) rise`), so that the simulator's colliders, the contact surfaces (each tread
//! a box's top, the ground cut around the flight's footprint) and the stance's footholds
//! treat its steps as any obstacle.

use crate::geometry::Pose;
use crate::world::Obstacle;
use crate::WorldError;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Most steps a flight may have.
pub const MAX_STEPS: usize = 50;

#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Stairs {
    pub name: String,
    /// Where the first riser stands along x, m; the flight climbs toward +x.
    pub x: f64,
    /// Middle of the flight across, m.
    #[serde(default)]
    pub y: f64,
    /// Width across (along y), m.
    pub width: f64,
    /// Height of each step above the one before, m.
    pub rise: f64,
    /// Depth of each tread along x, m.
    pub run: f64,
    /// Number of steps.
    pub count: usize,
    pub mu: f64,
}

impl Stairs {
    /// The flight's steps as boxes standing on the ground at height `ground`; `path`
    /// and `index` name the field in errors.
    pub fn obstacles(&self, path: &Path, index: usize, ground: f64) -> Result<Vec<Obstacle>, WorldError> {
        let field = |f: &str| format!("stairs[{index}] ({}).{f}", self.name);
        let bad = |f: &str, m: String| Err(WorldError::invalid(path, field(f), m));
        if !(self.rise > 0.0 && self.rise <= 0.5) {
            return bad("rise", format!("{}: a step rises more than 0 and at most 0.5 m", self.rise));
        }
        if !(self.run > 0.0 && self.run <= 5.0) {
            return bad("run", format!("{}: a tread is more than 0 and at most 5 m deep", self.run));
        }
        if !(self.width > 0.0 && self.width <= 50.0) {
            return bad("width", format!("{}: must be more than 0 and at most 50 m", self.width));
        }
        if !(1..=MAX_STEPS).contains(&self.count) {
            return bad("count", format!("{}: a flight has 1 to {MAX_STEPS} steps", self.count));
        }
        if !(self.x.is_finite() && self.y.is_finite()) {
            return bad("x/y", "must be finite".into());
        }
        if !(self.mu.is_finite() && self.mu >= 0.0) {
            return bad("mu", format!("friction coefficient {} must be finite and >= 0", self.mu));
        }
        Ok((0..self.count)
            .map(|k| {
                let top = (k + 1) as f64 * self.rise;
                Obstacle {
                    name: format!("{}/{k}", self.name),
                    pose: Pose { position: [self.x + (k as f64 + 0.5) * self.run, self.y, ground + 0.5 * top], rpy_deg: [0.0; 3] },
                    size: [self.run, self.width, top],
                    mu: self.mu,
                }
            })
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use crate::World;
    use std::path::Path;

    fn world(text: &str) -> Result<World, crate::WorldError> {
        let mut w: World = toml::from_str(text).unwrap();
        w.expand_and_validate(Path::new("w.toml")).map(|_| w)
    }

    #[test]
    fn a_flight_is_its_treads_and_the_ground_around_it() {
        let w = world("[ground]\nmu = 0.8\n[[stairs]]\nname = \"flight\"\nx = 0.5\nwidth = 1.2\nrise = 0.04\nrun = 0.3\ncount = 3\nmu = 0.9\n").unwrap();
        assert_eq!(w.obstacles.len(), 3);
        let treads: Vec<_> = w.contact_surfaces().into_iter().filter(|s| s.name.ends_with("/top")).collect();
        assert_eq!(treads.len(), 3);
        for (k, t) in treads.iter().enumerate() {
            assert!((t.normal.z - 1.0).abs() < 1e-12);
            assert_eq!(t.mu, 0.9);
            for c in &t.polygon {
                assert!((c.z - 0.04 * (k + 1) as f64).abs() < 1e-12, "tread {k} at {}", c.z);
                assert!(c.x >= 0.5 + 0.3 * k as f64 - 1e-12 && c.x <= 0.5 + 0.3 * (k + 1) as f64 + 1e-12);
                assert!(c.y.abs() <= 0.6 + 1e-12);
            }
        }
        // The ground under the flight is not stood on; beside and before it is.
        let ground: Vec<_> = w.contact_surfaces().into_iter().filter(|s| s.name.starts_with("ground")).collect();
        let on = |x: f64, y: f64| ground.iter().any(|g| (g.polygon[0].x..=g.polygon[2].x).contains(&x) && (g.polygon[0].y..=g.polygon[2].y).contains(&y));
        assert!(on(0.3, 0.0) && on(0.8, 0.9) && !on(0.8, 0.0) && !on(1.3, 0.5));
        // Expanding again (a sweep rebuilds the world) finds its own steps.
        let mut again = w.clone();
        again.expand_and_validate(Path::new("w.toml")).unwrap();
        assert_eq!(again.obstacles.len(), 3);
    }

    #[test]
    fn bad_flights_name_their_field() {
        let base = |field: &str| format!("[[stairs]]\nname = \"s\"\nx = 0.5\nwidth = 1.0\n{field}\n");
        for (fields, named) in [
            ("rise = 0.0\nrun = 0.3\ncount = 2\nmu = 1.0", "stairs[0] (s).rise"),
            ("rise = 0.05\nrun = -0.3\ncount = 2\nmu = 1.0", "stairs[0] (s).run"),
            ("rise = 0.05\nrun = 0.3\ncount = 0\nmu = 1.0", "stairs[0] (s).count"),
            ("rise = 0.05\nrun = 0.3\ncount = 2\nmu = -1.0", "stairs[0] (s).mu"),
            ("rise = nan\nrun = 0.3\ncount = 2\nmu = 1.0", "stairs[0] (s).rise"),
        ] {
            let e = world(&base(fields)).unwrap_err().to_string();
            assert!(e.contains("w.toml") && e.contains(named), "{fields}: {e}");
        }
        let clash = "[[obstacles]]\nname = \"s/0\"\npose = { position = [0, 0, 0] }\nsize = [0.1, 0.1, 0.1]\nmu = 1.0\n";
        let e = world(&format!("{clash}{}", base("rise = 0.05\nrun = 0.3\ncount = 2\nmu = 1.0"))).unwrap_err().to_string();
        assert!(e.contains("stairs[0] (s).name") && e.contains("s/0"), "{e}");
    }
}

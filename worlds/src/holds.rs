//! Climbing holds (section 3.1: SCALER on a bouldering wall): boxes standing out of a
//! wall's face, each with its friction and surface, written one by one (`[[holds]]`) or
//! scattered from a seed and a density (`[hold_field]`). The simulator builds their
//! colliders from [`Hold::placement`]; the planners grasp the face each offers
//! ([`Hold::grasp_face`], listed by `World::contact_surfaces`).

use crate::geometry::Face;
use crate::rng::SplitMix64;
use crate::world::World;
use crate::WorldError;
use nalgebra::{Point3, Rotation3, Unit, Vector3};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// What a hold's face is like to a spine gripper (section 3.4: the spines catch on the
/// asperities of rough rock; a smooth face gives them little to hold).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum HoldSurface {
    #[default]
    Rough,
    Smooth,
}

/// A box standing out of a wall's face, in the wall's face coordinates.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Hold {
    /// Its name in contact surfaces and results; `hold<i>` if absent.
    #[serde(default)]
    pub name: String,
    pub wall: String,
    /// Centre along the face and up it, m.
    pub u: f64,
    pub v: f64,
    /// Extents along the face, up it and out of it (before `angle_deg`), m.
    pub size: [f64; 3],
    /// Turned about the face's normal, degrees (counter-clockwise seen from the free side).
    #[serde(default)]
    pub angle_deg: f64,
    /// Its outer face tilted about its along axis, degrees: positive turns the face up
    /// (an incut edge, a jug, that a foot or gripper can press down on), negative down
    /// (an undercling). The hold is then a box sunk into the wall far enough that no
    /// edge of it stands off the face; its outer face's centre stays `size[2]` out.
    #[serde(default)]
    pub tilt_deg: f64,
    pub mu: f64,
    #[serde(default)]
    pub surface: HoldSurface,
}

/// Holds scattered over a rectangle of a wall's face: `round(density · area)` of them,
/// centres uniform and at least `spacing` apart, sizes and friction uniform in their
/// ranges, a share `smooth` of them smooth, turned by up to ±`max_angle_deg`; the same
/// `seed` gives the same holds.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct HoldField {
    pub wall: String,
    /// `[low, high]` along the face and up it, m.
    pub u: [f64; 2],
    pub v: [f64; 2],
    /// Holds per m² of the rectangle.
    pub density: f64,
    /// Smallest and largest extents `[along, up, out]`, m.
    pub size: [[f64; 3]; 2],
    /// `[low, high]` friction coefficient.
    pub mu: [f64; 2],
    #[serde(default)]
    pub smooth: f64,
    /// Smallest distance between two holds' centres, m.
    #[serde(default = "default_spacing")]
    pub spacing: f64,
    #[serde(default)]
    pub max_angle_deg: f64,
    /// `[low, high]` tilt of the holds' faces (see [`Hold::tilt_deg`]), degrees;
    /// `[0, 0]` (the default) draws none.
    #[serde(default)]
    pub tilt_deg: [f64; 2],
    #[serde(default)]
    pub seed: u64,
}

/// The most a hold's face may tilt, degrees (beyond it the face looks along the wall).
pub const MAX_TILT_DEG: f64 = 60.0;

fn default_spacing() -> f64 {
    0.1
}

impl Hold {
    /// The wall face it stands on, and the box's centre, half extents and axes (along,
    /// up, out: its outer face is at `centre + axes·z · half[2]`, normal `axes·z`).
    pub fn placement(&self, world: &World) -> Option<(Face, Point3<f64>, [f64; 3], Rotation3<f64>)> {
        let face = world.walls[world.wall_index(&self.wall)?].face()?;
        let turn = Rotation3::from_axis_angle(&Unit::new_unchecked(face.normal), self.angle_deg.to_radians());
        let along = turn * face.u;
        // Tilting up turns the outer normal toward the face's up direction.
        let tilt = Rotation3::from_axis_angle(&Unit::new_normalize(along), -self.tilt_deg.to_radians());
        let axes = Rotation3::from_basis_unchecked(&[along, tilt * turn * face.v, tilt * face.normal]);
        let mut half = self.size.map(|s| 0.5 * s);
        let top = face.point(self.u, self.v, self.size[2]);
        // Sunk in by what its tilted lower (or upper) edge would otherwise leave open.
        let t = self.tilt_deg.to_radians();
        half[2] = 0.5 * (self.size[2] + half[1] * t.sin().abs()) / t.cos();
        Some((face, top - axes * Vector3::z() * half[2], half, axes))
    }

    /// The face a gripper grasps: the hold's outer face, corners counter-clockwise seen
    /// from the free side, and its outward normal.
    pub fn grasp_face(&self, world: &World) -> Option<(Vec<Point3<f64>>, Vector3<f64>)> {
        let (_, centre, half, axes) = self.placement(world)?;
        let (a, b, n) = (axes * Vector3::x() * half[0], axes * Vector3::y() * half[1], axes * Vector3::z());
        let top = centre + n * half[2];
        Some((vec![top - a - b, top + a - b, top + a + b, top - a + b], n))
    }

    /// The corners of its footprint on the face, in face coordinates.
    fn footprint(&self) -> [(f64, f64); 4] {
        let (c, s) = (self.angle_deg.to_radians().cos(), self.angle_deg.to_radians().sin());
        let (hu, hv) = (0.5 * self.size[0], 0.5 * self.size[1]);
        [(-hu, -hv), (hu, -hv), (hu, hv), (-hu, hv)].map(|(x, y)| (self.u + c * x - s * y, self.v + s * x + c * y))
    }
}

impl HoldField {
    /// Its holds, named `hold<k>` from `first`, each wholly on `face`.
    fn holds(&self, path: &Path, first: usize, face: &Face) -> Result<Vec<Hold>, WorldError> {
        let area = (self.u[1] - self.u[0]) * (self.v[1] - self.v[0]);
        let count = (self.density * area).round() as usize;
        let mut rng = SplitMix64(self.seed ^ 0x4801_D5F1_E1D0_0000);
        let lerp = |rng: &mut SplitMix64, r: [f64; 2]| r[0] + (r[1] - r[0]) * rng.unit();
        let mut out: Vec<Hold> = Vec::with_capacity(count);
        let mut tries = 0;
        while out.len() < count {
            tries += 1;
            if tries > 1000 * count.max(1) {
                return Err(WorldError::invalid(path, "hold_field", format!("only {} of {count} holds fit {} m apart in the rectangle: lower `density` or `spacing`", out.len(), self.spacing)));
            }
            let (u, v) = (lerp(&mut rng, self.u), lerp(&mut rng, self.v));
            if out.iter().any(|h| (h.u - u).hypot(h.v - v) < self.spacing) {
                continue;
            }
            let size = [0, 1, 2].map(|k| lerp(&mut rng, [self.size[0][k], self.size[1][k]]));
            let mu = lerp(&mut rng, self.mu);
            let surface = if rng.unit() < self.smooth { HoldSurface::Smooth } else { HoldSurface::Rough };
            let angle_deg = self.max_angle_deg * rng.symmetric();
            // (Drawn only when asked for, so that fields without it stay as they were.)
            let tilt_deg = if self.tilt_deg == [0.0, 0.0] { 0.0 } else { lerp(&mut rng, self.tilt_deg) };
            let hold = Hold { name: format!("hold{}", first + out.len()), wall: self.wall.clone(), u, v, size, angle_deg, tilt_deg, mu, surface };
            if hold.footprint().iter().all(|&(u, v)| face.contains(u, v)) {
                out.push(hold);
            }
        }
        Ok(out)
    }

    fn validate(&self, path: &Path, world: &World) -> Result<(), WorldError> {
        let f = |x: &str| format!("hold_field.{x}");
        let Some(wall) = world.wall_index(&self.wall) else {
            return Err(WorldError::invalid(path, f("wall"), format!("no wall named `{}`", self.wall)));
        };
        let face = world.walls[wall].face().expect("validated");
        if !(self.u[0] < self.u[1] && self.v[0] < self.v[1]) || !face.contains(self.u[0], self.v[0]) || !face.contains(self.u[1], self.v[1]) {
            return Err(WorldError::invalid(path, f("u/v"), format!("must be [low, high] ranges inside wall `{}`'s face (±{} m along, 0..{} m up)", self.wall, 0.5 * face.width, face.height)));
        }
        if !(self.density > 0.0 && self.density.is_finite()) {
            return Err(WorldError::invalid(path, f("density"), "must be a positive number of holds per m²"));
        }
        if !(0..3).all(|k| self.size[0][k] > 0.0 && self.size[0][k] <= self.size[1][k] && self.size[1][k].is_finite()) {
            return Err(WorldError::invalid(path, f("size"), "must be [smallest, largest] positive extents with smallest <= largest"));
        }
        if !(self.mu[0] >= 0.0 && self.mu[0] <= self.mu[1] && self.mu[1].is_finite()) {
            return Err(WorldError::invalid(path, f("mu"), "must be [low, high] friction coefficients, 0 <= low <= high"));
        }
        if !(0.0..=1.0).contains(&self.smooth) {
            return Err(WorldError::invalid(path, f("smooth"), "must be a share in [0, 1]"));
        }
        if !(self.spacing >= 0.0 && self.spacing.is_finite()) || !(0.0..=90.0).contains(&self.max_angle_deg) {
            return Err(WorldError::invalid(path, f("spacing/max_angle_deg"), "spacing must be >= 0 m and max_angle_deg in [0, 90]"));
        }
        if !(self.tilt_deg[0] <= self.tilt_deg[1] && self.tilt_deg.iter().all(|t| t.abs() <= MAX_TILT_DEG)) {
            return Err(WorldError::invalid(path, f("tilt_deg"), format!("must be [low, high] degrees with low <= high, each within ±{MAX_TILT_DEG}")));
        }
        let steepest = self.tilt_deg.iter().fold(0.0f64, |a, t| a.max(t.abs())).to_radians();
        if self.size[0][2] <= 0.5 * self.size[1][1] * steepest.sin() {
            return Err(WorldError::invalid(path, f("size"), "the shallowest hold tilted the most would sink its face's edge into the wall: deepen the holds or tilt them less"));
        }
        Ok(())
    }
}

impl World {
    /// Scatters the hold field's holds after the listed ones, names the unnamed, and
    /// checks every hold: on a wall, inside its face, of positive size and sane friction.
    pub(crate) fn expand_and_validate_holds(&mut self, path: &Path) -> Result<(), WorldError> {
        if let Some(field) = &self.hold_field {
            field.validate(path, self)?;
            let face = self.walls[self.wall_index(&field.wall).expect("validated")].face().expect("validated");
            let more = field.holds(path, self.holds.len(), &face)?;
            self.holds.extend(more);
        }
        for (i, h) in self.holds.iter_mut().enumerate() {
            if h.name.is_empty() {
                h.name = format!("hold{i}");
            }
        }
        for (i, h) in self.holds.iter().enumerate() {
            let f = |x: &str| format!("holds[{i}] ({}).{x}", h.name);
            if self.holds[..i].iter().any(|o| o.name == h.name) {
                return Err(WorldError::invalid(path, f("name"), "two holds have this name"));
            }
            let Some(wall) = self.wall_index(&h.wall) else {
                return Err(WorldError::invalid(path, f("wall"), format!("no wall named `{}`", h.wall)));
            };
            if !h.size.iter().all(|s| *s > 0.0 && s.is_finite()) {
                return Err(WorldError::invalid(path, f("size"), "extents must be positive"));
            }
            if !(h.tilt_deg.abs() <= MAX_TILT_DEG) {
                return Err(WorldError::invalid(path, f("tilt_deg"), format!("{}: a face tilts at most ±{MAX_TILT_DEG} degrees", h.tilt_deg)));
            }
            if h.size[2] <= 0.5 * h.size[1] * h.tilt_deg.to_radians().sin().abs() {
                return Err(WorldError::invalid(path, f("tilt_deg"), format!("tilted {}°, the face's edge would sink into the wall: a hold {} m up its face needs to stand more than {:.4} m out", h.tilt_deg, h.size[1], 0.5 * h.size[1] * h.tilt_deg.to_radians().sin().abs())));
            }
            if !(h.mu.is_finite() && h.mu >= 0.0) {
                return Err(WorldError::invalid(path, f("mu"), format!("friction coefficient {} must be finite and >= 0", h.mu)));
            }
            let face = self.walls[wall].face().expect("validated");
            if let Some((u, v)) = h.footprint().into_iter().find(|&(u, v)| !face.contains(u, v)) {
                return Err(WorldError::invalid(path, f("u/v"), format!("the hold reaches ({u:.3}, {v:.3}) m, outside wall `{}`'s face (±{} m along, 0..{} m up)", h.wall, 0.5 * face.width, face.height)));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wall(extra: &str) -> Result<World, WorldError> {
        let mut w: World = toml::from_str(&format!("[[walls]]\nname = \"climb\"\npoint = [0.0, 0.3, 0.0]\nnormal = [0.0, -1.0, 0.0]\nwidth = 1.0\nheight = 2.0\nmu = 0.8\n\n{extra}")).unwrap();
        w.expand_and_validate(Path::new("w.toml")).map(|()| w)
    }

    #[test]
    fn a_hold_stands_out_of_its_wall_and_offers_its_outer_face() {
        let w = wall("[[holds]]\nwall = \"climb\"\nu = 0.1\nv = 0.8\nsize = [0.08, 0.04, 0.03]\nangle_deg = 90.0\nmu = 0.9\nsurface = \"smooth\"\n").unwrap();
        let h = &w.holds[0];
        assert_eq!((h.name.as_str(), h.surface), ("hold0", HoldSurface::Smooth));
        let (face, centre, half, _) = h.placement(&w).unwrap();
        // Out of the face (−y) by half its depth.
        assert!((centre - face.point(0.1, 0.8, 0.015)).norm() < 1e-12 && (centre.y - (0.3 - 0.015)).abs() < 1e-12);
        assert_eq!(half, [0.04, 0.02, 0.015]);
        let (corners, normal) = h.grasp_face(&w).unwrap();
        assert!((normal - Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-12);
        // Turned 90°: 4 cm along the face, 8 cm up it, all 3 cm out.
        let (us, vs): (Vec<f64>, Vec<f64>) = corners.iter().map(|p| { let (u, v, wv) = face.coordinates(p); assert!((wv - 0.03).abs() < 1e-12); (u, v) }).unzip();
        let span = |xs: &[f64]| xs.iter().cloned().fold(f64::MIN, f64::max) - xs.iter().cloned().fold(f64::MAX, f64::min);
        assert!((span(&us) - 0.04).abs() < 1e-12 && (span(&vs) - 0.08).abs() < 1e-12, "{us:?} {vs:?}");
        // Counter-clockwise seen from the free side: (b − a) × (c − b) along the normal.
        let turn = (corners[1] - corners[0]).cross(&(corners[2] - corners[1]));
        assert!(turn.dot(&normal) > 0.0);
    }

    #[test]
    fn a_tilted_hold_turns_its_face_up_and_sinks_its_box_into_the_wall() {
        // 30° up: the face's normal leans toward the wall's up direction by 30°, its
        // centre still 4 cm out; every corner of the box's back is in the wall, the
        // face's lower edge out of it.
        let w = wall("[[holds]]\nwall = \"climb\"\nu = 0.0\nv = 1.0\nsize = [0.08, 0.06, 0.04]\ntilt_deg = 30.0\nmu = 0.9\n").unwrap();
        let (face, centre, half, axes) = w.holds[0].placement(&w).unwrap();
        let (corners, normal) = w.holds[0].grasp_face(&w).unwrap();
        assert!((normal.dot(&face.v) - 0.5).abs() < 1e-12 && (normal.dot(&face.normal) - 0.75f64.sqrt()).abs() < 1e-12, "{normal:?}");
        let mid = corners.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / 4.0;
        assert!((face.coordinates(&Point3::from(mid)).2 - 0.04).abs() < 1e-12);
        for c in &corners {
            assert!(face.coordinates(c).2 > 0.0, "a face corner in the wall: {c:?}");
        }
        for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            let back = centre + axes * Vector3::new(a * half[0], b * half[1], -half[2]);
            assert!(face.coordinates(&back).2 <= 1e-12, "the back stands off the wall at {back:?}");
        }
        let e = wall("[[holds]]\nwall = \"climb\"\nu = 0.0\nv = 1.0\nsize = [0.08, 0.06, 0.01]\ntilt_deg = 40.0\nmu = 0.9\n").unwrap_err().to_string();
        assert!(e.contains("w.toml") && e.contains("holds[0] (hold0).tilt_deg"), "{e}");
        let field = |tilt: &str, size: &str| wall(&format!("[hold_field]\nwall = \"climb\"\nu = [-0.4, 0.4]\nv = [0.2, 1.8]\ndensity = 5.0\nsize = {size}\nmu = [0.5, 1.0]\ntilt_deg = {tilt}\n"));
        let e = field("[20.0, 10.0]", "[[0.04, 0.03, 0.03], [0.1, 0.06, 0.05]]").unwrap_err().to_string();
        assert!(e.contains("hold_field.tilt_deg"), "{e}");
        let e = field("[0.0, 50.0]", "[[0.04, 0.03, 0.01], [0.1, 0.06, 0.05]]").unwrap_err().to_string();
        assert!(e.contains("hold_field.size"), "{e}");
        let tilted = field("[10.0, 30.0]", "[[0.04, 0.03, 0.03], [0.1, 0.06, 0.05]]").unwrap();
        assert!(tilted.holds.iter().all(|h| (10.0..=30.0).contains(&h.tilt_deg)), "the field draws its tilts in range");
    }

    #[test]
    fn a_hold_field_is_the_same_for_the_same_seed_and_keeps_its_spacing() {
        let field = |seed: u64| wall(&format!("[hold_field]\nwall = \"climb\"\nu = [-0.4, 0.4]\nv = [0.2, 1.8]\ndensity = 20.0\nsize = [[0.04, 0.03, 0.02], [0.1, 0.06, 0.05]]\nmu = [0.5, 1.0]\nsmooth = 0.25\nspacing = 0.12\nmax_angle_deg = 30.0\nseed = {seed}\n")).unwrap();
        let (a, b, c) = (field(3), field(3), field(4));
        assert_eq!(a.holds.len(), 26, "round(20 · 0.8 · 1.6)");
        let key = |w: &World| w.holds.iter().map(|h| format!("{:?}", (h.u, h.v, h.size, h.mu, h.surface, h.angle_deg))).collect::<Vec<_>>();
        assert_eq!(key(&a), key(&b));
        assert_ne!(key(&a), key(&c));
        for (i, h) in a.holds.iter().enumerate() {
            assert!((-0.4..=0.4).contains(&h.u) && (0.2..=1.8).contains(&h.v) && (0.5..=1.0).contains(&h.mu) && h.angle_deg.abs() <= 30.0);
            assert!(a.holds[..i].iter().all(|o| (o.u - h.u).hypot(o.v - h.v) >= 0.12));
        }
        let smooth = a.holds.iter().filter(|h| h.surface == HoldSurface::Smooth).count();
        assert!((2..=12).contains(&smooth), "{smooth} of 26 smooth at a share of 0.25");
    }

    #[test]
    fn the_shipped_bouldering_walls_carry_their_holds() {
        // worlds/worlds/bouldering_{wall,slab}.toml: round(8 · 1.4 · 2.2) = 25 holds each,
        // every grasp face on its wall's side, standing out of the face by the hold's depth.
        for (file, lean) in [("bouldering_wall.toml", 0.0), ("bouldering_slab.toml", 10.0f64)] {
            let w = World::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("worlds").join(file)).unwrap();
            assert_eq!(w.holds.len(), 25, "{file}");
            let face = w.walls[0].face().unwrap();
            assert!((face.normal.z.asin().to_degrees() - lean).abs() < 1e-3, "{file}: {:?}", face.normal);
            let grasps: Vec<_> = w.contact_surfaces().into_iter().filter(|s| s.kind == crate::SurfaceKind::Hold).collect();
            assert_eq!(grasps.len(), 25);
            for (g, h) in grasps.iter().zip(&w.holds) {
                for p in &g.polygon {
                    let (u, v, out) = face.coordinates(p);
                    assert!(face.contains(u, v) && (out - h.size[2]).abs() < 1e-12, "{file} {}: ({u}, {v}, {out})", h.name);
                }
                assert!((g.normal - face.normal).norm() < 1e-12 && g.mu == h.mu);
            }
        }
    }

    #[test]
    fn bad_holds_name_their_field() {
        let e = wall("[[holds]]\nwall = \"climb\"\nu = 0.48\nv = 0.8\nsize = [0.08, 0.04, 0.03]\nmu = 0.9\n").unwrap_err().to_string();
        assert!(e.contains("w.toml") && e.contains("holds[0] (hold0).u/v") && e.contains("outside wall `climb`"), "{e}");
        let e = wall("[[holds]]\nwall = \"nope\"\nu = 0.0\nv = 0.8\nsize = [0.08, 0.04, 0.03]\nmu = 0.9\n").unwrap_err().to_string();
        assert!(e.contains("holds[0] (hold0).wall") && e.contains("nope"), "{e}");
        let e = wall("[[holds]]\nwall = \"climb\"\nu = 0.0\nv = 0.8\nsize = [0.08, 0.0, 0.03]\nmu = 0.9\n").unwrap_err().to_string();
        assert!(e.contains("holds[0] (hold0).size"), "{e}");
        let e = wall("[hold_field]\nwall = \"climb\"\nu = [-0.4, 0.4]\nv = [0.2, 1.8]\ndensity = 500.0\nsize = [[0.04, 0.03, 0.02], [0.1, 0.06, 0.05]]\nmu = [0.5, 1.0]\nspacing = 0.12\n").unwrap_err().to_string();
        assert!(e.contains("hold_field") && e.contains("lower `density` or `spacing`"), "{e}");
        let e = wall("[hold_field]\nwall = \"climb\"\nu = [-0.4, 0.7]\nv = [0.2, 1.8]\ndensity = 5.0\nsize = [[0.04, 0.03, 0.02], [0.1, 0.06, 0.05]]\nmu = [0.5, 1.0]\n").unwrap_err().to_string();
        assert!(e.contains("hold_field.u/v"), "{e}");
    }
}

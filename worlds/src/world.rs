//! World elements and their TOML form.

use crate::geometry::{Face, Pose};
use crate::WorldError;
use nalgebra::{Point3, Rotation3, Vector3};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A world: everything the robot can touch. Units SI, z up.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct World {
    /// Optional ground plane.
    pub ground: Option<Ground>,
    /// A pair of walls described by their distance and horizontal angle (section 5.1.5.3);
    /// expanded into `walls` named `left` and `right` on load.
    pub chimney: Option<Chimney>,
    #[serde(default)]
    pub walls: Vec<Wall>,
    /// Closed shafts of planar faces ([`crate::Tube`]); each face expanded into a wall
    /// named `<tube>/<k>` on load.
    #[serde(default)]
    pub tubes: Vec<crate::Tube>,
    /// Planar faces sharing vertices ([`crate::Mesh`]); each face expanded into a wall
    /// named `<mesh>/<k>` cut to its polygon on load.
    #[serde(default)]
    pub meshes: Vec<crate::Mesh>,
    /// Boxes standing out of a wall.
    #[serde(default)]
    pub steps: Vec<Step>,
    /// Boxes between the walls.
    #[serde(default)]
    pub obstacles: Vec<Obstacle>,
    /// Flights of stairs on the ground ([`crate::Stairs`]); each step expanded into an
    /// obstacle named `<stairs>/<k>` on load.
    #[serde(default)]
    pub stairs: Vec<crate::Stairs>,
    /// Regions of a wall with their own friction coefficient.
    #[serde(default)]
    pub patches: Vec<FrictionPatch>,
    /// Climbing holds on the walls (the hold field's appended on load).
    #[serde(default)]
    pub holds: Vec<crate::holds::Hold>,
    /// Holds scattered from a seed and a density.
    pub hold_field: Option<crate::holds::HoldField>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Ground {
    /// Height of the ground plane, m.
    #[serde(default)]
    pub height: f64,
    pub mu: f64,
    #[serde(default)]
    pub restitution: f64,
}

/// Two vertical walls facing each other: `distance` apart across the middle (x = 0),
/// at horizontal angle `alpha_deg` to each other (0 = parallel; each wall yawed by
/// alpha/2 so that they close in toward +x). `left` is at +y, `right` at −y.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Chimney {
    pub distance: f64,
    #[serde(default)]
    pub alpha_deg: f64,
    pub mu: f64,
    #[serde(default)]
    pub restitution: f64,
    #[serde(default = "default_wall_width")]
    pub width: f64,
    #[serde(default = "default_wall_height")]
    pub height: f64,
    #[serde(default = "default_wall_thickness")]
    pub thickness: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum WallShape {
    /// An infinite half-space behind the face (the face extent still bounds the contact surface).
    Plane,
    /// A slab `thickness` deep behind the face.
    #[default]
    Box,
}

/// A wall, described by its contact face.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Wall {
    pub name: String,
    #[serde(default)]
    pub shape: WallShape,
    /// Middle of the bottom edge of the contact face, m.
    pub point: [f64; 3],
    /// Outward normal of the contact face (into free space); need not be unit; not vertical.
    pub normal: [f64; 3],
    #[serde(default = "default_wall_width")]
    pub width: f64,
    #[serde(default = "default_wall_height")]
    pub height: f64,
    #[serde(default = "default_wall_thickness")]
    pub thickness: f64,
    pub mu: f64,
    #[serde(default)]
    pub restitution: f64,
    /// The face cut to a convex polygon of face coordinates `[u, v]`, m, inside its
    /// rectangle (a tapering tube's trapezoid faces): its contact regions and its body
    /// (a `box` wall's slab, the polygon `thickness` deep) are the polygon's. `None`: the
    /// whole rectangle.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub outline: Option<Vec<[f64; 2]>>,
}

/// A box standing out of a wall's face, placed in the wall's face coordinates.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Step {
    pub wall: String,
    /// Centre along the face, m.
    #[serde(default)]
    pub u: f64,
    /// Bottom edge above the face origin, m.
    pub v: f64,
    /// Extent along the face, m.
    pub width: f64,
    /// Extent up the face, m.
    pub height: f64,
    /// How far it stands out of the face, m.
    pub depth: f64,
    /// Friction of the step; the wall's if absent.
    pub mu: Option<f64>,
}

/// A box between the walls.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Obstacle {
    pub name: String,
    pub pose: Pose,
    /// Full extents, m.
    pub size: [f64; 3],
    pub mu: f64,
}

/// A rectangle `[u0, u1] × [v0, v1]` of a wall's face with its own friction.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionPatch {
    pub wall: String,
    pub u: [f64; 2],
    pub v: [f64; 2],
    pub mu: f64,
}

/// Elements a shorthand generated (a tube's or mesh's walls, a flight's steps) added to
/// `list`: one already there by that name must be the same element (expanding a world
/// twice, as a sweep does when it rebuilds it, finds its own); else what clashes.
fn merge<T: PartialEq>(list: &mut Vec<T>, generated: Vec<T>, name: impl Fn(&T) -> &String, what: &str, table: &str) -> Result<(), String> {
    for item in generated {
        match list.iter().find(|x| name(x) == name(&item)) {
            Some(x) if *x == item => {}
            Some(_) => return Err(format!("{what} named `{}` is also listed in {table}", name(&item))),
            None => list.push(item),
        }
    }
    Ok(())
}

fn default_wall_width() -> f64 {
    3.0
}
fn default_wall_height() -> f64 {
    3.0
}
fn default_wall_thickness() -> f64 {
    0.1
}

impl World {
    /// Reads, expands and validates a world file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, WorldError> {
        let path = path.as_ref();
        let mut world: World = crate::read_toml(path)?;
        world.expand_and_validate(path)?;
        Ok(world)
    }

    /// Expands the `chimney` shorthand into walls and checks every element; `path`
    /// names the file in errors.
    pub fn expand_and_validate(&mut self, path: &Path) -> Result<(), WorldError> {
        if let Some(c) = self.chimney.take() {
            if !(c.distance > 0.0) {
                return Err(WorldError::invalid(path, "chimney.distance", "must be positive"));
            }
            if !(0.0..180.0).contains(&c.alpha_deg) {
                return Err(WorldError::invalid(path, "chimney.alpha_deg", "must be in [0, 180)"));
            }
            let half = 0.5 * c.alpha_deg.to_radians();
            for (name, side) in [("left", 1.0), ("right", -1.0)] {
                let yaw = Rotation3::from_axis_angle(&Vector3::z_axis(), -side * half);
                let n = yaw * Vector3::new(0.0, -side, 0.0);
                if self.walls.iter().any(|w| w.name == name) {
                    return Err(WorldError::invalid(path, "chimney", format!("a wall named `{name}` is also listed in [[walls]]")));
                }
                self.walls.push(Wall {
                    name: name.into(),
                    shape: WallShape::Box,
                    point: [0.0, side * 0.5 * c.distance, 0.0],
                    normal: [n.x, n.y, n.z],
                    width: c.width,
                    height: c.height,
                    thickness: c.thickness,
                    mu: c.mu,
                    restitution: c.restitution,
                    outline: None,
                });
            }
            self.chimney = Some(c);
        }
        let generated: Vec<(String, Vec<Wall>)> = self
            .tubes
            .iter()
            .enumerate()
            .map(|(i, t)| Ok((format!("tubes[{i}] ({}).name", t.name), t.walls(path, i)?)))
            .chain(self.meshes.iter().enumerate().map(|(i, m)| Ok((format!("meshes[{i}] ({}).name", m.name), m.walls(path, i)?))))
            .collect::<Result<_, WorldError>>()?;
        for (field, walls) in generated {
            merge(&mut self.walls, walls, |w| &w.name, "a wall", "[[walls]]").map_err(|m| WorldError::invalid(path, &field, m))?;
        }
        let ground = self.ground.as_ref().map_or(0.0, |g| g.height);
        let flights: Vec<(String, Vec<Obstacle>)> = self.stairs.iter().enumerate().map(|(i, s)| Ok((format!("stairs[{i}] ({}).name", s.name), s.obstacles(path, i, ground)?))).collect::<Result<_, WorldError>>()?;
        for (field, boxes) in flights {
            merge(&mut self.obstacles, boxes, |o| &o.name, "an obstacle", "[[obstacles]]").map_err(|m| WorldError::invalid(path, &field, m))?;
        }
        self.validate(path)?;
        self.expand_and_validate_holds(path)
    }

    fn validate(&self, path: &Path) -> Result<(), WorldError> {
        let mu_ok = |mu: f64, field: String| {
            if mu.is_finite() && mu >= 0.0 {
                Ok(())
            } else {
                Err(WorldError::invalid(path, field, format!("friction coefficient {mu} must be finite and >= 0")))
            }
        };
        if let Some(g) = &self.ground {
            mu_ok(g.mu, "ground.mu".into())?;
        }
        for (i, w) in self.walls.iter().enumerate() {
            let f = |s: &str| format!("walls[{i}] ({}).{s}", w.name);
            mu_ok(w.mu, f("mu"))?;
            if self.walls[..i].iter().any(|o| o.name == w.name) {
                return Err(WorldError::invalid(path, f("name"), "two walls have this name"));
            }
            if w.face().is_none() {
                return Err(WorldError::invalid(path, f("normal"), "must be non-zero and not vertical (use [ground] for floors)"));
            }
            if !(w.width > 0.0 && w.height > 0.0 && w.thickness > 0.0) {
                return Err(WorldError::invalid(path, f("width/height/thickness"), "must be positive"));
            }
            if !(0.0..=1.0).contains(&w.restitution) {
                return Err(WorldError::invalid(path, f("restitution"), "must be in [0, 1]"));
            }
            if let Some(o) = &w.outline {
                crate::outline::check(o, w.width, w.height).map_err(|m| WorldError::invalid(path, f("outline"), m))?;
                if w.shape == WallShape::Plane {
                    return Err(WorldError::invalid(path, f("outline"), "an outline cuts a box wall's face; a plane wall has no edges to cut"));
                }
            }
        }
        for (i, s) in self.steps.iter().enumerate() {
            let f = |x: &str| format!("steps[{i}].{x}");
            if self.wall_index(&s.wall).is_none() {
                return Err(WorldError::invalid(path, f("wall"), format!("no wall named `{}`", s.wall)));
            }
            if !(s.width > 0.0 && s.height > 0.0 && s.depth > 0.0) {
                return Err(WorldError::invalid(path, f("width/height/depth"), "must be positive"));
            }
            if let Some(mu) = s.mu {
                mu_ok(mu, f("mu"))?;
            }
        }
        for (i, o) in self.obstacles.iter().enumerate() {
            mu_ok(o.mu, format!("obstacles[{i}].mu"))?;
            if o.size.iter().any(|s| !(*s > 0.0)) {
                return Err(WorldError::invalid(path, format!("obstacles[{i}].size"), "must be positive"));
            }
        }
        for (i, p) in self.patches.iter().enumerate() {
            let f = |x: &str| format!("patches[{i}].{x}");
            if self.wall_index(&p.wall).is_none() {
                return Err(WorldError::invalid(path, f("wall"), format!("no wall named `{}`", p.wall)));
            }
            mu_ok(p.mu, f("mu"))?;
            if !(p.u[0] < p.u[1] && p.v[0] < p.v[1]) {
                return Err(WorldError::invalid(path, f("u/v"), "ranges must be [low, high] with low < high"));
            }
        }
        Ok(())
    }

    pub fn wall_index(&self, name: &str) -> Option<usize> {
        self.walls.iter().position(|w| w.name == name)
    }

    /// Friction coefficient of wall `wall` at world point `p`: the last patch that holds
    /// the point, or the wall's own.
    pub fn wall_mu_at(&self, wall: usize, p: &Point3<f64>) -> f64 {
        self.wall_mu_at_time(wall, p, 0.0, &[])
    }

    /// The same at run time `t` with `drops` (a scenario's `[[faults.friction_drops]]`):
    /// the last drop under the point that has happened by then, else the patches and wall.
    pub fn wall_mu_at_time(&self, wall: usize, p: &Point3<f64>, t: f64, drops: &[crate::FrictionDrop]) -> f64 {
        let w = &self.walls[wall];
        let Some(face) = w.face() else { return w.mu };
        let (u, v, _) = face.coordinates(p);
        let holds = |ru: &[f64; 2], rv: &[f64; 2]| (ru[0]..=ru[1]).contains(&u) && (rv[0]..=rv[1]).contains(&v);
        if let Some(d) = drops.iter().rev().find(|d| d.wall == w.name && t + 1e-9 >= d.at && holds(&d.u, &d.v)) {
            return d.mu;
        }
        self.patches.iter().rev().find(|pa| pa.wall == w.name && holds(&pa.u, &pa.v)).map_or(w.mu, |pa| pa.mu)
    }
}

impl Wall {
    /// The contact face; `None` if the normal is zero or vertical.
    pub fn face(&self) -> Option<Face> {
        Face::new(Point3::from(self.point), Vector3::from(self.normal), self.width, self.height)
    }

    /// Whether face coordinates `(u, v)` lie on the face: in its rectangle, and in its
    /// [`Wall::outline`] when it has one.
    pub fn contains(&self, face: &Face, u: f64, v: f64) -> bool {
        face.contains(u, v) && self.outline.as_ref().is_none_or(|o| crate::outline::contains(o, u, v))
    }
}

impl Step {
    /// Centre, half extents along (u, v, normal), and the wall face it stands on.
    pub fn placement(&self, world: &World) -> Option<(Point3<f64>, [f64; 3], Face)> {
        let face = world.walls[world.wall_index(&self.wall)?].face()?;
        let centre = face.point(self.u, self.v + 0.5 * self.height, 0.5 * self.depth);
        Some((centre, [0.5 * self.width, 0.5 * self.height, 0.5 * self.depth], face))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chimney(alpha: f64) -> World {
        let mut w: World = toml::from_str(&format!("[chimney]\ndistance = 1.23\nalpha_deg = {alpha}\nmu = 1.0\n")).unwrap();
        w.expand_and_validate(Path::new("test.toml")).unwrap();
        w
    }

    #[test]
    fn parallel_chimney_walls_face_each_other() {
        let w = chimney(0.0);
        let (l, r) = (w.walls[0].face().unwrap(), w.walls[1].face().unwrap());
        assert!((l.normal + Vector3::y()).norm() < 1e-12);
        assert!((r.normal - Vector3::y()).norm() < 1e-12);
        assert!((l.origin.y - r.origin.y - 1.23).abs() < 1e-12);
    }

    #[test]
    fn non_parallel_walls_meet_at_alpha() {
        let w = chimney(20.0);
        let (l, r) = (w.walls[0].face().unwrap(), w.walls[1].face().unwrap());
        let angle = l.u.angle(&-r.u).to_degrees();
        assert!((angle - 20.0).abs() < 1e-9, "{angle}");
        // They close in toward +x.
        let gap = |x: f64| {
            let pl = l.intersect_line(&Point3::new(x, 0.0, 0.0), &Vector3::y()).unwrap();
            let pr = r.intersect_line(&Point3::new(x, 0.0, 0.0), &Vector3::y()).unwrap();
            pl.y - pr.y
        };
        assert!(gap(0.5) < gap(0.0) && (gap(0.0) - 1.23).abs() < 1e-12);
    }

    #[test]
    fn patches_set_the_local_mu() {
        let mut w = chimney(0.0);
        w.patches.push(FrictionPatch { wall: "left".into(), u: [-0.2, 0.2], v: [0.5, 1.0], mu: 0.3 });
        let face = w.walls[0].face().unwrap();
        assert_eq!(w.wall_mu_at(0, &face.point(0.0, 0.7, 0.0)), 0.3);
        assert_eq!(w.wall_mu_at(0, &face.point(0.5, 0.7, 0.0)), 1.0);
        assert_eq!(w.wall_mu_at(1, &face.point(0.0, 0.7, 0.0)), 1.0);
    }

    #[test]
    fn bad_elements_name_their_field() {
        let mut w: World = toml::from_str("[[walls]]\nname = \"a\"\npoint = [0,0,0]\nnormal = [0,0,1]\nmu = 1.0\n").unwrap();
        let e = w.expand_and_validate(Path::new("w.toml")).unwrap_err().to_string();
        assert!(e.contains("w.toml") && e.contains("walls[0] (a).normal"), "{e}");
        let mut w = chimney(0.0);
        w.steps.push(Step { wall: "nope".into(), u: 0.0, v: 0.5, width: 1.0, height: 0.2, depth: 0.04, mu: None });
        let e = w.validate(Path::new("w.toml")).unwrap_err().to_string();
        assert!(e.contains("steps[0].wall") && e.contains("nope"), "{e}");
        for (extra, words) in [("outline = [[0, 0], [1, 0]]", "at least 3 corners"), ("outline = [[-0.5, 0], [0.5, 0], [0, 4]]", "outside the face's"), ("outline = [[-0.5, 0], [0.5, 0], [0, 1]]\nshape = \"plane\"", "a plane wall has no edges")] {
            let mut w: World = toml::from_str(&format!("[[walls]]\nname = \"a\"\npoint = [0,0,0]\nnormal = [1,0,0]\nmu = 1.0\n{extra}\n")).unwrap();
            let e = w.expand_and_validate(Path::new("w.toml")).unwrap_err().to_string();
            assert!(e.contains("w.toml") && e.contains("walls[0] (a).outline") && e.contains(words), "{extra}: {e}");
        }
    }
}

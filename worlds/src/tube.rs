//! A tube: a closed shaft of planar faces at different angles, the terrain the coupled
//! planner climbs inside in Fig 5.12 (bottom left) and section 5.2.4.2 of the
//! dissertation. It is given by its cross-section, a convex polygon of corners in the
//! horizontal plane (and, for faces that lean, its cross-section at the top), and
//! expands on load into one wall per edge (`<name>/<k>`, edge `k` from corner `k` to
//! corner `k + 1`), each facing into the shaft; a leaning face is a wall cut to its
//! quadrilateral ([`crate::Wall::outline`]). The simulator's colliders, the contact
//! surfaces the planners choose footholds from, friction patches and stance footholds
//! then treat its faces as any wall.

use crate::world::{Wall, WallShape};
use crate::WorldError;
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Shortest edge of a cross-section, m: corners closer than this are one corner given twice.
const MIN_EDGE: f64 = 1e-3;

#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Tube {
    pub name: String,
    /// The cross-section's corners `[x, y]`, m, in order around it (either way round);
    /// the last joins the first. The polygon must be convex: a face turned into the shaft
    /// at a reflex corner would have its wall's body in the free space.
    pub corners: Vec<[f64; 2]>,
    /// The cross-section at the top, corner for corner with `corners`, for a shaft whose
    /// faces lean (tapering, or widening, or leaning over): each face is then the
    /// quadrilateral between its bottom and top edges, which must lie in one plane.
    /// Absent: the top is the bottom's cross-section, every face vertical.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub top_corners: Option<Vec<[f64; 2]>>,
    /// Height of the faces' bottom edge, m.
    #[serde(default)]
    pub bottom: f64,
    /// Height of the faces, m.
    #[serde(default = "default_height")]
    pub height: f64,
    /// Depth of each face's wall behind it, m.
    #[serde(default = "default_thickness")]
    pub thickness: f64,
    pub mu: f64,
    #[serde(default)]
    pub restitution: f64,
}

fn default_height() -> f64 {
    3.0
}
fn default_thickness() -> f64 {
    0.1
}

impl Tube {
    /// Its faces as walls facing into the shaft, or what is wrong with it (`index` is its
    /// place in `[[tubes]]`, for the field in the error).
    pub fn walls(&self, path: &Path, index: usize) -> Result<Vec<Wall>, WorldError> {
        let field = |f: &str| format!("tubes[{index}] ({}).{f}", self.name);
        let bad = |f: &str, m: String| Err(WorldError::invalid(path, field(f), m));
        let n = self.corners.len();
        if !(self.height > 0.0 && self.thickness > 0.0 && self.bottom.is_finite()) {
            return bad("height/thickness/bottom", "height and thickness must be positive, bottom finite".into());
        }
        if !(self.mu.is_finite() && self.mu >= 0.0) {
            return bad("mu", format!("friction coefficient {} must be finite and >= 0", self.mu));
        }
        let turn = ring(&self.corners).map_err(|m| WorldError::invalid(path, field("corners"), m))?;
        let p: Vec<Vector2<f64>> = self.corners.iter().map(|c| Vector2::new(c[0], c[1])).collect();
        let edge = |k: usize| p[(k + 1) % n] - p[k];
        let Some(top) = &self.top_corners else {
            return Ok((0..n)
                .map(|k| {
                    let (e, mid) = (edge(k), (p[k] + p[(k + 1) % n]) * 0.5);
                    // Into the shaft: the interior is on the left of a counter-clockwise edge.
                    let inward = Vector2::new(-e.y, e.x) * turn / e.norm();
                    Wall {
                        name: format!("{}/{k}", self.name),
                        shape: WallShape::Box,
                        point: [mid.x, mid.y, self.bottom],
                        normal: [inward.x, inward.y, 0.0],
                        width: e.norm(),
                        height: self.height,
                        thickness: self.thickness,
                        mu: self.mu,
                        restitution: self.restitution,
                        outline: None,
                    }
                })
                .collect());
        };
        if top.len() != n {
            return bad("top_corners", format!("{} corners at the top for {n} at the bottom: each face joins a bottom edge to the top edge above it", top.len()));
        }
        if ring(top).map_err(|m| WorldError::invalid(path, field("top_corners"), m))? != turn {
            return bad("top_corners", "the top's corners go round the other way from the bottom's: the faces would cross".into());
        }
        let z1 = self.bottom + self.height;
        let at = |c: &[f64; 2], z: f64| nalgebra::Point3::new(c[0], c[1], z);
        (0..n)
            .map(|k| {
                let j = (k + 1) % n;
                // Counter-clockwise seen from inside the shaft, for a counter-clockwise
                // cross-section: along the bottom edge backwards, then up.
                let mut quad = vec![at(&self.corners[j], self.bottom), at(&self.corners[k], self.bottom), at(&top[k], z1), at(&top[j], z1)];
                if turn < 0.0 {
                    quad.reverse();
                }
                crate::mesh::planar_wall(format!("{}/{k}", self.name), &quad, self.thickness, self.mu, self.restitution).map_err(|(c, m)| {
                    let corner = c.map_or(String::new(), |c| ["bottom corner", "bottom corner", "top corner", "top corner"][if turn < 0.0 { 3 - c } else { c }].to_string() + &format!(" {}", [j, k, k, j][if turn < 0.0 { 3 - c } else { c }]));
                    WorldError::invalid(path, field("top_corners"), format!("face {k}: {}", m.replace("{vertex}", &corner)))
                })
            })
            .collect()
    }
}

/// Checks a cross-section (at least 3 corners, finite, no corner twice, convex, once
/// round) and says which way it goes: 1 counter-clockwise, −1 clockwise; else what is
/// wrong with it.
fn ring(corners: &[[f64; 2]]) -> Result<f64, String> {
    let n = corners.len();
    if n < 3 {
        return Err(format!("a shaft needs at least 3 corners to close, got {n}"));
    }
    if let Some(k) = corners.iter().position(|c| !c.iter().all(|v| v.is_finite())) {
        return Err(format!("corner {k} is not finite"));
    }
    let p: Vec<Vector2<f64>> = corners.iter().map(|c| Vector2::new(c[0], c[1])).collect();
    let edge = |k: usize| p[(k + 1) % n] - p[k];
    if let Some(k) = (0..n).find(|&k| edge(k).norm() < MIN_EDGE) {
        return Err(format!("corners {k} and {} coincide (edge {k} is {:.1} mm long): a face needs two distinct corners", (k + 1) % n, edge(k).norm() * 1e3));
    }
    // Twice the signed area: positive when the corners run counter-clockwise.
    let area2: f64 = (0..n).map(|k| p[k].perp(&p[(k + 1) % n])).sum();
    let turn = area2.signum();
    // Convex and closed once around: every corner turns the same way, and the turns add
    // up to one full turn (a star of five points turns the same way twice round).
    let mut total = 0.0;
    for k in 0..n {
        let (a, b) = (edge((k + n - 1) % n), edge(k));
        if a.perp(&b) * turn <= 1e-12 * a.norm() * b.norm() {
            return Err(format!("the cross-section is not convex at corner {k} ({:?}): its walls would stand in the shaft", corners[k]));
        }
        total += a.perp(&b).atan2(a.dot(&b)).abs();
    }
    if (total - std::f64::consts::TAU).abs() > 1e-6 {
        return Err(format!("the cross-section winds {:.2} times round (the corners must go once round the shaft)", total / std::f64::consts::TAU));
    }
    Ok(turn)
}

#[cfg(test)]
mod tests {
    use crate::World;
    use std::path::Path;

    fn world(tube: &str) -> Result<World, crate::WorldError> {
        let mut w: World = toml::from_str(&format!("[[tubes]]\nname = \"t\"\nmu = 0.9\n{tube}\n")).unwrap();
        w.expand_and_validate(Path::new("tube.toml")).map(|_| w)
    }

    /// A square shaft given clockwise: four walls, each as wide as its edge, facing in.
    #[test]
    fn a_square_shaft_is_four_walls_facing_in() {
        let w = world("corners = [[1, 1], [1, -1], [-1, -1], [-1, 1]]\nbottom = 0.2\nheight = 2.0").unwrap();
        assert_eq!(w.walls.len(), 4);
        for (k, wall) in w.walls.iter().enumerate() {
            assert_eq!(wall.name, format!("t/{k}"));
            let face = wall.face().unwrap();
            // The shaft's axis is 1 m in front of every face.
            let (_, _, out) = face.coordinates(&nalgebra::Point3::new(0.0, 0.0, 1.0));
            assert!((out - 1.0).abs() < 1e-12 && (face.width - 2.0).abs() < 1e-12 && face.height == 2.0 && wall.point[2] == 0.2 && wall.mu == 0.9, "{wall:?}");
        }
        let surfaces = w.contact_surfaces();
        assert_eq!(surfaces.iter().filter(|s| s.name.starts_with("t/")).count(), 4);
        // Expanding again (a sweep rebuilding its walls) finds its own faces.
        let mut again = w.clone();
        again.expand_and_validate(Path::new("tube.toml")).unwrap();
        assert_eq!(again.walls, w.walls);
    }

    /// A square shaft closing in from 2 m to 1 m across over its 2 m: four trapezoid
    /// faces leaning in, each facing into the shaft, cut to its outline.
    #[test]
    fn a_tapering_shaft_is_four_leaning_trapezoids_facing_in() {
        let w = world("corners = [[1, 1], [-1, 1], [-1, -1], [1, -1]]\ntop_corners = [[0.5, 0.5], [-0.5, 0.5], [-0.5, -0.5], [0.5, -0.5]]\nheight = 2.0").unwrap();
        assert_eq!(w.walls.len(), 4);
        let lean = (0.5f64).atan2(2.0);
        for wall in &w.walls {
            let face = wall.face().unwrap();
            // Into the shaft and leaning in: down by the lean's angle.
            assert!((face.normal.z + lean.sin()).abs() < 1e-12, "{wall:?}");
            let (_, _, out) = face.coordinates(&nalgebra::Point3::new(0.0, 0.0, 0.5));
            assert!(out > 0.0, "{wall:?}");
            let o = wall.outline.as_ref().unwrap();
            assert_eq!(o.len(), 4);
            // 2 m wide at the foot, 1 m at the top, 2 / cos(lean) m up the face.
            assert!((face.width - 2.0).abs() < 1e-12 && (face.height - 2.0 / lean.cos()).abs() < 1e-12, "{wall:?}");
        }
        // Each face's region is its trapezoid: (2 + 1) / 2 × its height.
        for s in w.contact_surfaces().iter().filter(|s| s.name.starts_with("t/")) {
            let n = s.polygon.len();
            let area = (0..n).map(|k| s.polygon[k].coords.cross(&s.polygon[(k + 1) % n].coords)).sum::<nalgebra::Vector3<f64>>().dot(&s.normal) / 2.0;
            assert!((area - 1.5 * 2.0 / lean.cos()).abs() < 1e-9, "{}: {area}", s.name);
        }
    }

    #[test]
    fn bad_tubes_are_errors_naming_the_field() {
        for (tube, field, words) in [
            ("corners = [[1, 1], [1, -1]]", "tubes[0] (t).corners", "at least 3 corners"),
            ("corners = [[1, 1], [1, -1], [1, -1], [-1, 0]]", "tubes[0] (t).corners", "coincide"),
            ("corners = [[1, 1], [0.2, 0], [1, -1], [-1, -1], [-1, 1]]", "tubes[0] (t).corners", "not convex at corner 1"),
            ("corners = [[1, 0], [-0.81, 0.59], [0.31, -0.95], [0.31, 0.95], [-0.81, -0.59]]", "tubes[0] (t).corners", "winds 2.00 times"),
            ("corners = [[1, 1], [1, -1], [-1, 0]]\nheight = 0", "tubes[0] (t).height/thickness/bottom", "positive"),
            ("corners = [[1, 1], [1, -1], [-1, 0]]\ntop_corners = [[1, 1], [1, -1]]", "tubes[0] (t).top_corners", "2 corners at the top for 3"),
            ("corners = [[1, 1], [1, -1], [-1, -1], [-1, 1]]\ntop_corners = [[0.5, 0.5], [0.5, -0.5], [-0.5, -0.4], [-0.5, 0.5]]", "tubes[0] (t).top_corners", "is not planar"),
            ("corners = [[1, 1], [1, -1], [-1, 0]]\ntop_corners = [[1, 1], [-1, 0], [1, -1]]", "tubes[0] (t).top_corners", "the other way"),
            ("corners = [[1, 1], [1, -1], [-1, 0]]\n[[walls]]\nname = \"t/1\"\npoint = [0, 0, 0]\nnormal = [1, 0, 0]\nmu = 1", "tubes[0] (t).name", "also listed"),
        ] {
            let e = world(tube).unwrap_err().to_string();
            assert!(e.contains("tube.toml") && e.contains(field) && e.contains(words), "{tube}: {e}");
        }
    }
}

//! Contact surfaces: the convex polygons (with normal and μ) that planners choose
//! footholds from. They come from the same [`World`] the simulator builds colliders from.

use crate::world::World;
use nalgebra::{Point3, Vector3};
use serde::Serialize;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SurfaceKind {
    Ground,
    Wall,
    Step,
    Obstacle,
    /// A climbing hold's grasp face (`World::holds`).
    Hold,
}

/// A convex planar contact region.
#[derive(Debug, Clone, Serialize)]
pub struct ContactSurface {
    /// E.g. `left`, `left/step0/top`, `box1/+x`.
    pub name: String,
    pub kind: SurfaceKind,
    /// Corners, counter-clockwise seen from the free side, m.
    pub polygon: Vec<Point3<f64>>,
    /// Outward unit normal.
    pub normal: Vector3<f64>,
    pub mu: f64,
}

impl World {
    /// Every contact surface of the world. A wall face is split into rectangles along
    /// the edges of its friction patches and steps, so that each surface is convex and
    /// has one μ; the parts covered by a step are left out and the step's own faces added.
    pub fn contact_surfaces(&self) -> Vec<ContactSurface> {
        let mut out = Vec::new();
        if let Some(g) = &self.ground {
            out.extend(self.ground_cells(g));
        }
        for (wi, wall) in self.walls.iter().enumerate() {
            let Some(face) = wall.face() else { continue };
            let (hw, h) = (0.5 * face.width, face.height);
            let steps: Vec<_> = self.steps.iter().enumerate().filter(|(_, s)| s.wall == wall.name).collect();
            // Rectangles of the face that feet cannot use: steps (their own faces are
            // added below) and obstacles touching the face.
            let mut covered_by: Vec<[f64; 4]> = steps.iter().map(|(_, s)| [s.u - 0.5 * s.width, s.u + 0.5 * s.width, s.v, s.v + s.height]).collect();
            covered_by.extend(self.obstacles.iter().filter_map(|o| obstacle_footprint(o, &face)));
            let mut us = vec![-hw, hw];
            let mut vs = vec![0.0, h];
            for p in self.patches.iter().filter(|p| p.wall == wall.name) {
                us.extend(p.u);
                vs.extend(p.v);
            }
            for r in &covered_by {
                us.extend([r[0], r[1]]);
                vs.extend([r[2], r[3]]);
            }
            let clean = |mut xs: Vec<f64>, lo: f64, hi: f64| {
                xs.retain(|x| (lo..=hi).contains(x));
                xs.sort_by(f64::total_cmp);
                xs.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
                xs
            };
            let (us, vs) = (clean(us, -hw, hw), clean(vs, 0.0, h));
            // Grid cells, then each row's neighbouring free cells of equal μ merged into
            // one rectangle: fewer, larger regions for the posture planner.
            let mut cells: Vec<(f64, f64, f64, f64, f64)> = Vec::new();
            for vj in vs.windows(2) {
                let mut run: Option<(f64, f64, f64)> = None; // (u0, u1, μ)
                for ui in us.windows(2) {
                    let (uc, vc) = (0.5 * (ui[0] + ui[1]), 0.5 * (vj[0] + vj[1]));
                    let covered = covered_by.iter().any(|r| uc > r[0] && uc < r[1] && vc > r[2] && vc < r[3]);
                    let mu = (!covered).then(|| self.wall_mu_at(wi, &face.point(uc, vc, 0.0)));
                    match (run, mu) {
                        (Some((u0, _, m)), Some(mu)) if m == mu => run = Some((u0, ui[1], m)),
                        (r, mu) => {
                            if let Some((u0, u1, m)) = r {
                                cells.push((u0, u1, vj[0], vj[1], m));
                            }
                            run = mu.map(|m| (ui[0], ui[1], m));
                        }
                    }
                }
                if let Some((u0, u1, m)) = run {
                    cells.push((u0, u1, vj[0], vj[1], m));
                }
            }
            let single = cells.len() == 1 && steps.is_empty();
            for (cell, &(u0, u1, v0, v1, mu)) in cells.iter().enumerate() {
                // A wall cut to an outline keeps each cell's part inside it.
                let polygon = match &wall.outline {
                    None => face.rectangle(u0, u1, v0, v1, 0.0),
                    Some(o) => crate::outline::clip(&[[u0, v0], [u1, v0], [u1, v1], [u0, v1]], o).iter().map(|c| face.point(c[0], c[1], 0.0)).collect(),
                };
                if polygon.is_empty() {
                    continue;
                }
                out.push(ContactSurface {
                    name: if single { wall.name.clone() } else { format!("{}/{cell}", wall.name) },
                    kind: SurfaceKind::Wall,
                    polygon,
                    normal: face.normal,
                    mu,
                });
            }
            for (si, s) in steps {
                let mu = s.mu.unwrap_or(wall.mu);
                let (u0, u1, v0, v1, d) = (s.u - 0.5 * s.width, s.u + 0.5 * s.width, s.v, s.v + s.height, s.depth);
                let name = |part: &str| format!("{}/step{si}/{part}", wall.name);
                out.push(ContactSurface {
                    name: name("front"),
                    kind: SurfaceKind::Step,
                    polygon: face.rectangle(u0, u1, v0, v1, d),
                    normal: face.normal,
                    mu,
                });
                out.push(ContactSurface {
                    name: name("top"),
                    kind: SurfaceKind::Step,
                    polygon: vec![face.point(u0, v1, 0.0), face.point(u1, v1, 0.0), face.point(u1, v1, d), face.point(u0, v1, d)],
                    normal: face.v,
                    mu,
                });
            }
        }
        // Each hold's outer face, one region a hold (its sides and the wall under it are
        // not separated out: the wall's regions still span the holds' footprints).
        for h in &self.holds {
            let (polygon, normal) = h.grasp_face(self).expect("validated");
            out.push(ContactSurface { name: h.name.clone(), kind: SurfaceKind::Hold, polygon, normal, mu: h.mu });
        }
        for o in &self.obstacles {
            let iso = o.pose.isometry();
            let h = Vector3::from(o.size) * 0.5;
            // Four sides and the top; the bottom faces down and is never stood on.
            for (axis, sign, tag) in [(0, 1.0, "+x"), (0, -1.0, "-x"), (1, 1.0, "+y"), (1, -1.0, "-y"), (2, 1.0, "top")] {
                let mut n = Vector3::zeros();
                n[axis] = sign;
                let (a, b) = ((axis + 1) % 3, (axis + 2) % 3);
                let mut ea = Vector3::zeros();
                ea[a] = h[a];
                let mut eb = Vector3::zeros();
                eb[b] = h[b];
                let c = n.component_mul(&h);
                let mut corners = [c - ea - eb, c + ea - eb, c + ea + eb, c - ea + eb];
                if sign < 0.0 {
                    corners.reverse();
                }
                out.push(ContactSurface {
                    name: format!("{}/{tag}", o.name),
                    kind: SurfaceKind::Obstacle,
                    polygon: corners.iter().map(|p| iso * Point3::from(*p)).collect(),
                    normal: iso.rotation * n,
                    mu: o.mu,
                });
            }
        }
        out
    }
}

/// Half the side of the ground's square, m.
const GROUND_HALF: f64 = 50.0;

impl World {
    /// The ground less what stands on it: the footprints (axis-aligned bounds in x and
    /// y) of the obstacles and walls that reach down to it, the free rest split into
    /// rectangles (grid cells, each row's neighbours merged), so that each is convex. A
    /// ground nothing stands on is one square, `ground`.
    fn ground_cells(&self, g: &crate::world::Ground) -> Vec<ContactSurface> {
        let z = g.height;
        let s = GROUND_HALF;
        let mut covered: Vec<[f64; 4]> = Vec::new();
        let mut footprint = |corners: &[Point3<f64>]| {
            let (z0, z1) = corners.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), c| (a.min(c.z), b.max(c.z)));
            if z0 > z + 0.01 || z1 <= z {
                return;
            }
            let r = corners.iter().fold([f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY], |r, c| [r[0].min(c.x), r[1].max(c.x), r[2].min(c.y), r[3].max(c.y)]);
            covered.push(r.map(|v| v.clamp(-s, s)));
        };
        for o in &self.obstacles {
            let iso = o.pose.isometry();
            let h = Vector3::from(o.size) * 0.5;
            let corners: Vec<Point3<f64>> = (0..8).map(|k| iso * Point3::new(if k & 1 == 0 { -h.x } else { h.x }, if k & 2 == 0 { -h.y } else { h.y }, if k & 4 == 0 { -h.z } else { h.z })).collect();
            footprint(&corners);
        }
        for w in &self.walls {
            let Some(face) = w.face() else { continue };
            let depth = match w.shape {
                crate::world::WallShape::Box => w.thickness,
                crate::world::WallShape::Plane => 2.0 * s,
            };
            let corners: Vec<Point3<f64>> = (0..8).map(|k| face.point(if k & 1 == 0 { -0.5 } else { 0.5 } * face.width, if k & 2 == 0 { 0.0 } else { face.height }, if k & 4 == 0 { 0.0 } else { -depth })).collect();
            footprint(&corners);
        }
        let square = |x0: f64, x1: f64, y0: f64, y1: f64| vec![Point3::new(x0, y0, z), Point3::new(x1, y0, z), Point3::new(x1, y1, z), Point3::new(x0, y1, z)];
        if covered.is_empty() {
            return vec![ContactSurface { name: "ground".into(), kind: SurfaceKind::Ground, polygon: square(-s, s, -s, s), normal: Vector3::z(), mu: g.mu }];
        }
        let cuts = |k: usize| {
            let mut xs: Vec<f64> = covered.iter().flat_map(|r| [r[2 * k], r[2 * k + 1]]).chain([-s, s]).collect();
            xs.sort_by(f64::total_cmp);
            xs.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
            xs
        };
        let (xs, ys) = (cuts(0), cuts(1));
        let mut out = Vec::new();
        for yj in ys.windows(2) {
            let mut run: Option<(f64, f64)> = None;
            let flush = |run: &mut Option<(f64, f64)>, out: &mut Vec<ContactSurface>| {
                if let Some((x0, x1)) = run.take() {
                    out.push(ContactSurface { name: format!("ground/{}", out.len()), kind: SurfaceKind::Ground, polygon: square(x0, x1, yj[0], yj[1]), normal: Vector3::z(), mu: g.mu });
                }
            };
            for xi in xs.windows(2) {
                let (xc, yc) = (0.5 * (xi[0] + xi[1]), 0.5 * (yj[0] + yj[1]));
                if covered.iter().any(|r| xc > r[0] && xc < r[1] && yc > r[2] && yc < r[3]) {
                    flush(&mut run, &mut out);
                } else {
                    run = Some((run.map_or(xi[0], |r| r.0), xi[1]));
                }
            }
            flush(&mut run, &mut out);
        }
        out
    }
}

/// The rectangle `[u0, u1, v0, v1]` of `face` that an obstacle touching it (within 1 cm)
/// covers, if it does.
fn obstacle_footprint(o: &crate::world::Obstacle, face: &crate::geometry::Face) -> Option<[f64; 4]> {
    let iso = o.pose.isometry();
    let h = Vector3::from(o.size) * 0.5;
    let corners: Vec<(f64, f64, f64)> = (0..8)
        .map(|k| {
            let c = Vector3::new(if k & 1 == 0 { -h.x } else { h.x }, if k & 2 == 0 { -h.y } else { h.y }, if k & 4 == 0 { -h.z } else { h.z });
            face.coordinates(&(iso * Point3::from(c)))
        })
        .collect();
    let w_min = corners.iter().map(|c| c.2).fold(f64::INFINITY, f64::min);
    let w_max = corners.iter().map(|c| c.2).fold(f64::NEG_INFINITY, f64::max);
    if w_min > 0.01 || w_max < 0.0 {
        return None;
    }
    let mut r = [f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY];
    for c in &corners {
        r[0] = r[0].min(c.0);
        r[1] = r[1].max(c.0);
        r[2] = r[2].min(c.1);
        r[3] = r[3].max(c.1);
    }
    Some(r)
}

#[cfg(test)]
mod tests {
    use crate::world::{FrictionPatch, Step};
    use crate::World;
    use std::path::Path;

    fn world() -> World {
        let mut w: World = toml::from_str("[chimney]\ndistance = 1.23\nmu = 1.0\n").unwrap();
        w.expand_and_validate(Path::new("t.toml")).unwrap();
        w
    }

    #[test]
    fn plain_walls_are_one_surface_each() {
        let s = world().contact_surfaces();
        assert_eq!(s.len(), 2);
        for c in &s {
            assert_eq!(c.mu, 1.0);
            // Polygon is planar, on the face, and wound counter-clockwise about the normal.
            let e1 = c.polygon[1] - c.polygon[0];
            let e2 = c.polygon[2] - c.polygon[1];
            assert!((e1.cross(&e2).normalize() - c.normal).norm() < 1e-12);
            assert!((c.polygon[0].y.abs() - 0.615).abs() < 1e-12);
        }
    }

    #[test]
    fn patches_and_steps_split_the_wall_into_convex_cells() {
        let mut w = world();
        w.patches.push(FrictionPatch { wall: "left".into(), u: [-0.2, 0.2], v: [0.5, 1.0], mu: 0.3 });
        w.steps.push(Step { wall: "right".into(), u: 0.0, v: 0.6, width: 4.0, height: 0.2, depth: 0.04, mu: None });
        let s = w.contact_surfaces();
        let left: Vec<_> = s.iter().filter(|c| c.name.starts_with("left")).collect();
        // Rows: below the patch, beside-patch-beside, above it.
        assert_eq!(left.len(), 5);
        assert_eq!(left.iter().filter(|c| c.mu == 0.3).count(), 1);
        let area: f64 = left.iter().map(|c| (c.polygon[1] - c.polygon[0]).norm() * (c.polygon[3] - c.polygon[0]).norm()).sum();
        assert!((area - 9.0).abs() < 1e-9, "{area}");
        // The step spans the wall: below and above it, then its front and top.
        let right: Vec<_> = s.iter().filter(|c| c.name.starts_with("right")).collect();
        assert_eq!(right.len(), 4, "{:?}", right.iter().map(|c| &c.name).collect::<Vec<_>>());
        let top = right.iter().find(|c| c.name.ends_with("top")).unwrap();
        assert!((top.normal - nalgebra::Vector3::z()).norm() < 1e-12);
        assert!((top.polygon[0].z - 0.8).abs() < 1e-12);
    }

    #[test]
    fn the_ground_leaves_out_what_stands_on_it() {
        let mut w: World = toml::from_str("[ground]\nmu = 0.9\n[chimney]\ndistance = 1.23\nmu = 1.0\n").unwrap();
        w.obstacles.push(crate::world::Obstacle { name: "brick".into(), pose: crate::geometry::Pose { position: [0.3, 0.5325, 0.05], rpy_deg: [0.0; 3] }, size: [0.22, 0.165, 0.1], mu: 0.3 });
        w.expand_and_validate(Path::new("t.toml")).unwrap();
        let s = w.contact_surfaces();
        let ground: Vec<_> = s.iter().filter(|c| c.name.starts_with("ground")).collect();
        let inside = |c: &&crate::ContactSurface, x: f64, y: f64| {
            let (x0, x1) = (c.polygon[0].x, c.polygon[2].x);
            let (y0, y1) = (c.polygon[0].y, c.polygon[2].y);
            x > x0 && x < x1 && y > y0 && y < y1
        };
        // Between the walls and beside the brick: ground; under the brick and the walls: not.
        for (x, y, free) in [(0.0, 0.0, true), (0.0, 0.55, true), (0.3, 0.4, true), (0.3, 0.55, false), (0.0, 0.65, false), (0.0, -0.65, false), (0.0, 0.8, true)] {
            assert_eq!(ground.iter().filter(|c| inside(c, x, y)).count(), free as usize, "({x}, {y})");
        }
        for c in &ground {
            assert_eq!(c.mu, 0.9);
            assert!((c.normal - nalgebra::Vector3::z()).norm() < 1e-12);
        }
        // The free area: the square less the brick's and the walls' footprints.
        let area: f64 = ground.iter().map(|c| (c.polygon[2].x - c.polygon[0].x) * (c.polygon[2].y - c.polygon[0].y)).sum();
        let expected = 100.0 * 100.0 - 0.22 * 0.165 - 2.0 * 3.0 * 0.1;
        assert!((area - expected).abs() < 1e-6, "{area} vs {expected}");
    }

    #[test]
    fn an_obstacle_on_a_wall_leaves_three_regions_around_it() {
        let mut w = world();
        // A ledge on the left wall (face at y = 0.615) covering x < 0.1, z in [1.0, 1.2].
        w.obstacles.push(crate::world::Obstacle {
            name: "ledge".into(),
            pose: crate::geometry::Pose { position: [-0.7, 0.565, 1.1], rpy_deg: [0.0; 3] },
            size: [1.6, 0.1, 0.2],
            mu: 1.0,
        });
        let s = w.contact_surfaces();
        let left: Vec<_> = s.iter().filter(|c| c.name.starts_with("left")).collect();
        assert_eq!(left.len(), 3, "{:?}", left.iter().map(|c| &c.name).collect::<Vec<_>>());
        let beside = left.iter().find(|c| c.polygon.iter().all(|p| p.z >= 1.0 - 1e-9 && p.z <= 1.2 + 1e-9)).unwrap();
        let xmin = beside.polygon.iter().map(|p| p.x).fold(f64::INFINITY, f64::min);
        assert!((xmin - 0.1).abs() < 1e-9, "{xmin}");
        // The right wall is untouched.
        assert_eq!(s.iter().filter(|c| c.name.starts_with("right")).count(), 1);
    }
}

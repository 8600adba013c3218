//! A mesh: terrain as planar faces sharing vertices (dissertation section 5.2.1, eq
//! 5.6-5.7: a contact region may be any planar polygon of a triangulated surface).
//! Each face is a convex planar polygon of the mesh's vertices, given counter-clockwise
//! seen from the free side, and expands on load into a wall cut to that polygon
//! (`<name>/<k>`, [`crate::Wall::outline`]), so colliders, contact surfaces and footholds
//! treat it as any wall. Faces must not be horizontal (a floor is the `[ground]`).

use crate::world::{Wall, WallShape};
use crate::{Face, WorldError};
use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// How far a face's vertex may stand off its plane, m.
const PLANAR: f64 = 1e-3;

#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Mesh {
    pub name: String,
    /// Its vertices `[x, y, z]`, m.
    pub vertices: Vec<[f64; 3]>,
    /// Its faces, each a list of vertex indices counter-clockwise seen from the free side
    /// (a triangle, or any convex planar polygon).
    pub faces: Vec<Vec<usize>>,
    /// Depth of each face's wall behind it, m.
    #[serde(default = "default_thickness")]
    pub thickness: f64,
    pub mu: f64,
    #[serde(default)]
    pub restitution: f64,
    /// A closed shaft (a tube of faces): every side edge (one not level, its ends more
    /// than 1 mm apart in height) is shared by exactly two faces, each going along it the
    /// other way (both counter-clockwise seen from inside); its open ends are the level
    /// edges at the bottom and the top. Checked on load.
    #[serde(default)]
    pub closed: bool,
}

fn default_thickness() -> f64 {
    0.1
}

impl Mesh {
    /// Its faces as walls cut to their polygons, or what is wrong with it (`index` is its
    /// place in `[[meshes]]`, for the field in the error).
    pub fn walls(&self, path: &Path, index: usize) -> Result<Vec<Wall>, WorldError> {
        let field = |f: &str| format!("meshes[{index}] ({}).{f}", self.name);
        let bad = |f: &str, m: String| WorldError::invalid(path, field(f), m);
        if let Some(k) = self.vertices.iter().position(|v| !v.iter().all(|x| x.is_finite())) {
            return Err(bad("vertices", format!("vertex {k} is not finite")));
        }
        if !(self.thickness > 0.0) || !(self.mu.is_finite() && self.mu >= 0.0) {
            return Err(bad("thickness/mu", "thickness must be positive, mu finite and >= 0".into()));
        }
        let walls = self.faces.iter().enumerate().map(|(k, face)| self.face_wall(k, face).map_err(|m| bad(&format!("faces[{k}]"), m))).collect::<Result<Vec<_>, _>>()?;
        if self.closed {
            self.check_closed().map_err(|m| bad("faces", m))?;
        }
        Ok(walls)
    }

    /// That every side edge is two faces', one each way (see [`Mesh::closed`]).
    fn check_closed(&self) -> Result<(), String> {
        use std::collections::BTreeMap;
        // Directed edges (from, to) and the faces that go along them.
        let mut edges: BTreeMap<(usize, usize), Vec<usize>> = BTreeMap::new();
        for (k, face) in self.faces.iter().enumerate() {
            for j in 0..face.len() {
                edges.entry((face[j], face[(j + 1) % face.len()])).or_default().push(k);
            }
        }
        for (&(a, b), faces) in &edges {
            if faces.len() > 1 {
                return Err(format!("faces {faces:?} all go from vertex {a} to vertex {b}: two faces sharing an edge go along it opposite ways (is one of them turned the wrong way round?)"));
            }
            let level = (self.vertices[a][2] - self.vertices[b][2]).abs() <= 1e-3;
            if !level && !edges.contains_key(&(b, a)) {
                return Err(format!("the side edge from vertex {a} to vertex {b} is face {}'s only: the mesh does not close around (closed = true), a face is missing next to it", faces[0]));
            }
        }
        Ok(())
    }

    /// Face `k` (its vertex indices) as a wall cut to its polygon.
    fn face_wall(&self, k: usize, face: &[usize]) -> Result<Wall, String> {
        if face.len() < 3 {
            return Err(format!("a face needs at least 3 vertices, got {}", face.len()));
        }
        if let Some(&i) = face.iter().find(|&&i| i >= self.vertices.len()) {
            return Err(format!("vertex {i} does not exist (the mesh has {})", self.vertices.len()));
        }
        let p: Vec<Point3<f64>> = face.iter().map(|&i| Point3::from(self.vertices[i])).collect();
        planar_wall(format!("{}/{k}", self.name), &p, self.thickness, self.mu, self.restitution).map_err(|(j, m)| match j {
            Some(j) => m.replace("{vertex}", &format!("vertex {}", face[j])),
            None => m,
        })
    }
}

/// The planar convex polygon `p` (counter-clockwise seen from the free side) as a wall
/// named `name` cut to it: its normal the polygon's (Newell's), its face's rectangle the
/// polygon's bounds in face coordinates from the middle of their bottom edge. Else what
/// is wrong with it, and the corner it is about (its message says `{vertex}` there).
pub(crate) fn planar_wall(name: String, p: &[Point3<f64>], thickness: f64, mu: f64, restitution: f64) -> Result<Wall, (Option<usize>, String)> {
    let area: Vector3<f64> = (0..p.len()).map(|j| p[j].coords.cross(&p[(j + 1) % p.len()].coords)).sum();
    let Some(normal) = area.try_normalize(1e-12) else {
        return Err((None, "its corners enclose no area (all on one line?)".into()));
    };
    if normal.z.abs() > 0.99 {
        return Err((None, format!("it faces {} (normal {:.3?}): a face must not be horizontal; a floor is the [ground]", if normal.z > 0.0 { "up" } else { "down" }, normal.as_slice())));
    }
    // Off the plane through the corners' middle along that normal: the farthest corner.
    let middle = p.iter().map(|q| q.coords).sum::<Vector3<f64>>() / p.len() as f64;
    let (j, off) = p.iter().map(|q| (q.coords - middle).dot(&normal).abs()).enumerate().fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
    if off > PLANAR {
        return Err((Some(j), format!("it is not planar: {{vertex}} is {:.1} mm off its plane", off * 1e3)));
    }
    let plane = Face::new(p[0], normal, 1.0, 1.0).expect("not vertical");
    let uv: Vec<[f64; 2]> = p.iter().map(|q| {
        let (u, v, _) = plane.coordinates(q);
        [u, v]
    }).collect();
    let (u0, u1) = uv.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), c| (lo.min(c[0]), hi.max(c[0])));
    let (v0, v1) = uv.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), c| (lo.min(c[1]), hi.max(c[1])));
    let origin = plane.point(0.5 * (u0 + u1), v0, 0.0);
    let outline: Vec<[f64; 2]> = uv.iter().map(|c| [c[0] - 0.5 * (u0 + u1), c[1] - v0]).collect();
    crate::outline::check(&outline, u1 - u0, v1 - v0).map_err(|m| (None, m))?;
    Ok(Wall {
        name,
        shape: WallShape::Box,
        point: [origin.x, origin.y, origin.z],
        normal: [normal.x, normal.y, normal.z],
        width: u1 - u0,
        height: v1 - v0,
        thickness,
        mu,
        restitution,
        outline: Some(outline),
    })
}

#[cfg(test)]
mod tests {
    use crate::World;
    use std::path::Path;

    fn world(mesh: &str) -> Result<World, crate::WorldError> {
        let mut w: World = toml::from_str(&format!("[[meshes]]\nname = \"m\"\nmu = 0.9\n{mesh}\n")).unwrap();
        w.expand_and_validate(Path::new("mesh.toml")).map(|_| w)
    }

    /// A wall of two triangles leaning back 10°, seen from +x: two regions, their areas
    /// the quad's halves, facing +x and up.
    /// A square shaft of four faces closes; without one face, or with one turned round,
    /// it does not, and the error names the edge.
    #[test]
    fn a_closed_mesh_shares_every_side_edge_between_two_faces() {
        let shaft = |faces: &str| {
            let text = format!("[[meshes]]\nname = \"m\"\nclosed = true\nmu = 1.0\nvertices = [[1, -1, 0], [1, 1, 0], [-1, 1, 0], [-1, -1, 0], [1, -1, 2], [1, 1, 2], [-1, 1, 2], [-1, -1, 2]]\nfaces = {faces}\n");
            let mut w: crate::World = toml::from_str(&text).unwrap();
            w.expand_and_validate(std::path::Path::new("w.toml")).map(|_| w.walls.len()).map_err(|e| e.to_string())
        };
        assert_eq!(shaft("[[1, 0, 4, 5], [2, 1, 5, 6], [3, 2, 6, 7], [0, 3, 7, 4]]"), Ok(4));
        let open = shaft("[[1, 0, 4, 5], [2, 1, 5, 6], [3, 2, 6, 7]]").unwrap_err();
        assert!(open.contains("meshes[0] (m).faces") && open.contains("does not close") && open.contains("vertex 0 to vertex 4"), "{open}");
        let turned = shaft("[[1, 0, 4, 5], [2, 1, 5, 6], [3, 2, 6, 7], [4, 7, 3, 0]]").unwrap_err();
        assert!(turned.contains("opposite ways"), "{turned}");
    }

    #[test]
    fn two_triangles_are_two_regions_of_their_plane() {
        let t = 10f64.to_radians().tan();
        let w = world(&format!("vertices = [[0, -1, 0], [0, 1, 0], [{}, 1, 2], [{}, -1, 2]]\nfaces = [[0, 1, 2], [0, 2, 3]]", -2.0 * t, -2.0 * t)).unwrap();
        let regions: Vec<_> = w.contact_surfaces().into_iter().filter(|s| s.name.starts_with("m/")).collect();
        assert_eq!(regions.len(), 2);
        for r in &regions {
            assert_eq!(r.polygon.len(), 3);
            let area = (0..3).map(|k| r.polygon[k].coords.cross(&r.polygon[(k + 1) % 3].coords)).sum::<nalgebra::Vector3<f64>>().dot(&r.normal) / 2.0;
            assert!((area - 2.0 / 10f64.to_radians().cos()).abs() < 1e-9, "{}: {area}", r.name);
            assert!((r.normal - nalgebra::Vector3::new(10f64.to_radians().cos(), 0.0, 10f64.to_radians().sin())).norm() < 1e-12, "{:?}", r.normal);
        }
    }

    #[test]
    fn bad_meshes_are_errors_naming_the_face() {
        for (mesh, field, words) in [
            ("vertices = [[0, 0, 0], [0, 1, 0]]\nfaces = [[0, 1]]", "meshes[0] (m).faces[0]", "at least 3 vertices"),
            ("vertices = [[0, 0, 0], [0, 1, 0], [0, 1, 1]]\nfaces = [[0, 1, 5]]", "meshes[0] (m).faces[0]", "vertex 5 does not exist"),
            ("vertices = [[0, 0, 0], [0, 1, 0], [0, 1, 1], [0.01, 0, 1]]\nfaces = [[0, 1, 2, 3]]", "meshes[0] (m).faces[0]", "not planar"),
            ("vertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]\nfaces = [[0, 1, 2]]", "meshes[0] (m).faces[0]", "must not be horizontal"),
            ("vertices = [[0, 0, 0], [0, 0, 1], [0, 0, 2]]\nfaces = [[0, 1, 2]]", "meshes[0] (m).faces[0]", "no area"),
            ("vertices = [[0, -1, 0], [0, 1, 0], [0, 1, 2], [0, 0, 0.5], [0, -1, 2]]\nfaces = [[0, 1, 2, 3, 4]]", "meshes[0] (m).faces[0]", "not convex"),
        ] {
            let e = world(mesh).unwrap_err().to_string();
            assert!(e.contains("mesh.toml") && e.contains(field) && e.contains(words), "{mesh}: {e}");
        }
    }
}

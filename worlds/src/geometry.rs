//! Small geometric types shared by the world elements.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

/// A pose given as position (m) and roll-pitch-yaw (degrees) in the world frame.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize, serde::Serialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Pose {
    pub position: [f64; 3],
    #[serde(default)]
    pub rpy_deg: [f64; 3],
}

impl Pose {
    pub fn isometry(&self) -> Isometry3<f64> {
        let [r, p, y] = self.rpy_deg.map(f64::to_radians);
        Isometry3::from_parts(
            Translation3::new(self.position[0], self.position[1], self.position[2]),
            UnitQuaternion::from_euler_angles(r, p, y),
        )
    }
}

/// A rectangular contact face: `origin` is the middle of its bottom edge, `u` runs
/// along it horizontally, `v` up the face, `normal` out of the face into free space.
/// Face coordinates `(u, v)` of a point are its offsets along `u` and `v` from `origin`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Face {
    pub origin: Point3<f64>,
    pub u: Vector3<f64>,
    pub v: Vector3<f64>,
    pub normal: Vector3<f64>,
    /// Extent along `u` (centred on `origin`), m.
    pub width: f64,
    /// Extent along `v` (from `origin` up), m.
    pub height: f64,
}

impl Face {
    /// The face through `origin` with outward `normal`; `v` is world up projected onto
    /// the face (so `normal` must not be vertical) and `u = v × normal`.
    pub fn new(origin: Point3<f64>, normal: Vector3<f64>, width: f64, height: f64) -> Option<Self> {
        let n = normal.try_normalize(1e-12)?;
        let v = (Vector3::z() - n * n.z).try_normalize(1e-9)?;
        Some(Face { origin, u: v.cross(&n), v, normal: n, width, height })
    }

    /// World point at face coordinates `(u, v)`, `w` out of the face.
    pub fn point(&self, u: f64, v: f64, w: f64) -> Point3<f64> {
        self.origin + self.u * u + self.v * v + self.normal * w
    }

    /// Face coordinates `(u, v, w)` of a world point.
    pub fn coordinates(&self, p: &Point3<f64>) -> (f64, f64, f64) {
        let d = p - self.origin;
        (d.dot(&self.u), d.dot(&self.v), d.dot(&self.normal))
    }

    /// Whether face coordinates lie within the face rectangle.
    pub fn contains(&self, u: f64, v: f64) -> bool {
        u.abs() <= 0.5 * self.width && (0.0..=self.height).contains(&v)
    }

    /// Corners of the face-coordinate rectangle `[u0, u1] × [v0, v1]`, counter-clockwise
    /// seen from the free side.
    pub fn rectangle(&self, u0: f64, u1: f64, v0: f64, v1: f64, w: f64) -> Vec<Point3<f64>> {
        vec![self.point(u0, v0, w), self.point(u1, v0, w), self.point(u1, v1, w), self.point(u0, v1, w)]
    }

    /// Where the line `p + s·d` meets the face plane, if it does.
    pub fn intersect_line(&self, p: &Point3<f64>, d: &Vector3<f64>) -> Option<Point3<f64>> {
        let denom = d.dot(&self.normal);
        if denom.abs() < 1e-9 {
            return None;
        }
        let s = (self.origin - p).dot(&self.normal) / denom;
        Some(p + d * s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn face_frame_is_right_handed_and_upright() {
        let f = Face::new(Point3::new(0.0, 0.6, 0.0), Vector3::new(0.0, -1.0, 0.0), 2.0, 3.0).unwrap();
        assert!((f.v - Vector3::z()).norm() < 1e-12);
        assert!((f.u.cross(&f.v) - f.normal).norm() < 1e-12);
        let p = f.point(0.3, 1.0, 0.0);
        let (u, v, w) = f.coordinates(&p);
        assert!((u - 0.3).abs() < 1e-12 && (v - 1.0).abs() < 1e-12 && w.abs() < 1e-12);
        assert!(Face::new(Point3::origin(), Vector3::z(), 1.0, 1.0).is_none());
    }
}

//! Rapier (glam, f32) and planners (nalgebra, f64) meet here.

use nalgebra::{Point3, Vector3};
use rapier3d::math::Vector;

pub fn to_na(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x as f64, v.y as f64, v.z as f64)
}

pub fn to_na_point(v: Vector) -> Point3<f64> {
    Point3::new(v.x as f64, v.y as f64, v.z as f64)
}

pub fn to_glam(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x as f32, v.y as f32, v.z as f32)
}

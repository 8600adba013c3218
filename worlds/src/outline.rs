//! Convex polygons of face coordinates `[u, v]` (a wall's [`crate::Wall::outline`]): the
//! checks that make one, whether a point is in it, and a polygon clipped to it.

/// Twice the signed area of `p`: positive when its corners run counter-clockwise.
fn area2(p: &[[f64; 2]]) -> f64 {
    (0..p.len()).map(|k| {
        let (a, b) = (p[k], p[(k + 1) % p.len()]);
        a[0] * b[1] - a[1] * b[0]
    }).sum()
}

/// The polygon's corners counter-clockwise (as given, or reversed).
pub fn counter_clockwise(p: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut q = p.to_vec();
    if area2(&q) < 0.0 {
        q.reverse();
    }
    q
}

/// What is wrong with `p` as the outline of a face `width` wide (centred) and `height`
/// high, if anything: fewer than 3 corners, corners not finite or given twice, not
/// convex, or outside the face's rectangle.
pub fn check(p: &[[f64; 2]], width: f64, height: f64) -> Result<(), String> {
    if p.len() < 3 {
        return Err(format!("a face needs at least 3 corners, got {}", p.len()));
    }
    if let Some(k) = p.iter().position(|c| !c.iter().all(|v| v.is_finite())) {
        return Err(format!("corner {k} is not finite"));
    }
    let tol = 1e-9;
    if let Some(k) = p.iter().position(|c| c[0].abs() > 0.5 * width + tol || c[1] < -tol || c[1] > height + tol) {
        return Err(format!("corner {k} {:?} is outside the face's {width} × {height} m rectangle (u from −width/2 to width/2, v from 0 to height)", p[k]));
    }
    let q = counter_clockwise(p);
    let n = q.len();
    let mut total = 0.0;
    for k in 0..n {
        let (a, b, c) = (q[(k + n - 1) % n], q[k], q[(k + 1) % n]);
        let (e0, e1) = ([b[0] - a[0], b[1] - a[1]], [c[0] - b[0], c[1] - b[1]]);
        let (l0, l1) = (e0[0].hypot(e0[1]), e1[0].hypot(e1[1]));
        if l0 < 1e-6 || l1 < 1e-6 {
            return Err(format!("two corners coincide near {b:?}"));
        }
        let cross = e0[0] * e1[1] - e0[1] * e1[0];
        if cross <= 1e-12 * l0 * l1 {
            return Err(format!("not convex at {b:?}"));
        }
        total += cross.atan2(e0[0] * e1[0] + e0[1] * e1[1]);
    }
    if (total - std::f64::consts::TAU).abs() > 1e-6 {
        return Err(format!("it winds {:.2} times round", total / std::f64::consts::TAU));
    }
    Ok(())
}

/// Whether `(u, v)` is in the (convex) outline `p`, within 1e-9 m.
pub fn contains(p: &[[f64; 2]], u: f64, v: f64) -> bool {
    let q = counter_clockwise(p);
    (0..q.len()).all(|k| {
        let (a, b) = (q[k], q[(k + 1) % q.len()]);
        (b[0] - a[0]) * (v - a[1]) - (b[1] - a[1]) * (u - a[0]) >= -1e-9 * (b[0] - a[0]).hypot(b[1] - a[1])
    })
}

/// The convex polygon `subject` (counter-clockwise) clipped to the outline `p`
/// (Sutherland-Hodgman): counter-clockwise, empty if they do not overlap.
pub fn clip(subject: &[[f64; 2]], p: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let q = counter_clockwise(p);
    let mut out = subject.to_vec();
    for k in 0..q.len() {
        let (a, b) = (q[k], q[(k + 1) % q.len()]);
        let side = |c: &[f64; 2]| (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
        let input = std::mem::take(&mut out);
        for i in 0..input.len() {
            let (c, d) = (input[i], input[(i + 1) % input.len()]);
            let (sc, sd) = (side(&c), side(&d));
            if sc >= 0.0 {
                out.push(c);
            }
            if (sc >= 0.0) != (sd >= 0.0) {
                let t = sc / (sc - sd);
                out.push([c[0] + t * (d[0] - c[0]), c[1] + t * (d[1] - c[1])]);
            }
        }
        if out.is_empty() {
            break;
        }
    }
    // Drop corners a clip left twice.
    out.dedup_by(|a, b| (a[0] - b[0]).hypot(a[1] - b[1]) < 1e-12);
    if out.len() > 1 && (out[0][0] - out[out.len() - 1][0]).hypot(out[0][1] - out[out.len() - 1][1]) < 1e-12 {
        out.pop();
    }
    if out.len() < 3 || area2(&out).abs() < 1e-12 {
        return Vec::new();
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const TRAPEZOID: [[f64; 2]; 4] = [[-1.0, 0.0], [1.0, 0.0], [0.5, 2.0], [-0.5, 2.0]];

    #[test]
    fn a_rectangle_clipped_to_a_trapezoid_keeps_what_is_inside() {
        // The lower half of the face: a trapezoid 2 m wide at the bottom, 1.5 m at v = 1.
        let c = clip(&[[-1.0, 0.0], [1.0, 0.0], [1.0, 1.0], [-1.0, 1.0]], &TRAPEZOID);
        assert!((area2(&c) / 2.0 - 1.75).abs() < 1e-12, "{c:?}");
        assert!(c.iter().all(|p| contains(&TRAPEZOID, p[0], p[1])));
        assert!(contains(&TRAPEZOID, 0.0, 1.9) && !contains(&TRAPEZOID, 0.9, 1.9));
        // Outside it altogether: nothing. Given clockwise: the same.
        assert!(clip(&[[2.0, 0.0], [3.0, 0.0], [3.0, 1.0]], &TRAPEZOID).is_empty());
        let mut cw = TRAPEZOID.to_vec();
        cw.reverse();
        assert_eq!(clip(&[[-1.0, 0.0], [1.0, 0.0], [1.0, 1.0], [-1.0, 1.0]], &cw), c);
    }

    #[test]
    fn bad_outlines_say_why() {
        assert!(check(&TRAPEZOID, 2.0, 2.0).is_ok());
        for (p, words) in [
            (vec![[0.0, 0.0], [1.0, 0.0]], "at least 3"),
            (vec![[-1.0, 0.0], [1.0, 0.0], [0.0, 0.5], [0.0, 2.0]], "not convex"),
            (vec![[-1.0, 0.0], [1.0, 0.0], [1.0, 0.0], [0.0, 2.0]], "coincide"),
            (vec![[-1.5, 0.0], [1.0, 0.0], [0.0, 2.0]], "outside"),
        ] {
            let e = check(&p, 2.0, 2.0).unwrap_err();
            assert!(e.contains(words), "{p:?}: {e}");
        }
    }
}

//! The world in worlds/README.md is one chimney reads: every element it shows loads,
//! expands and validates, and yields the contact regions the README says.

use worlds::{SurfaceKind, World};

#[test]
fn the_readme_world_loads_with_every_element() {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let start = readme.find("```toml\n").expect("a toml block") + "```toml\n".len();
    let end = start + readme[start..].find("```").unwrap();
    let dir = std::env::temp_dir().join(format!("chimney-readme-world-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("readme.toml");
    std::fs::write(&path, &readme[start..end]).unwrap();
    let w = World::load(&path).unwrap_or_else(|e| panic!("worlds/README.md: {e}"));
    // left, right, back, and the shaft's four faces.
    let names: Vec<&str> = w.walls.iter().map(|x| x.name.as_str()).collect();
    assert_eq!(names, ["back", "left", "right", "shaft/0", "shaft/1", "shaft/2", "shaft/3", "funnel/0", "funnel/1", "funnel/2", "funnel/3", "slab/0", "slab/1"]);
    // The funnel's faces lean out, each cut to its trapezoid: facing into it and up.
    for wall in &w.walls[7..11] {
        assert!(wall.outline.as_ref().is_some_and(|o| o.len() == 4) && wall.face().unwrap().normal.z > 0.05, "{wall:?}");
    }
    // The back wall leans: its face's up direction tilts back with its normal.
    let back = w.walls[0].face().unwrap();
    assert!((back.normal.z - 0.1 / 1.01f64.sqrt()).abs() < 1e-12 && back.v.x < 0.0, "{back:?}");
    // The slab's two triangles: one plane leaning back 10°, facing +x.
    for wall in &w.walls[11..] {
        let n = wall.face().unwrap().normal;
        assert!(wall.outline.as_ref().is_some_and(|o| o.len() == 3) && (n.z - (0.35f64).atan2(2.0).sin()).abs() < 1e-9 && n.x > 0.9, "{wall:?}");
    }
    // The jug and the field's holds (8 a m² over 0.6 m²: 5).
    assert_eq!(w.holds.len(), 1 + 5);
    let surfaces = w.contact_surfaces();
    let count = |kind: SurfaceKind| surfaces.iter().filter(|s| s.kind == kind).count();
    assert_eq!(count(SurfaceKind::Hold), 6);
    assert_eq!(count(SurfaceKind::Step), 2);
    assert_eq!(count(SurfaceKind::Obstacle), 5, "the brick's top and four sides");
    // The right wall split along its patch: one region of μ 0.15 among μ 1.
    let right: Vec<_> = surfaces.iter().filter(|s| s.name.starts_with("right")).collect();
    assert!(right.len() > 1 && right.iter().filter(|s| s.mu == 0.15).count() == 1, "{:?}", right.iter().map(|s| (&s.name, s.mu)).collect::<Vec<_>>());
    // The shaft's faces look into it: shaft/2 (x = 2 m) along +x, shaft/1 (its top
    // edge, from (3, 0.5) to (2, 0.6)) down y and a little back.
    let normal = |n: &str| surfaces.iter().find(|s| s.name == n).unwrap().normal;
    assert!((normal("shaft/2") - nalgebra::Vector3::x()).norm() < 1e-12, "{}", normal("shaft/2"));
    assert!((normal("shaft/1") - nalgebra::Vector3::new(-0.1, -1.0, 0.0).normalize()).norm() < 1e-12, "{}", normal("shaft/1"));
}

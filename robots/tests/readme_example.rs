//! The robot.toml in robots/README.md is one chimney reads: every field it shows exists
//! and has the type it says.

#[test]
fn the_readme_robot_toml_parses() {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let start = readme.find("```toml\n").expect("a toml block") + "```toml\n".len();
    let end = start + readme[start..].find("```").unwrap();
    let desc: robots::RobotDescription = toml::from_str(&readme[start..end]).unwrap_or_else(|e| panic!("robots/README.md: {e}"));
    assert_eq!(desc.legs[0].joints.len(), 3);
    assert_eq!(desc.invalid_inertia, robots::InvalidInertia::Repair);
    assert_eq!(desc.world_contact, robots::WorldContact::Feet);
    assert!(desc.servo_models["knee-motor"].law.is_some() && desc.servo_models["XM430-W350"].model_number == Some(1020));
    let closed = &desc.legs[1];
    assert_eq!((closed.joints.len(), closed.passive.len(), closed.loops.len()), (3, 2, 1));
    assert!(closed.loops[0].axis.is_some() && closed.loops[0].points.is_some());
    assert_eq!(desc.body_joints[0].joint, "body_yaw");
    assert_eq!(desc.ft_sensors[0].link, "FL_calf");
    assert_eq!((desc.grippers[0].leg.as_str(), desc.grippers[0].open), ("FL", 0.03));
}

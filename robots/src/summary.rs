//! A robot described back to the user who wrote its `robot.toml`: what chimney read from
//! the URDF and the description (`chimney robot`), so that a robot brought from
//! elsewhere can be checked before it is simulated.

use crate::RobotModel;
use std::fmt::Write;

impl RobotModel {
    /// A readable summary: mass, body, buses, each leg's chain (joints, actuators,
    /// limits, whether SiLVIA's closed form applies), its foot and where the foot is at
    /// the leg's rest posture, and the inertias replaced on loading.
    pub fn summary(&self) -> String {
        let mut s = String::new();
        let (mb, cb) = self.body_inertial();
        let _ = writeln!(s, "{} ({}), URDF {}", self.name, self.description_path.display(), self.urdf_path.display());
        let _ = writeln!(s, "mass {:.3} kg; body `{}` {:.3} kg (with the links fixed to it), centre of mass [{:.4}, {:.4}, {:.4}] m", self.total_mass, self.body_link, mb, cb.x, cb.y, cb.z);
        let _ = writeln!(s, "{} legs, {} actuated joints; world contact: {:?}", self.legs.len(), self.joints.len(), self.world_contact);
        for b in &self.buses {
            let on = |law: bool| self.joints.iter().filter(|j| j.model_number.is_none() == law && self.buses[j.bus].name == b.name).map(|j| j.ids.len()).sum::<usize>();
            let bridges = match on(true) {
                0 => String::new(),
                n => format!(" and {n} law bridge(s) (actuators given by their law)"),
            };
            let _ = writeln!(s, "bus `{}`: {} bit/s, Return Delay Time {}, {} servos{bridges}", b.name, b.baud, b.return_delay_time, on(false));
        }
        for &(j, angle) in &self.body_joints {
            let joint = &self.joints[j];
            let _ = writeln!(s, "body joint {}: held at {angle:.3} by {}× {} (the planners take it as rigid there, the stance preloads it by its load); the links it moves weigh {:.3} kg", joint.name, joint.ids.len(), joint.servo, self.body_parts.iter().map(|p| p.0).sum::<f64>());
        }
        for leg in &self.legs {
            let k = &leg.kinematics;
            let how = match (&k.analytic, &k.linkage) {
                (Some(_), _) => "SiLVIA's closed form".to_string(),
                (None, None) => "numerical inverse kinematics".to_string(),
                (None, Some(l)) => format!(
                    "a closed linkage: {} loop closure(s), passive {:?}; numerical inverse kinematics",
                    l.closures.len(),
                    l.passive.iter().map(|&p| l.coordinates[p].as_str()).collect::<Vec<_>>()
                ),
            };
            let rest = k.foot_center(&leg.rest);
            let _ = writeln!(
                s,
                "leg {}: {} joints ({how}), foot `{}` on `{}` at [{:.4}, {:.4}, {:.4}] m, radius {:.4} m; at rest the foot is at [{:.3}, {:.3}, {:.3}] m (body frame)",
                leg.name, k.dof(), leg.foot, leg.foot_link, k.foot_point.x, k.foot_point.y, k.foot_point.z, k.foot_radius, rest.x, rest.y, rest.z
            );
            for (&j, lim) in leg.joints.iter().zip(&k.limits) {
                let joint = &self.joints[j];
                let drive = match joint.model_number {
                    Some(n) => format!("{}× {} (model {n}) on bus `{}`, IDs {:?}, P gain {}", joint.ids.len(), joint.servo, self.buses[joint.bus].name, joint.ids, joint.p_gain),
                    None => format!("`{}`, given by its law", joint.servo),
                };
                let unit = if joint.motion == crate::chain::Motion::Prismatic { ("m", "N/m", "N") } else { ("rad", "N·m/rad", "N·m") };
                let _ = writeln!(s, "  {}: {drive}; stiffness {:.1} {}, limit {:.2} {}, range [{:.3}, {:.3}] {}", joint.name, joint.law.stiffness, unit.1, joint.law.torque_max, unit.2, lim[0], lim[1], unit.0);
            }
            for f in &leg.flexures {
                let _ = writeln!(s, "  flexure on `{}`: {:.1} N·m/rad", f.link, f.stiffness);
            }
        }
        for g in &self.grippers {
            let _ = writeln!(s, "gripper on leg {}: finger `{}` closed at {} and open at {}, shear data {}", self.legs[g.leg].name, self.joints[g.finger].name, g.closed, g.open, g.shear_data.display());
        }
        for r in &self.repaired_inertias {
            let _ = writeln!(s, "repaired: {r}");
        }
        s
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn silvias_summary_names_its_legs_joints_and_servos() {
        let r = crate::RobotModel::load(crate::find_robot("silvia", std::path::Path::new(".")).unwrap()).unwrap();
        let s = r.summary();
        assert!(s.contains("mass 10.300 kg") && s.contains("6 legs, 18 actuated joints"), "{s}");
        assert!(s.contains("leg LF: 3 joints (SiLVIA's closed form)"), "{s}");
        assert!(s.contains("2× MX-106 (model 321) on bus `left`, IDs [1, 2], P gain 850"), "{s}");
        assert!(s.contains("bus `left`: 1000000 bit/s, Return Delay Time 0, 18 servos"), "{s}");
    }
}

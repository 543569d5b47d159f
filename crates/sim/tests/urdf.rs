//! `sim::urdf` read back by a URDF parser (`urdf-rs`): every link's mass, centre of mass and
//! inertia, every joint's parent, axis, anchor and range equal those of the Rapier plant built
//! from the same config — read from the Rapier world, not from the parameters — and the URDF's
//! forward kinematics puts every link where the plant does, for either mass budget.
use nalgebra::{Matrix3, Rotation3, Unit, Vector3};
use rapier3d_f64::prelude as rp;
use sim::{Plant, PlantConfig, Robot};
use std::collections::HashMap;

fn close(a: f64, b: f64, what: &str) {
    assert!((a - b).abs() <= 1e-12 * (1.0 + b.abs()), "{what}: URDF {a}, plant {b}");
}

fn v3(v: rp::Vector) -> [f64; 3] {
    [v.x, v.y, v.z]
}

const NAMES: [&str; 13] = [
    "torso", "FR_hip", "FR_thigh", "FR_shin", "FL_hip", "FL_thigh", "FL_shin", "HR_hip", "HR_thigh",
    "HR_shin", "HL_hip", "HL_thigh", "HL_shin",
];

fn check(config: PlantConfig) {
    let text = sim::urdf::urdf(&config).unwrap();
    let robot = urdf_rs::read_from_string(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
    let mut plant = Plant::new(config).unwrap();
    // Rapier fills in the bodies' mass properties in its first step
    plant.step(&sim::PlantInput::default()).unwrap();
    // bodies in insertion order: the ground, then the torso and per leg hip, thigh, shin
    let bodies: Vec<(rp::RigidBodyHandle, &rp::RigidBody)> = plant.world().bodies.iter().collect();
    assert_eq!(bodies.len(), 14);
    let mut name_of = HashMap::new();
    let mut total = 0.0;
    for (name, (h, rb)) in NAMES.iter().zip(&bodies[1..]) {
        name_of.insert(*h, *name);
        let link = robot.links.iter().find(|l| l.name == *name).unwrap_or_else(|| panic!("no link {name}"));
        let mp = &rb.mass_properties().local_mprops;
        let i = &link.inertial;
        close(i.mass.value, mp.mass(), &format!("{name} mass"));
        total += i.mass.value;
        for k in 0..3 {
            close(i.origin.xyz[k], v3(mp.local_com)[k], &format!("{name} COM[{k}]"));
            assert_eq!(i.origin.rpy[k], 0.0);
        }
        let m = mp.reconstruct_inertia_matrix();
        let plant_i = [
            [m.x_axis.x, m.y_axis.x, m.z_axis.x],
            [m.x_axis.y, m.y_axis.y, m.z_axis.y],
            [m.x_axis.z, m.y_axis.z, m.z_axis.z],
        ];
        let urdf_i = [
            [i.inertia.ixx, i.inertia.ixy, i.inertia.ixz],
            [i.inertia.ixy, i.inertia.iyy, i.inertia.iyz],
            [i.inertia.ixz, i.inertia.iyz, i.inertia.izz],
        ];
        for r in 0..3 {
            for c in 0..3 {
                assert!(
                    (urdf_i[r][c] - plant_i[r][c]).abs() <= 1e-12 * (1.0 + plant_i[r][c].abs()),
                    "{name} inertia[{r}][{c}]: URDF {}, plant {}",
                    urdf_i[r][c],
                    plant_i[r][c]
                );
            }
        }
    }
    close(total, plant.total_mass(), "total mass");
    close(total, config.params().mass, "total mass vs the HROM's");
    // joints, from the multibody
    let mb = plant.world().multibody_joints.multibodies().next().expect("the robot's multibody");
    let mut revolute = 0;
    for link in mb.links().filter(|l| !l.is_root()) {
        let child = name_of[&link.rigid_body_handle()];
        let parent = name_of[&mb.link(link.parent_id().unwrap()).unwrap().rigid_body_handle()];
        let j = robot
            .joints
            .iter()
            .find(|j| j.child.link == child)
            .unwrap_or_else(|| panic!("no joint to {child}"));
        assert!(matches!(j.joint_type, urdf_rs::JointType::Revolute), "{}", j.name);
        assert_eq!(j.parent.link, parent, "{}", j.name);
        let data = &link.joint().data;
        // (not `local_axis1()`: in Rapier 0.36.1 it applies the frame's translation to the axis)
        let axis = data.local_frame1.rotation * rp::Vector::X;
        for k in 0..3 {
            close(j.axis.xyz[k], v3(axis)[k], &format!("{} axis[{k}]", j.name));
            close(j.origin.xyz[k], v3(data.local_frame1.translation)[k], &format!("{} anchor[{k}]", j.name));
        }
        let lim = data.limits(rp::JointAxis::AngX).expect("a limited joint");
        close(j.limit.lower, lim.min, &format!("{} lower", j.name));
        close(j.limit.upper, lim.max, &format!("{} upper", j.name));
        close(j.limit.effort, config.torque_max, &format!("{} effort", j.name));
        revolute += 1;
    }
    assert_eq!(revolute, 12);
    assert_eq!(
        robot.joints.iter().filter(|j| matches!(j.joint_type, urdf_rs::JointType::Revolute)).count(),
        12
    );
    for frame in ["imu", "thrust", "FR_foot", "FL_foot", "HR_foot", "HL_foot"] {
        assert!(robot.links.iter().any(|l| l.name == frame), "no frame {frame}");
    }
    // forward kinematics of the URDF against the plant's body poses, at several postures
    for k in 0..5 {
        let s = k as f64;
        let rot = Rotation3::from_euler_angles(0.1 * s, -0.07 * s, 0.3 * s).into_inner();
        let pos = Vector3::new(0.2 * s, -0.1, 0.3);
        let q: sim::LegJoints = core::array::from_fn(|leg| {
            Vector3::new(0.1 * (s - 2.0) + 0.01 * leg as f64, 0.3 * (s - 2.0) - 0.1, -0.4 - 0.3 * s)
        });
        plant.set_posture(&rot, &pos, &q).unwrap();
        let poses = plant.body_poses();
        let mut frames: HashMap<String, (Matrix3<f64>, Vector3<f64>)> = HashMap::new();
        frames.insert("torso".into(), (rot, pos));
        for (leg_name, q_leg) in sim::urdf::LEG_NAMES.iter().zip(&q) {
            for (suffix, &angle) in sim::urdf::JOINT_SUFFIXES.iter().zip(q_leg.iter()) {
                let name = format!("{leg_name}_{suffix}");
                let j = robot.joints.iter().find(|j| j.name == name).unwrap();
                let (r, p) = frames[&j.parent.link];
                let axis = Unit::new_normalize(Vector3::from(j.axis.xyz.0));
                let p_child = p + r * Vector3::from(j.origin.xyz.0);
                let r_child = r * Rotation3::from_axis_angle(&axis, angle).into_inner();
                frames.insert(j.child.link.clone(), (r_child, p_child));
            }
        }
        for (b, name) in NAMES.iter().enumerate() {
            let (r, p) = frames[*name];
            assert!(
                (p - poses[b].position).norm() < 1e-9,
                "posture {k}: {name} at {p} in the URDF, {} in the plant",
                poses[b].position
            );
            assert!((r - poses[b].rotation).norm() < 1e-9, "posture {k}: {name} attitude");
        }
    }
}

#[test]
fn urdf_is_the_plant() {
    check(PlantConfig::default());
    let mut c =
        PlantConfig { robot: Robot::HuskyHardware, torque_max: 7.5, foot_radius: 0.02, ..Default::default() };
    c.joint_ranges.knee = [-2.5, -0.2];
    check(c);
}

//! Turns plant measurements and plans into wairlog messages (MCAP for Foxglove).
use colloc::Plan;
use nalgebra::{Matrix3, Vector3};
use sim::{Measurement, Plant, PlantInput};
use wairlog::{
    BodySample, ConeSample, EstimateSample, FootGrf, GrfSample, JointSample, LinkShape, LinkVisual,
    LogWriter, MpcSample, PlanSample, Point, Pose, SceneFrame, ThrustSample, LEG_NAMES,
};

fn v3(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn rows(r: &Matrix3<f64>) -> [[f64; 3]; 3] {
    [[r[(0, 0)], r[(0, 1)], r[(0, 2)]], [r[(1, 0)], r[(1, 1)], r[(1, 2)]], [r[(2, 0)], r[(2, 1)], r[(2, 2)]]]
}

/// Roll, pitch, yaw (rad) of `R = R_z(yaw) R_y(pitch) R_x(roll)`.
pub fn rpy(r: &Matrix3<f64>) -> [f64; 3] {
    let pitch = (-r[(2, 0)]).clamp(-1.0, 1.0).asin();
    [r[(2, 1)].atan2(r[(2, 2)]), pitch, r[(1, 0)].atan2(r[(0, 0)])]
}

/// `/grf` of a measurement: each foot's force split about the surface under it, as the plant
/// measured it ([`sim::FootState::set_force`]; on the S plane exactly `force[2]` and
/// `‖(force[0], force[1])‖`).
fn grf(m: &Measurement) -> GrfSample {
    GrfSample {
        feet: core::array::from_fn(|i| {
            let f = &m.feet[i];
            FootGrf {
                leg: LEG_NAMES[i].to_owned(),
                contact: f.contact,
                force: v3(&f.force),
                surface_normal: v3(&f.surface_normal),
                normal: f.normal_force,
                tangential: f.tangential_magnitude(),
                position: v3(&f.contact_point),
            }
        }),
    }
}

/// Writes the series and scene of a run at the configured rates.
pub struct Recorder {
    writer: LogWriter,
    scene: SceneFrame,
    weight_n: f64,
    mu: f64,
    /// Friction coefficient of each terrain segment (–): its own or the plant's `mu`.
    segment_mu: Vec<f64>,
    /// Reused `/plan` message.
    plan: PlanSample,
}

impl Recorder {
    /// Wraps an open writer.
    pub fn new(writer: LogWriter, plant: &Plant, mu: f64) -> Self {
        let p = plant.params();
        let weight_n = plant.total_mass() * p.gravity;
        let mut scene = SceneFrame { slope_rad: plant.slope(), ..Default::default() };
        let terrain = plant.terrain();
        if !terrain.is_single() {
            let f = terrain.facets();
            let (first, last) = (&f[0], &f[f.len() - 1]);
            let a = first.start - first.dir * sim::terrain::LEAD_IN;
            let b = last.start + last.dir * (last.length + sim::terrain::LEAD_OUT);
            scene.profile = std::iter::once(a)
                .chain(f.iter().map(|g| g.start))
                .chain(std::iter::once(b))
                .map(|p| [p.x, p.z])
                .collect();
        }
        let half = sim::plant::TORSO_HALF_EXTENTS;
        scene.links.push(LinkVisual {
            name: "torso".into(),
            shape: LinkShape::Box,
            pose: Pose::default(),
            size: [2.0 * half[0], 2.0 * half[1], 2.0 * half[2]],
            color: [0.25, 0.3, 0.35, 1.0],
        });
        let g = plant.geometry();
        for name in LEG_NAMES {
            scene.links.push(LinkVisual {
                name: format!("{name}_hip"),
                shape: LinkShape::Sphere,
                pose: Pose::default(),
                size: [0.04, 0.04, 0.04],
                color: [0.65, 0.2, 0.75, 1.0],
            });
            for (part, len) in [("thigh", g.thigh), ("shin", g.shin)] {
                scene.links.push(LinkVisual {
                    name: format!("{name}_{part}"),
                    shape: LinkShape::Cylinder,
                    pose: Pose::default(),
                    size: [0.02, 0.02, len],
                    color: [0.1, 0.1, 0.12, 1.0],
                });
            }
        }
        let segment_mu = terrain.facets().iter().map(|f| f.mu.unwrap_or(mu)).collect();
        Self { writer, scene, weight_n, mu, segment_mu, plan: PlanSample::default() }
    }

    /// Each foot's friction-cone use on the surface under it, with that segment's μ (as the
    /// metrics count it); `None` in swing or under a light contact.
    fn cone_use(&self, m: &Measurement) -> [Option<f64>; 4] {
        m.feet.map(|f| {
            let mu = self.segment_mu.get(f.segment).copied().unwrap_or(self.mu);
            if f.contact {
                f.cone_use(mu)
            } else {
                None
            }
        })
    }

    /// Stores the run configuration (JSON) in the log's metadata.
    pub fn set_config(&mut self, json: String) {
        self.writer.set_config(json);
    }

    /// The series of one instant: GRF, cone use, thrust, joints, body.
    pub fn series(&mut self, m: &Measurement, applied: &PlantInput) -> Result<(), wairlog::Error> {
        let t = wairlog::ns_from_secs(m.t);
        let contact = m.feet.map(|f| f.contact);
        self.writer.write(t, &grf(m))?;
        let cone = self.cone_use(m);
        self.writer.write(t, &ConeSample::new(self.mu, contact, cone))?;
        self.writer.write(t, &ThrustSample::new(v3(&applied.thrust), self.weight_n))?;
        let flat = |j: &sim::LegJoints| -> [f64; 12] { core::array::from_fn(|i| j[i / 3][i % 3]) };
        self.writer.write(t, &JointSample::new(flat(&m.q), flat(&m.qd), flat(&applied.torque)))?;
        let body = BodySample {
            position: v3(&m.position),
            rpy: rpy(&m.rotation),
            velocity: v3(&m.velocity),
            omega: v3(&m.omega),
            speed_along_slope: m.velocity.x,
        };
        self.writer.write(t, &body)
    }

    /// The 3D scene of one instant, with the planned body path of `plan`.
    pub fn scene(
        &mut self,
        plant: &Plant,
        m: &Measurement,
        applied: &PlantInput,
        plan: Option<&Plan>,
    ) -> Result<(), wairlog::Error> {
        let poses = plant.body_poses();
        let g = plant.geometry();
        let cone_use = self.cone_use(m);
        let f = &mut self.scene;
        f.body = Pose::from_position_matrix(v3(&m.position), &rows(&m.rotation));
        for (i, (link, pose)) in f.links.iter_mut().zip(poses.iter()).enumerate() {
            // Thigh and shin bodies have their origin at the proximal joint and extend along −z.
            let centre = match i % 3 {
                2 if i > 0 => pose.position + pose.rotation * Vector3::new(0.0, 0.0, -0.5 * g.thigh),
                0 if i > 0 => pose.position + pose.rotation * Vector3::new(0.0, 0.0, -0.5 * g.shin),
                _ => pose.position,
            };
            link.pose = Pose::from_position_matrix(v3(&centre), &rows(&pose.rotation));
        }
        f.feet = m.feet.map(|ft| v3(&ft.position));
        f.contact = m.feet.map(|ft| ft.contact);
        f.grf = m.feet.map(|ft| v3(&ft.force));
        f.cone_use = cone_use;
        f.thrust = v3(&applied.thrust);
        f.planned_path.clear();
        if let Some(plan) = plan {
            f.planned_path.extend(plan.x.iter().map(|x| v3(&hrom::layout::position(x))));
        }
        self.writer.write_scene(wairlog::ns_from_secs(m.t), f)
    }

    /// One MPC tick: its statistics (`/mpc`) and its plan over the horizon (`/plan`), at the
    /// tick time `t` (s).
    pub fn mpc(&mut self, t: f64, plan: &Plan) -> Result<(), wairlog::Error> {
        write_mpc(&mut self.writer, &mut self.plan, t, plan)
    }

    /// The estimator against the truth (`/estimate`), at `s.t`.
    pub fn estimate(&mut self, s: &EstimateSample) -> Result<(), wairlog::Error> {
        self.writer.write(wairlog::ns_from_secs(s.t), s)
    }

    /// Finishes the log with the run's end status; returns the final path.
    pub fn finish(self, end: wairlog::RunEnd) -> Result<std::path::PathBuf, wairlog::Error> {
        self.writer.finish(end)
    }
}

/// The log's `/estimate` sample of the last scored step `s`: the estimator's body velocity in O
/// (m/s) and its height above the ground to the foot balls' centres (m, the estimator's
/// convention), against the truth; heights as the log shows them, above the ground (the balls'
/// radius `foot_radius` added back to both).
pub(crate) fn estimate_sample(
    s: &sim::StepErrors,
    velocity_est: [f64; 3],
    height_est: f64,
    foot_radius: f64,
) -> EstimateSample {
    EstimateSample {
        t: s.t,
        velocity_est,
        velocity_true: s.velocity_true.into(),
        height_est: height_est + foot_radius,
        height_true: s.height_true + foot_radius,
        roll_pitch_est: s.roll_pitch,
        roll_pitch_true: s.roll_pitch_true,
        slope_est_deg: s.slope_est.to_degrees(),
        slope_true_deg: s.slope_true.to_degrees(),
    }
}

/// One MPC tick into `writer`: its statistics (`/mpc`) and its plan over the horizon (`/plan`,
/// built in the reused message `buf`), at the tick time `t` (s).
pub fn write_mpc(
    writer: &mut LogWriter,
    buf: &mut PlanSample,
    t: f64,
    plan: &Plan,
) -> Result<(), wairlog::Error> {
    let r = &plan.report;
    let s = MpcSample {
        solve_ms: r.solve_time_s * 1e3,
        status: r.status.as_str().to_string(),
        scp_iterations: r.scp_iterations as u32,
        max_defect: r.max_defect,
    };
    let ns = wairlog::ns_from_secs(t);
    writer.write(ns, &s)?;
    let t0 = plan.t.first().copied().unwrap_or(t);
    buf.t0 = t0;
    buf.dt.clear();
    buf.dt.extend(plan.t.iter().map(|tk| tk - t0));
    buf.points.clear();
    buf.points.extend(plan.x.iter().map(|x| Point::from(v3(&hrom::layout::position(x)))));
    buf.thrust.clear();
    buf.thrust.extend(plan.u.iter().map(|u| Point::from(v3(&hrom::layout::thrust(u)))));
    writer.write(ns, &*buf)
}

#[cfg(test)]
mod tests {
    use super::*;
    use sim::terrain::Terrain;
    use sim::{ModelError, PlantConfig};

    #[test]
    fn grf_and_cone_use_are_logged_on_the_surface_and_with_the_friction_under_each_foot() {
        // flat, then 45°, with μ = 0.5 on the 45° facet's first 0.5 m
        let terrain = Terrain::from_segments(&[[0.0, 0.6], [45.0, 3.0]])
            .and_then(|t| t.with_friction_patch(0.6, 0.5, 0.5))
            .expect("terrain");
        let plant =
            Plant::with_model(PlantConfig::default(), terrain, &ModelError::default()).expect("plant");
        let dir = std::env::temp_dir().join(format!("wair-recorder-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let writer = LogWriter::create(dir.join("cone.mcap")).expect("writer");
        let rec = Recorder::new(writer, &plant, 1.0);
        let facets = plant.terrain().facets();
        let mut m = Measurement::default();
        for (leg, foot) in m.feet.iter_mut().enumerate() {
            // leg 0 on the flat, 1–3 on the 45° facet's patch: 4 N along its normal, 3 N across
            let k = usize::from(leg > 0);
            let f = &facets[k];
            foot.contact = true;
            foot.segment = k;
            foot.set_force(f.normal * 4.0 + f.dir * 3.0, &f.normal);
        }
        // /grf: the parts about each foot's own surface
        let g = grf(&m);
        assert_eq!(g.feet[0].normal, m.feet[0].force.z);
        assert_eq!(g.feet[0].tangential, m.feet[0].force.x.hypot(m.feet[0].force.y));
        for foot in &g.feet[1..] {
            assert!((foot.normal - 4.0).abs() < 1e-12, "{}", foot.normal);
            assert!((foot.tangential - 3.0).abs() < 1e-12, "{}", foot.tangential);
            assert_eq!(foot.surface_normal, v3(&facets[1].normal));
        }
        let cone = rec.cone_use(&m);
        assert_eq!(cone[0], Some(0.75)); // on the S plane: exactly |f_t| / (μ f_n)
        for c in &cone[1..] {
            let c = c.expect("loaded");
            assert!((c - 3.0 / (0.5 * 4.0)).abs() < 1e-12, "{c}");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}

//! Plant configuration: every field has a default and a unit, and [`PlantConfig::validate`] names
//! the field, the value and the allowed range of the first bad entry.
use crate::error::{check_range, SimError};
use serde::{Deserialize, Serialize};

/// Which mass budget of Husky to simulate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Robot {
    /// The paper's SimScape model: 6.32 kg (torso 5.0 kg + 4 × (0.22 + 0.06 + 0.05) kg).
    #[default]
    Husky,
    /// The hardware with its propulsion unit: 7.6 kg; the extra 1.28 kg sits at the torso COM
    /// (torso inertia unchanged).
    HuskyHardware,
}

impl Robot {
    /// The HROM parameters of this variant ([`hrom::Params::husky`] or `husky_hardware`).
    pub fn params(self) -> hrom::Params {
        match self {
            Robot::Husky => hrom::Params::husky(),
            Robot::HuskyHardware => hrom::Params::husky_hardware(),
        }
    }
}

/// Gaussian sensor noise, one standard deviation per channel. All zero (noise off) by default.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NoiseConfig {
    /// Seed of the noise generator (SplitMix64). Default 0.
    pub seed: u64,
    /// Torso position noise, per axis (m). Default 0.
    pub position: f64,
    /// Torso attitude noise: a random rotation vector, per axis (rad). Default 0.
    pub attitude: f64,
    /// Torso linear velocity noise, per axis (m/s). Default 0.
    pub velocity: f64,
    /// Torso angular velocity noise, per axis (rad/s). Default 0.
    pub omega: f64,
    /// Joint angle noise (rad). Default 0.
    pub joint_angle: f64,
    /// Joint rate noise (rad/s). Default 0.
    pub joint_rate: f64,
    /// Contact force noise, per axis (N). Default 0.
    pub force: f64,
}

impl Default for NoiseConfig {
    fn default() -> Self {
        Self {
            seed: 0,
            position: 0.0,
            attitude: 0.0,
            velocity: 0.0,
            omega: 0.0,
            joint_angle: 0.0,
            joint_rate: 0.0,
            force: 0.0,
        }
    }
}

impl NoiseConfig {
    /// Whether any channel has a nonzero standard deviation.
    pub fn is_active(&self) -> bool {
        [
            self.position,
            self.attitude,
            self.velocity,
            self.omega,
            self.joint_angle,
            self.joint_rate,
            self.force,
        ]
        .iter()
        .any(|&s| s > 0.0)
    }
}

/// Limits of the plant's revolute joints (rad), `[min, max]`.
///
/// Joint angles: frontal = rotation of the hip link about body x, sagittal = rotation of the thigh
/// about the hip's y axis, knee = rotation of the shin about the thigh's y axis. The knee bends
/// backwards (knee angle < 0: the knee points to the rear), so the knee range is negative.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct JointRanges {
    /// Frontal hip joint range (rad). Default [−0.8, 0.8].
    pub frontal: [f64; 2],
    /// Sagittal hip joint range (rad). Default [−1.6, 2.7].
    pub sagittal: [f64; 2],
    /// Knee joint range (rad). Default [−2.8, −0.15].
    pub knee: [f64; 2],
}

impl Default for JointRanges {
    fn default() -> Self {
        Self { frontal: [-0.8, 0.8], sagittal: [-1.6, 2.7], knee: [-2.8, -0.15] }
    }
}

/// Initial posture of the robot, standing on the slope.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InitialPose {
    /// HROM leg coordinates `(φ, γ, r)` of every leg (rad, rad, m). Default (0, 0, 0.30).
    pub leg: [f64; 3],
    /// Extra height of the torso above the posture where the feet touch the slope (m). Default 0.
    pub drop: f64,
    /// Torso COM position along the slope, x of S (m). Default 0.
    pub x: f64,
}

impl Default for InitialPose {
    fn default() -> Self {
        Self { leg: [0.0, 0.0, 0.30], drop: 0.0, x: 0.0 }
    }
}

/// Configuration of the Rapier plant. TOML via serde; unknown keys are rejected.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlantConfig {
    /// Mass budget. Default `husky` (6.32 kg); `husky_hardware` is 7.6 kg.
    pub robot: Robot,
    /// Slope angle θ (deg, user interface unit; radians inside) of the plant frame: the slope, or
    /// a terrain's first segment. Range [−180, 180]. Default 0.
    pub slope_deg: f64,
    /// Coulomb friction coefficient between feet and slope (–). Both colliders carry μ with the
    /// `Min` combine rule, so μ is the coefficient in effect. Default 1.0.
    pub mu: f64,
    /// Magnitude of gravity (m/s²). Default 9.81.
    pub gravity: f64,
    /// Physics step (s). Default 1e-3.
    pub dt: f64,
    /// Rapier solver iterations per step (substeps of its TGS-soft solver) (–). Default 1: the
    /// multibody mass matrix is rebuilt every substep and dominates the cost (see the bench).
    pub solver_iterations: usize,
    /// Natural frequency of the compliant foot–slope contact (Rapier's soft contact constraint
    /// against fixed bodies) (Hz). Higher is stiffer: steady penetration ∝ 1/f². Default 200.
    pub contact_frequency: f64,
    /// Damping ratio of the foot–slope contact (–), 0 or [1e-6, 1e3]. Default 10 (Rapier's
    /// default: overdamped).
    pub contact_damping_ratio: f64,
    /// Joint torque limit, every joint (N·m). Default 10.
    pub torque_max: f64,
    /// Thrust limit ‖T‖ (N). Default 78.48.
    pub thrust_max: f64,
    /// Radius of the spherical feet (m). Default 0.015. The foot point used everywhere (HROM
    /// projection, metrics) is the sphere's centre at the shin end, so a standing foot is at z = radius.
    pub foot_radius: f64,
    /// Weld the torso to the world (for hanging-leg tests). Default false.
    pub fixed_base: bool,
    /// Joint ranges of the plant (rad).
    pub joint_ranges: JointRanges,
    /// Initial posture.
    pub initial: InitialPose,
    /// Sensor noise (off by default).
    pub noise: NoiseConfig,
}

impl Default for PlantConfig {
    fn default() -> Self {
        Self {
            robot: Robot::Husky,
            slope_deg: 0.0,
            mu: 1.0,
            gravity: 9.81,
            dt: 1e-3,
            solver_iterations: 1,
            contact_frequency: 200.0,
            contact_damping_ratio: 10.0,
            torque_max: 10.0,
            thrust_max: 78.48,
            foot_radius: 0.015,
            fixed_base: false,
            joint_ranges: JointRanges::default(),
            initial: InitialPose::default(),
            noise: NoiseConfig::default(),
        }
    }
}

fn check_interval(
    field: &'static str,
    v: [f64; 2],
    min: f64,
    max: f64,
    range: &'static str,
) -> Result<(), SimError> {
    check_range(field, v[0], min, max, range)?;
    check_range(field, v[1], min, max, range)?;
    if v[0] < v[1] {
        Ok(())
    } else {
        Err(SimError::Config { field, value: v[0], range: "min < max" })
    }
}

impl PlantConfig {
    /// Slope angle θ (rad).
    pub fn slope_rad(&self) -> f64 {
        self.slope_deg.to_radians()
    }

    /// The HROM parameters this plant realises: the robot variant with this config's gravity,
    /// torque limit and thrust limit.
    pub fn params(&self) -> hrom::Params {
        let mut p = self.robot.params();
        p.gravity = self.gravity;
        p.torque_max = self.torque_max;
        p.thrust_max = self.thrust_max;
        p
    }

    /// Checks every field; the error names the first bad one, its value and the allowed range.
    pub fn validate(&self) -> Result<(), SimError> {
        check_range("slope_deg", self.slope_deg, -180.0, 180.0, "[-180, 180] deg")?;
        check_range("mu", self.mu, 0.0, 10.0, "[0, 10]")?;
        check_range("gravity", self.gravity, 0.0, 100.0, "[0, 100] m/s²")?;
        check_range("dt", self.dt, 1e-5, 1e-2, "[1e-5, 1e-2] s")?;
        check_range("solver_iterations", self.solver_iterations as f64, 1.0, 100.0, "[1, 100]")?;
        check_range("contact_frequency", self.contact_frequency, 1.0, 1e4, "[1, 1e4] Hz")?;
        // 0 is undamped; a tiny positive ratio overflows Rapier's compliance (4 ζ² underflows)
        let zeta = self.contact_damping_ratio;
        check_range(
            "contact_damping_ratio",
            zeta,
            if zeta == 0.0 { 0.0 } else { 1e-6 },
            1e3,
            "0 or [1e-6, 1e3]",
        )?;
        check_range("torque_max", self.torque_max, 1e-3, 1e3, "[1e-3, 1e3] N·m")?;
        check_range("thrust_max", self.thrust_max, 0.0, 1e4, "[0, 1e4] N")?;
        check_range("foot_radius", self.foot_radius, 1e-4, 0.1, "[1e-4, 0.1] m")?;
        let jr = &self.joint_ranges;
        check_interval("joint_ranges.frontal", jr.frontal, -1.6, 1.6, "[-1.6, 1.6] rad, min < max")?;
        check_interval("joint_ranges.sagittal", jr.sagittal, -3.2, 3.2, "[-3.2, 3.2] rad, min < max")?;
        check_interval("joint_ranges.knee", jr.knee, -3.1, -0.01, "[-3.1, -0.01] rad, min < max")?;
        let lim = hrom::JointLimits::default();
        let leg = self.initial.leg;
        check_range("initial.leg[0] (phi)", leg[0], lim.phi[0], lim.phi[1], "[-1.2, 1.2] rad")?;
        check_range("initial.leg[1] (gamma)", leg[1], lim.gamma[0], lim.gamma[1], "[-0.6, 0.6] rad")?;
        check_range("initial.leg[2] (r)", leg[2], lim.r[0], lim.r[1], "[0.12, 0.38] m")?;
        check_range("initial.drop", self.initial.drop, 0.0, 10.0, "[0, 10] m")?;
        check_range("initial.x", self.initial.x, -1e4, 1e4, "[-1e4, 1e4] m")?;
        let n = &self.noise;
        for (field, v) in [
            ("noise.position", n.position),
            ("noise.attitude", n.attitude),
            ("noise.velocity", n.velocity),
            ("noise.omega", n.omega),
            ("noise.joint_angle", n.joint_angle),
            ("noise.joint_rate", n.joint_rate),
            ("noise.force", n.force),
        ] {
            check_range(field, v, 0.0, 1e3, "[0, 1e3] (SI unit of the channel)")?;
        }
        self.params().validate()?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid() {
        PlantConfig::default().validate().unwrap();
    }

    #[test]
    fn bad_values_name_the_field() {
        let c = PlantConfig { slope_deg: 200.0, ..Default::default() };
        assert!(PlantConfig { slope_deg: -30.0, ..Default::default() }.validate().is_ok());
        let e = c.validate().unwrap_err();
        assert!(matches!(e, SimError::Config { field: "slope_deg", .. }), "{e}");
        assert!(e.to_string().contains("slope_deg") && e.to_string().contains("200"));
        let c = PlantConfig { dt: f64::NAN, ..Default::default() };
        assert!(matches!(c.validate(), Err(SimError::Config { field: "dt", .. })));
        let mut c = PlantConfig::default();
        c.joint_ranges.knee = [-0.1, -1.0];
        assert!(matches!(c.validate(), Err(SimError::Config { field: "joint_ranges.knee", .. })));
        let mut c = PlantConfig::default();
        c.noise.force = -1.0;
        assert!(matches!(c.validate(), Err(SimError::Config { field: "noise.force", .. })));
        // undamped is fine, a denormal damping ratio (non-finite Rapier compliance) is not
        let c = PlantConfig { contact_damping_ratio: 0.0, ..Default::default() };
        c.validate().unwrap();
        let c = PlantConfig { contact_damping_ratio: 5e-324, ..Default::default() };
        assert!(matches!(c.validate(), Err(SimError::Config { field: "contact_damping_ratio", .. })));
    }
}

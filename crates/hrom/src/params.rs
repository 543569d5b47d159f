//! Physical parameters of Husky Carbon and HROM (DESIGN §3). Every field carries its unit; the
//! defaults are [`Params::husky`].
use crate::error::{check_finite, check_range, HromError};
use nalgebra::Vector3;

/// Compliant ground with Stribeck friction (paper Eq. 7).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundParams {
    /// Normal stiffness `k1` (N/m). Default 8000 (lab code; the paper prints 100, implausible).
    pub k1: f64,
    /// Normal damping `k2` (N·s/m). Default 268.
    pub k2: f64,
    /// Static friction coefficient `μ_s` (-). Default 1.8.
    pub mu_s: f64,
    /// Coulomb (dynamic) friction coefficient `μ_c` (-). Default 1.0.
    pub mu_c: f64,
    /// Viscous friction `μ_v` (N·s/m). Default 0.
    pub mu_v: f64,
    /// Stribeck velocity `v_s` (m/s). Default 1e-3.
    pub v_s: f64,
    /// Width of the `tanh` that smooths the paper's `sgn` (m/s). Default 1e-4.
    pub v_eps: f64,
}

impl Default for GroundParams {
    fn default() -> Self {
        Self { k1: 8000.0, k2: 268.0, mu_s: 1.8, mu_c: 1.0, mu_v: 0.0, v_s: 1e-3, v_eps: 1e-4 }
    }
}

/// Joint boxes of the HROM leg coordinates (DESIGN §3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Sagittal hip angle φ range (rad). Default [−1.2, 1.2].
    pub phi: [f64; 2],
    /// Frontal hip angle γ range (rad). Default [−0.6, 0.6].
    pub gamma: [f64; 2],
    /// Leg length r range (m). Default [0.12, 0.38].
    pub r: [f64; 2],
    /// Bound on |φ̇| (rad/s). Default 20.
    pub phi_rate: f64,
    /// Bound on |γ̇| (rad/s). Default 20.
    pub gamma_rate: f64,
    /// Bound on |ṙ| (m/s). Default 3.
    pub r_rate: f64,
    /// Bound on every |u_L| entry (rad/s² or m/s²). Default 200.
    pub accel: f64,
}

impl Default for JointLimits {
    fn default() -> Self {
        Self {
            phi: [-1.2, 1.2],
            gamma: [-0.6, 0.6],
            r: [0.12, 0.38],
            phi_rate: 20.0,
            gamma_rate: 20.0,
            r_rate: 3.0,
            accel: 200.0,
        }
    }
}

/// Husky Carbon parameters used by HROM and by the plant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// Total mass `m` lumped into the torso (kg). Default 6.32 (torso 5.0 + 4 × 0.33 legs).
    pub mass: f64,
    /// Diagonal of the torso inertia `J` about the COM, body axes (kg·m²).
    /// Default (0.0981867, 0.0844185, 0.164599).
    pub inertia: Vector3<f64>,
    /// Hip positions from the COM, body frame, `l_h,i` (m), legs FR, FL, HR, HL.
    /// Default front (0.176343, ∓0.045, 0.041523), hind (−0.218557, ∓0.045, 0.041523).
    pub hip_offset: [Vector3<f64>; 4],
    /// Torso COM from the torso geometric centre, body frame (m). Default (0.021107, 0, −0.041523).
    pub com_offset: Vector3<f64>,
    /// Magnitude of gravity (m/s²). Default 9.81.
    pub gravity: f64,
    /// Maximum total thrust ‖u_T‖ (N). Default 78.48 (4 fans × 19.62 N).
    pub thrust_max: f64,
    /// Nominal leg length (m). Default 0.30.
    pub nominal_leg_length: f64,
    /// Torso mass of the multibody plant (kg). Default 5.0.
    pub torso_mass: f64,
    /// Hip, thigh and shin link masses of the multibody plant (kg). Default (0.220, 0.060, 0.050).
    pub link_mass: [f64; 3],
    /// Thigh length (m). Default 0.20 (assumed, not published).
    pub thigh_length: f64,
    /// Shin length (m). Default 0.20 (assumed, not published).
    pub shin_length: f64,
    /// Joint torque limit of the plant (N·m). Default 10.
    pub torque_max: f64,
    /// Ground model (paper Eq. 7).
    pub ground: GroundParams,
    /// Joint boxes of the HROM leg coordinates.
    pub limits: JointLimits,
}

/// Hip position from the torso geometric centre (m), legs FR, FL, HR, HL (lab HROM code).
pub const HIP_FROM_CENTRE: [[f64; 3]; 4] =
    [[0.19745, -0.045, 0.0], [0.19745, 0.045, 0.0], [-0.19745, -0.045, 0.0], [-0.19745, 0.045, 0.0]];

impl Params {
    /// The paper's SimScape Husky: 6.32 kg in all (DESIGN §3).
    pub fn husky() -> Self {
        let com_offset = Vector3::new(0.021107, 0.0, -0.041523);
        let hip_offset = HIP_FROM_CENTRE.map(|h| Vector3::new(h[0], h[1], h[2]) - com_offset);
        let torso_mass = 5.0;
        let link_mass = [0.220, 0.060, 0.050];
        Self {
            mass: torso_mass + 4.0 * (link_mass[0] + link_mass[1] + link_mass[2]),
            inertia: Vector3::new(0.0981867, 0.0844185, 0.164599),
            hip_offset,
            com_offset,
            gravity: 9.81,
            thrust_max: 78.48,
            nominal_leg_length: 0.30,
            torso_mass,
            link_mass,
            thigh_length: 0.20,
            shin_length: 0.20,
            torque_max: 10.0,
            ground: GroundParams::default(),
            limits: JointLimits::default(),
        }
    }

    /// The hardware with its propulsion unit: 7.6 kg in all (the extra 1.28 kg sits on the torso).
    pub fn husky_hardware() -> Self {
        let mut p = Self::husky();
        p.torso_mass += 7.6 - p.mass;
        p.mass = 7.6;
        p
    }

    /// Nominal COM height above the ground with legs straight down at the nominal length (m).
    pub fn nominal_height(&self) -> f64 {
        self.nominal_leg_length - self.hip_offset[0].z
    }

    /// Checks every field; the error names the first bad one and its allowed range.
    pub fn validate(&self) -> Result<(), HromError> {
        check_range("mass", self.mass, 1e-3, 1e3)?;
        check_range("inertia.x", self.inertia.x, 1e-6, 1e3)?;
        check_range("inertia.y", self.inertia.y, 1e-6, 1e3)?;
        check_range("inertia.z", self.inertia.z, 1e-6, 1e3)?;
        for h in &self.hip_offset {
            for v in h.iter() {
                check_range("hip_offset", *v, -2.0, 2.0)?;
            }
        }
        for v in self.com_offset.iter() {
            check_range("com_offset", *v, -1.0, 1.0)?;
        }
        check_range("gravity", self.gravity, 0.0, 100.0)?;
        check_range("thrust_max", self.thrust_max, 0.0, 1e4)?;
        check_range("torso_mass", self.torso_mass, 1e-3, 1e3)?;
        for m in &self.link_mass {
            check_range("link_mass", *m, 1e-4, 1e2)?;
        }
        check_range("thigh_length", self.thigh_length, 1e-3, 2.0)?;
        check_range("shin_length", self.shin_length, 1e-3, 2.0)?;
        check_range("torque_max", self.torque_max, 0.0, 1e4)?;
        let g = &self.ground;
        check_range("ground.k1", g.k1, 0.0, 1e9)?;
        check_range("ground.k2", g.k2, 0.0, 1e9)?;
        check_range("ground.mu_s", g.mu_s, 0.0, 100.0)?;
        check_range("ground.mu_c", g.mu_c, 0.0, 100.0)?;
        check_range("ground.mu_v", g.mu_v, 0.0, 1e6)?;
        check_range("ground.v_s", g.v_s, 1e-12, 1e3)?;
        check_range("ground.v_eps", g.v_eps, 1e-12, 1e3)?;
        let l = &self.limits;
        check_range("limits.phi[0]", l.phi[0], -core::f64::consts::PI, l.phi[1])?;
        check_range("limits.phi[1]", l.phi[1], l.phi[0], core::f64::consts::PI)?;
        check_range("limits.gamma[0]", l.gamma[0], -core::f64::consts::PI, l.gamma[1])?;
        check_range("limits.gamma[1]", l.gamma[1], l.gamma[0], core::f64::consts::PI)?;
        check_range("limits.r[0]", l.r[0], 1e-3, l.r[1])?;
        check_range("limits.r[1]", l.r[1], l.r[0], 5.0)?;
        check_range("limits.phi_rate", l.phi_rate, 0.0, 1e4)?;
        check_range("limits.gamma_rate", l.gamma_rate, 0.0, 1e4)?;
        check_range("limits.r_rate", l.r_rate, 0.0, 1e4)?;
        check_range("limits.accel", l.accel, 0.0, 1e6)?;
        check_range("nominal_leg_length", self.nominal_leg_length, l.r[0], l.r[1])?;
        check_finite("nominal_leg_length", self.nominal_leg_length)
    }
}

impl Default for Params {
    fn default() -> Self {
        Self::husky()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_match_design() {
        let p = Params::husky();
        assert!((p.mass - 6.32).abs() < 1e-12);
        assert!((p.hip_offset[0] - Vector3::new(0.176343, -0.045, 0.041523)).norm() < 1e-12);
        assert!((p.hip_offset[3] - Vector3::new(-0.218557, 0.045, 0.041523)).norm() < 1e-12);
        assert!((p.nominal_height() - 0.258477).abs() < 1e-9);
        assert!(p.validate().is_ok());
        let hw = Params::husky_hardware();
        assert!((hw.mass - 7.6).abs() < 1e-12);
        assert!((hw.torso_mass + 4.0 * 0.33 - 7.6).abs() < 1e-12);
    }

    #[test]
    fn validate_names_the_field() {
        let mut p = Params::husky();
        p.ground.k1 = f64::NAN;
        assert_eq!(p.validate(), Err(HromError::NonFinite { field: "ground.k1" }));
        let mut p = Params::husky();
        p.mass = -1.0;
        assert!(matches!(p.validate(), Err(HromError::OutOfRange { field: "mass", .. })));
    }
}

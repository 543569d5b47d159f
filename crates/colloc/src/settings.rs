//! Settings of the transcription, the SCP loop and the MPC, each with `Default` and `validate()`.

use crate::bounds;
use crate::error::{check_max, check_range, CollocError};
use crate::gait::GaitSchedule;

/// Cost weights. Every term is integrated over time (trapezoidal knot weights, unit 1/s), so the
/// cost does not scale with the number of knots.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Weights {
    /// COM position error along the slope and across it (1/(m²·s)). Default 20.
    pub position_xy: f64,
    /// COM height error (1/(m²·s)). Default 400.
    pub height: f64,
    /// Body velocity error, S frame (s/m²·1/s). Default 40.
    pub velocity: f64,
    /// Attitude error `‖log(R_refᵀ R)‖²` (1/(rad²·s)). Default 100.
    pub attitude: f64,
    /// Body rate ω (1/(rad²·s)). Default 2.
    pub omega: f64,
    /// Leg posture error to the nominal (φ, γ, r) (per rad² or m², per s). Default 1.
    pub posture: f64,
    /// Joint rates q̇_L. Default 0.01.
    pub joint_rate: f64,
    /// Joint accelerations u_L. Default 1e-5.
    pub joint_accel: f64,
    /// Normal GRF component (1/(N²·s)). Default 1e-4.
    pub grf_normal: f64,
    /// Tangential GRF components (1/(N²·s)); larger than the normal one keeps feet off the cone
    /// edge and lets thrust take a share of the slope-parallel load. Default 2e-3.
    pub grf_tangential: f64,
    /// Thrust components (1/(N²·s)): thrust is the expensive resource. Default 1e-2.
    pub thrust: f64,
    /// Exact L1 penalty λ on virtual control of defects and foot constraints. Default 1e3.
    pub virtual_control: f64,
}

impl Default for Weights {
    fn default() -> Self {
        Self {
            position_xy: 20.0,
            height: 400.0,
            velocity: 40.0,
            attitude: 100.0,
            omega: 2.0,
            posture: 1.0,
            joint_rate: 0.01,
            joint_accel: 1e-5,
            grf_normal: 1e-4,
            grf_tangential: 2e-3,
            thrust: 1e-2,
            virtual_control: 1e3,
        }
    }
}

/// Body and leg reference (DESIGN §5).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Reference {
    /// Body speed up the slope (m/s). Default 0.15.
    pub speed: f64,
    /// COM height above the slope (m). Default 0.2585.
    pub height: f64,
    /// Nominal leg posture (φ rad, γ rad, r m). Default (0, 0, 0.30).
    pub posture: [f64; 3],
    /// Stance lean λ ∈ [0, 1] (–): footholds move down the slope by `λ h tan θ` (limited by the
    /// legs' reach, see [`Reference::lean_shift`]), the down-slope offset of the COM's gravity
    /// line, so that at λ = 1 the support centre sits on that line (up to the hips' 2 cm fore/aft
    /// asymmetry about the COM) and the stance legs lean towards plumb. Without it (λ = 0, the
    /// paper's stance under the hips) the slope-parallel weight `m g sin θ` pitches the body about
    /// the feet with lever `h`, and the hind feet and joints carry the difference; thrust takes it
    /// in the paper. The posture reference (φ, r) leans with the feet. Default 0.
    pub lean: f64,
    /// Body reference over the feet's own grounds (a terrain of several facets): while a
    /// foot has a ground other than the planning plane, the COM reference is `height` above the
    /// line from the hind hips' ground to the front hips' and pitched along it (nose up where
    /// the ground rises ahead), instead of `height` above the plane and level with it; without
    /// such a ground it is the plain reference, bit for bit; its vertical velocity and pitch
    /// rate are the pose's along the reference's motion. Default false. Measured (README,
    /// Terrain): told the terrain (`truth`) the thrust-less recipe climbs flat → 30° and
    /// flat → 20° within 1 cm (4.6 and 3.0 mm against 32.0 and 27.8 mm); with the estimator's
    /// foothold map it slips more at concave edges (the defaults with it, six profiles × seeds
    /// 0–7: 21 of 48 runs within 1 cm against 36, two falls against none) and adds nothing to
    /// the thrust-less recipe (which needed the plane kept level sideways,
    /// `estimation.plane.level_sideways`: with both, flat → 30° 60.5–70.7 mm on the slope over
    /// seeds 0–3, against 60.1–64.3 with the plane alone).
    pub follow_ground: bool,
}

impl Reference {
    /// Largest down-slope foothold shift of [`Reference::lean`] (m).
    pub const MAX_LEAN_SHIFT: f64 = hrom::kinematics::MAX_LEAN_SHIFT;
    /// Share of the leg's length limit `r_max` that a leaned stance leg may use (–): the rest is
    /// left for the stride and the body's motion.
    pub const LEAN_REACH: f64 = hrom::kinematics::LEAN_REACH;

    /// Down-slope foothold shift on a slope of `slope_rad` for a robot of `params` (m, ≤ 0 along
    /// x of S): `−λ h tan θ`, limited to [`Reference::MAX_LEAN_SHIFT`] and to what keeps a leaned
    /// leg within [`Reference::LEAN_REACH`] of `r_max` at the hip height `h + z_hip`
    /// ([`hrom::kinematics::lean_shift`]).
    pub fn lean_shift(&self, slope_rad: f64, params: &hrom::Params) -> f64 {
        hrom::kinematics::lean_shift(self.lean, self.height, slope_rad, params)
    }

    /// The HROM leg coordinates `(φ, γ, r)` of a stance leg on its leaned foothold, hip at
    /// `h + z_hip` above the slope (φ > 0: foot behind the hip); `posture` when λ = 0.
    pub fn leaned_posture(&self, slope_rad: f64, params: &hrom::Params) -> [f64; 3] {
        let shift = self.lean_shift(slope_rad, params);
        if shift == 0.0 {
            return self.posture;
        }
        let hip = self.height + params.hip_offset[0].z;
        [(-shift).atan2(hip), self.posture[1], shift.hypot(hip)]
    }
}

impl Default for Reference {
    fn default() -> Self {
        Self { speed: 0.15, height: 0.2585, posture: [0.0, 0.0, 0.30], lean: 0.0, follow_ground: false }
    }
}

/// Which transcription a [`ProblemSettings`] builds, with the settings that only it has.
///
/// Config: a name, `formulation = "full"` or `formulation = "torso"` (no joint-torque rows), or a
/// table for the torso transcription's settings,
/// `[mpc.problem.formulation.torso]` / `joint_torque_max = 9.0`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Formulation {
    /// The paper's: HROM's full state (legs included, 36 tangent entries + 27 inputs per knot),
    /// joint boxes, foot equalities.
    #[default]
    Full,
    /// Torso only (12 tangent entries + 15 inputs per knot): the massless legs are condensed out
    /// by inverse kinematics to the foot targets, which the full transcription holds by equality
    /// anyway; the leg length is kept as a linearised reach bound. See
    /// [`crate::transcription::torso`].
    Torso {
        /// Bound on the plant's joint torques that the stance forces need,
        /// `|J_pᵀ Rᵀ u_g,i| ≤ τ_max` per joint (N·m, linearised about the iterate's leg posture;
        /// see [`hrom::kinematics::KneeLeg::torque_map`]). The plant applies more than this
        /// share: its stance feed-forward maps the force at the ball's contact point (15 mm below
        /// the foot centre, ≈ 0.3–0.5 N·m more on slopes) and adds PD and gravity compensation —
        /// leave a margin to the motor limit. 0 (default) leaves the rows out.
        joint_torque_max: f64,
    },
}

impl Formulation {
    /// Names of the transcriptions, as [`Formulation::as_str`] spells them.
    pub const NAMES: [&'static str; 2] = ["full", "torso"];

    /// The torso transcription without joint-torque rows (the [`MpcSettings`] default).
    pub const fn torso() -> Self {
        Formulation::Torso { joint_torque_max: 0.0 }
    }

    /// Stable snake-case name (`"full"`, `"torso"`; for logs, JSON and the CLI).
    pub fn as_str(&self) -> &'static str {
        match self {
            Formulation::Full => "full",
            Formulation::Torso { .. } => "torso",
        }
    }

    /// The transcription called `name` ([`Formulation::NAMES`]) with its default settings.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "full" => Some(Formulation::Full),
            "torso" => Some(Formulation::torso()),
            _ => None,
        }
    }

    /// Validates the transcription's own settings; the error names the field.
    pub fn validate(&self) -> Result<(), CollocError> {
        match *self {
            Formulation::Full => Ok(()),
            Formulation::Torso { joint_torque_max } => check_range(
                "formulation.joint_torque_max",
                joint_torque_max,
                joint_torque_max >= 0.0,
                ">= 0 N·m",
            ),
        }
    }
}

/// Serde form of the transcriptions with settings: `{ torso = { joint_torque_max = … } }`.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
enum FormulationTable {
    Full {},
    Torso {
        #[serde(default)]
        joint_torque_max: f64,
    },
}

/// A transcription with its default settings as its name, otherwise as a table (so that a
/// config laid over the defaults may replace it by either form).
impl serde::Serialize for Formulation {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match *self {
            Formulation::Torso { joint_torque_max } if joint_torque_max != 0.0 => {
                FormulationTable::Torso { joint_torque_max }.serialize(s)
            }
            _ => s.serialize_str(self.as_str()),
        }
    }
}

impl<'de> serde::Deserialize<'de> for Formulation {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = Formulation;
            fn expecting(&self, f: &mut core::fmt::Formatter) -> core::fmt::Result {
                f.write_str("a transcription name (\"full\", \"torso\") or a table such as { torso = { joint_torque_max = 9.0 } }")
            }
            fn visit_str<E: serde::de::Error>(self, name: &str) -> Result<Formulation, E> {
                Formulation::from_name(name).ok_or_else(|| E::unknown_variant(name, &Formulation::NAMES))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<Formulation, A::Error> {
                let t = serde::Deserialize::deserialize(serde::de::value::MapAccessDeserializer::new(map))?;
                Ok(match t {
                    FormulationTable::Full {} => Formulation::Full,
                    FormulationTable::Torso { joint_torque_max } => Formulation::Torso { joint_torque_max },
                })
            }
        }
        d.deserialize_any(Visitor)
    }
}

/// The horizon and constraint data of one transcription.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ProblemSettings {
    /// Number of knots N (≥ 2). Default 17 (one trot period with 16 intervals).
    pub knots: usize,
    /// Knot intervals per gait period; the step is `h = period / intervals_per_period` (s).
    /// Default 16.
    pub intervals_per_period: usize,
    /// Planning friction coefficient μ_plan (> 0). Default 0.7.
    pub mu: f64,
    /// Thrust bound ‖u_T‖ ≤ T_max (N, ≥ 0; 0 disables thrust). Default 78.48.
    pub thrust_max: f64,
    /// Upper bound on each normal force (N). Default 150.
    pub grf_max: f64,
    /// Require the body velocity at the last knot to equal the reference (virtual-control
    /// penalised like the defects). Off by default (DESIGN §5: no terminal constraint); with it on,
    /// a plan must actually climb, so that a slope steeper than atan(μ) without thrust is
    /// infeasible instead of a plan that slides back. Default false.
    pub terminal_velocity: bool,
    /// Gait schedule.
    pub gait: GaitSchedule,
    /// Body and leg reference.
    pub reference: Reference,
    /// Cost weights.
    pub weights: Weights,
    /// Transcription: [`Formulation::Full`] (default, the paper's) or [`Formulation::Torso`]
    /// (legs condensed out), with the settings of that transcription.
    pub formulation: Formulation,
    /// Each foot's friction cone about its own ground normal ([`crate::Mpc::set_foot_normals`])
    /// instead of the planning frame's z: the cone rows get a dense 3×3 block per foot and knot
    /// (a different QP structure; with every normal along z the plan is the same up to the
    /// factorisation's round-off). For footholds on two facets (a flat approach meeting a slope).
    /// Default false.
    pub local_cones: bool,
    /// Plan with the full gravity vector of the estimated planning frame Ŝ
    /// ([`crate::Mpc::set_gravity`]: the closed loop passes the estimate's when this is on)
    /// instead of the paper's `g_S(θ̂) = g (−sin θ̂, 0, −cos θ̂)` from the slope angle alone: a
    /// plane tilted sideways against gravity — footholds on two facets across a transition, a
    /// side slope — then has its lateral part `g_y` in the dynamics. Default false. Measured
    /// (README, Terrain): the thrust-less recipe without the plane kept level sideways falls at
    /// flat → 30° in every seed of 0–3 without it and climbs 2.6 m in each with it.
    pub lateral_gravity: bool,
    /// The friction cones' margin across a convex edge, `s ∈ (0, 1]` (–): with `local_cones`,
    /// while a front foot's ground normal ([`crate::Mpc::set_foot_normals`]) is more than
    /// `transition_angle_deg` from a hind foot's and turned forward of it (the ground falls away
    /// ahead: a crest, or a slope that eases), every cone is planned with `s μ` instead of `μ`.
    /// The HROM's dynamics know one plane; across such an edge a front foot lands below the
    /// chord the foothold map knows and late, and the hind feet carry the body alone at their
    /// planned cones' edge. A concave edge keeps `μ`. Default 1 (no margin).
    pub transition_mu_scale: f64,
    /// Angle between a front and a hind foot's ground normals above which they stand on two
    /// facets (deg, [0, 180]). Default 10.
    pub transition_angle_deg: f64,
}

impl Default for ProblemSettings {
    fn default() -> Self {
        Self {
            knots: 17,
            intervals_per_period: 16,
            mu: 0.7,
            thrust_max: 78.48,
            grf_max: 150.0,
            terminal_velocity: false,
            gait: GaitSchedule::trot(),
            reference: Reference::default(),
            weights: Weights::default(),
            formulation: Formulation::Full,
            local_cones: false,
            lateral_gravity: false,
            transition_mu_scale: 1.0,
            transition_angle_deg: 10.0,
        }
    }
}

impl ProblemSettings {
    /// Knot step `h` (s).
    pub fn h(&self) -> f64 {
        self.gait.period / self.intervals_per_period as f64
    }

    /// Validates every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), CollocError> {
        check_range("knots", self.knots as f64, self.knots >= 2, ">= 2")?;
        check_max("knots", self.knots as u64, bounds::KNOTS_MAX as u64, bounds::KNOTS_WHY)?;
        check_range(
            "intervals_per_period",
            self.intervals_per_period as f64,
            self.intervals_per_period >= 1,
            ">= 1",
        )?;
        check_max(
            "intervals_per_period",
            self.intervals_per_period as u64,
            bounds::INTERVALS_PER_PERIOD_MAX as u64,
            bounds::INTERVALS_PER_PERIOD_WHY,
        )?;
        check_range("h", self.h(), self.h() > 0.0, "> 0 s")?;
        check_range("mu", self.mu, self.mu > 0.0, "> 0")?;
        check_range("thrust_max", self.thrust_max, self.thrust_max >= 0.0, ">= 0 N")?;
        check_range("grf_max", self.grf_max, self.grf_max > 0.0, "> 0 N")?;
        check_range(
            "transition_mu_scale",
            self.transition_mu_scale,
            self.transition_mu_scale > 0.0 && self.transition_mu_scale <= 1.0,
            "(0, 1]",
        )?;
        check_range(
            "transition_angle_deg",
            self.transition_angle_deg,
            (0.0..=180.0).contains(&self.transition_angle_deg),
            "[0, 180] deg",
        )?;
        self.formulation.validate()?;
        check_range("reference.height", self.reference.height, self.reference.height > 0.0, "> 0 m")?;
        check_range(
            "reference.lean",
            self.reference.lean,
            (0.0..=1.0).contains(&self.reference.lean),
            "[0, 1]",
        )?;
        check_range(
            "reference.speed",
            self.reference.speed,
            self.reference.speed.abs() < 5.0,
            "|v| < 5 m/s",
        )?;
        let w = &self.weights;
        let ws = [
            ("weights.position_xy", w.position_xy),
            ("weights.height", w.height),
            ("weights.velocity", w.velocity),
            ("weights.attitude", w.attitude),
            ("weights.omega", w.omega),
            ("weights.posture", w.posture),
            ("weights.joint_rate", w.joint_rate),
            ("weights.joint_accel", w.joint_accel),
            ("weights.grf_normal", w.grf_normal),
            ("weights.grf_tangential", w.grf_tangential),
            ("weights.thrust", w.thrust),
        ];
        for (f, v) in ws {
            check_range(f, v, v >= 0.0, ">= 0")?;
        }
        check_range("weights.virtual_control", w.virtual_control, w.virtual_control > 0.0, "> 0")?;
        self.gait.validate(self.intervals_per_period)
    }
}

/// SCvx loop settings (Mao, Szmuk, Açıkmeşe 2018).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ScpSettings {
    /// Maximum SCP iterations (QP solves). Default 60.
    pub max_iterations: usize,
    /// Converged when the max nonlinear defect (paper form, every state entry) and the max foot
    /// constraint error are at most this. Default 1e-6.
    pub defect_tol: f64,
    /// …and the max virtual control |ν| is at most this. Default 1e-8.
    pub virtual_tol: f64,
    /// …and the predicted reduction of the penalised cost is at most `opt_tol · max(1, J)`.
    /// Default 1e-6.
    pub opt_tol: f64,
    /// Initial trust radius (scaled ∞-norm of the step). Default 1.
    pub trust_init: f64,
    /// Smallest trust radius before giving up. Default 1e-6.
    pub trust_min: f64,
    /// Largest trust radius. Default 10.
    pub trust_max: f64,
    /// Reject the step if ρ < rho0. Default 0.
    pub rho0: f64,
    /// Shrink the radius if ρ < rho1. Default 0.25.
    pub rho1: f64,
    /// Grow the radius if ρ ≥ rho2. Default 0.7.
    pub rho2: f64,
    /// Shrink factor (< 1). Default 0.5.
    pub shrink: f64,
    /// Grow factor (> 1). Default 2.
    pub grow: f64,
    /// Clarabel iteration cap per QP. Default 60.
    pub qp_max_iter: u32,
    /// Clarabel feasibility / gap tolerance. Default 1e-9.
    pub qp_tol: f64,
    /// Second-order correction step when ρ < ρ2 (cures the Maratos effect of the L1 merit; one
    /// extra QP solve with the same matrix). Default true.
    pub second_order_correction: bool,
    /// Clarabel iterative refinement of KKT solves. Default true.
    pub qp_refinement: bool,
}

impl Default for ScpSettings {
    fn default() -> Self {
        Self {
            max_iterations: 60,
            defect_tol: 1e-6,
            virtual_tol: 1e-8,
            opt_tol: 1e-6,
            trust_init: 1.0,
            trust_min: 1e-6,
            trust_max: 10.0,
            rho0: 0.0,
            rho1: 0.25,
            rho2: 0.7,
            shrink: 0.5,
            grow: 2.0,
            qp_max_iter: 60,
            qp_tol: 1e-9,
            second_order_correction: true,
            qp_refinement: true,
        }
    }
}

impl ScpSettings {
    /// Validates every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), CollocError> {
        check_range("scp.max_iterations", self.max_iterations as f64, self.max_iterations >= 1, ">= 1")?;
        check_max(
            "scp.max_iterations",
            self.max_iterations as u64,
            bounds::SCP_ITERATIONS_MAX as u64,
            bounds::SCP_ITERATIONS_WHY,
        )?;
        check_range("scp.defect_tol", self.defect_tol, self.defect_tol > 0.0, "> 0")?;
        check_range("scp.virtual_tol", self.virtual_tol, self.virtual_tol > 0.0, "> 0")?;
        check_range("scp.opt_tol", self.opt_tol, self.opt_tol > 0.0, "> 0")?;
        check_range("scp.trust_min", self.trust_min, self.trust_min > 0.0, "> 0")?;
        check_range(
            "scp.trust_init",
            self.trust_init,
            self.trust_init >= self.trust_min && self.trust_init <= self.trust_max,
            "[trust_min, trust_max]",
        )?;
        check_range(
            "scp.rho1",
            self.rho1,
            self.rho0 <= self.rho1 && self.rho1 <= self.rho2 && self.rho2 < 1.0,
            "rho0 <= rho1 <= rho2 < 1",
        )?;
        check_range("scp.shrink", self.shrink, self.shrink > 0.0 && self.shrink < 1.0, "(0, 1)")?;
        check_range("scp.grow", self.grow, self.grow >= 1.0, ">= 1")?;
        check_range("scp.qp_max_iter", self.qp_max_iter as f64, self.qp_max_iter >= 1, ">= 1")?;
        check_max(
            "scp.qp_max_iter",
            self.qp_max_iter.into(),
            bounds::QP_ITERATIONS_MAX.into(),
            bounds::QP_ITERATIONS_WHY,
        )?;
        check_range("scp.qp_tol", self.qp_tol, self.qp_tol > 0.0, "> 0")
    }
}

/// Receding-horizon settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MpcSettings {
    /// Horizon shape and constraints. Default: 9 knots, 8 intervals per period (h = 62.5 ms),
    /// i.e. one trot period, and the torso-only transcription ([`Formulation::Torso`]: the same
    /// plans as the full one up to the joint boxes, at a third of the tick time — README).
    pub problem: ProblemSettings,
    /// SCP settings per tick; `max_iterations` is the per-tick cap and `qp_tol` the Clarabel
    /// tolerance of warm ticks. Default 1 iteration, no second-order correction, Clarabel
    /// tolerance 1e-5 without iterative refinement (1e-5 needs ~12 interior-point iterations
    /// instead of ~15 at 1e-7, and one linearised step per tick does not need more: its nonlinear
    /// defects are ~1e-2).
    pub scp: ScpSettings,
    /// SCP iteration cap of a cold-start tick (first tick or after [`crate::Mpc::reset`]), with
    /// second-order correction, so that warm starts begin from a converged plan. Default 30.
    pub cold_start_iterations: usize,
    /// Clarabel feasibility / gap tolerance of the cold-start tick (warm ticks use
    /// `scp.qp_tol`): the cold start iterates to convergence (defects ≤ `scp.defect_tol`), which
    /// needs accurate QP solutions. Default 1e-7.
    pub cold_start_qp_tol: f64,
}

impl Default for MpcSettings {
    fn default() -> Self {
        Self {
            problem: ProblemSettings {
                knots: 9,
                intervals_per_period: 8,
                formulation: Formulation::torso(),
                ..ProblemSettings::default()
            },
            scp: ScpSettings {
                max_iterations: 1,
                qp_max_iter: 30,
                qp_tol: 1e-5,
                second_order_correction: false,
                qp_refinement: false,
                ..ScpSettings::default()
            },
            cold_start_iterations: 30,
            cold_start_qp_tol: 1e-7,
        }
    }
}

impl MpcSettings {
    /// Validates both parts.
    pub fn validate(&self) -> Result<(), CollocError> {
        self.problem.validate()?;
        self.scp.validate()?;
        check_range(
            "cold_start_iterations",
            self.cold_start_iterations as f64,
            self.cold_start_iterations >= 1,
            ">= 1",
        )?;
        check_max(
            "cold_start_iterations",
            self.cold_start_iterations as u64,
            bounds::SCP_ITERATIONS_MAX as u64,
            bounds::SCP_ITERATIONS_WHY,
        )?;
        if self.problem.formulation == Formulation::Full {
            // the full transcription prebuilds one QP structure per contact pattern of a period
            let product = self.problem.knots.saturating_mul(self.problem.intervals_per_period);
            check_max(
                "knots × intervals_per_period (full transcription)",
                product as u64,
                bounds::FULL_MPC_KNOT_INTERVALS_MAX as u64,
                bounds::FULL_MPC_KNOT_INTERVALS_WHY,
            )?;
        }
        check_range("cold_start_qp_tol", self.cold_start_qp_tol, self.cold_start_qp_tol > 0.0, "> 0")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lean_shift_puts_the_support_under_the_com() {
        let p = hrom::Params::husky();
        let mut rf = Reference { height: 0.2, ..Reference::default() };
        assert_eq!(rf.lean_shift(0.5, &p), 0.0);
        assert_eq!(rf.leaned_posture(0.5, &p), rf.posture);
        rf.lean = 1.0;
        // where the COM's gravity line c + s g_S(θ) meets the slope z = 0: x = −h g_x / g_z
        let g = hrom::dynamics::gravity_in_slope_frame(9.81, 0.5);
        assert!((rf.lean_shift(0.5, &p) + 0.2 * g.x / g.z).abs() < 1e-12);
        // the leaned posture puts the foot there: −r sin φ = shift, r cos φ = hip height
        let [phi, _, r] = rf.leaned_posture(0.5, &p);
        let hip = 0.2 + p.hip_offset[0].z;
        assert!(
            (-r * phi.sin() - rf.lean_shift(0.5, &p)).abs() < 1e-12 && (r * phi.cos() - hip).abs() < 1e-12
        );
        rf.lean = 0.5;
        assert!((rf.lean_shift(0.5, &p) + 0.1 * 0.5f64.tan()).abs() < 1e-12);
        // limits: 0.2 m at this height; reach at the default height (hip 0.30 m, r ≤ 0.9·0.38)
        rf.lean = 1.0;
        assert_eq!(rf.lean_shift(1.5, &p), -Reference::MAX_LEAN_SHIFT);
        let tall = Reference { lean: 1.0, ..Reference::default() };
        let reach = (0.342f64.powi(2) - (0.2585 + p.hip_offset[0].z).powi(2)).sqrt();
        assert!((tall.lean_shift(1.2, &p) + reach).abs() < 1e-12, "{}", tall.lean_shift(1.2, &p));
        let [_, _, r] = tall.leaned_posture(1.2, &p);
        assert!((r - 0.342).abs() < 1e-12);
        // continuous into walls and overhangs
        assert_eq!(rf.lean_shift(core::f64::consts::FRAC_PI_2, &p), -Reference::MAX_LEAN_SHIFT);
        assert_eq!(rf.lean_shift(2.0, &p), -Reference::MAX_LEAN_SHIFT);
        assert!(
            (rf.lean_shift(core::f64::consts::FRAC_PI_2 - 1e-9, &p) + Reference::MAX_LEAN_SHIFT).abs()
                < 1e-12
        );
        let ps = ProblemSettings { reference: Reference { lean: 1.2, ..rf }, ..Default::default() };
        assert!(ps.validate().unwrap_err().to_string().contains("reference.lean"));
    }

    /// Every size bound accepts its bound and refuses one more, naming the field and the bound.
    #[test]
    fn sizes_are_bounded() {
        use crate::bounds::*;
        let too_large = |e: CollocError, f: &str, m: u64| match e {
            CollocError::TooLarge { field, value, max, .. } => {
                assert_eq!((field, max), (f, m));
                assert_eq!(value, m + 1);
                let msg = e.to_string();
                assert!(msg.contains(f) && msg.contains(&m.to_string()), "{msg}");
            }
            other => panic!("{f}: expected TooLarge, got {other:?}"),
        };
        let at = ProblemSettings { knots: KNOTS_MAX, ..Default::default() };
        at.validate().unwrap();
        let above = ProblemSettings { knots: KNOTS_MAX + 1, ..Default::default() };
        too_large(above.validate().unwrap_err(), "knots", KNOTS_MAX as u64);
        let at = ProblemSettings { intervals_per_period: INTERVALS_PER_PERIOD_MAX, ..Default::default() };
        at.validate().unwrap();
        let above =
            ProblemSettings { intervals_per_period: INTERVALS_PER_PERIOD_MAX + 8, ..Default::default() };
        let e = above.validate().unwrap_err();
        assert!(matches!(e, CollocError::TooLarge { field: "intervals_per_period", .. }), "{e:?}");
        let at = ScpSettings {
            max_iterations: SCP_ITERATIONS_MAX,
            qp_max_iter: QP_ITERATIONS_MAX,
            ..Default::default()
        };
        at.validate().unwrap();
        let above = ScpSettings { max_iterations: SCP_ITERATIONS_MAX + 1, ..Default::default() };
        too_large(above.validate().unwrap_err(), "scp.max_iterations", SCP_ITERATIONS_MAX as u64);
        let above = ScpSettings { qp_max_iter: QP_ITERATIONS_MAX + 1, ..Default::default() };
        too_large(above.validate().unwrap_err(), "scp.qp_max_iter", QP_ITERATIONS_MAX.into());
        let mpc = MpcSettings { cold_start_iterations: SCP_ITERATIONS_MAX, ..Default::default() };
        mpc.validate().unwrap();
        let mpc = MpcSettings { cold_start_iterations: SCP_ITERATIONS_MAX + 1, ..Default::default() };
        too_large(mpc.validate().unwrap_err(), "cold_start_iterations", SCP_ITERATIONS_MAX as u64);
        // the full MPC's structures: 33 × 32 is at the bound, 129 × 16 above it; the torso one
        // (one structure) takes the largest horizon on the finest grid
        let mut mpc = MpcSettings::default();
        mpc.problem.formulation = Formulation::Full;
        (mpc.problem.knots, mpc.problem.intervals_per_period) = (33, 32);
        assert_eq!(33 * 32, FULL_MPC_KNOT_INTERVALS_MAX);
        mpc.validate().unwrap();
        (mpc.problem.knots, mpc.problem.intervals_per_period) = (129, 16);
        let e = mpc.validate().unwrap_err();
        assert!(matches!(e, CollocError::TooLarge { value: 2064, .. }), "{e:?}");
        mpc.problem.formulation = Formulation::torso();
        (mpc.problem.knots, mpc.problem.intervals_per_period) = (KNOTS_MAX, INTERVALS_PER_PERIOD_MAX);
        mpc.validate().unwrap();
    }
}

//! # hrom — the Husky reduced-order model
//!
//! HROM of Salagame et al., "Quadrupedal Locomotion Control On Inclined Surfaces Using Collocation
//! Method" (§III-B, §III-C): a rigid torso on SO(3) carrying all the mass, four massless legs with a
//! frontal hip angle γ, a sagittal hip angle φ and a prismatic length r, thrust at the centre of mass
//! and a compliant ground with Stribeck friction.
//!
//! This crate owns the model and nothing else: dynamics `f_ROM`, its analytic Jacobians, leg
//! kinematics and inverse kinematics, the ground model and small integrators. It is `#![no_std]`
//! without `alloc`, so the compiler proves it never touches a heap; every hot function writes into
//! a caller buffer or returns a fixed-size value. It must not know about planners or simulators.
//!
//! ## Symbols (code name → paper)
//! | code | paper | meaning |
//! |---|---|---|
//! | [`State`] `x` | Eq. 5 | `[q_L, q̇_L, vec(R), p_b, ω_b, ṗ_b]`, 42 entries ([`layout`]) |
//! | [`Input`] `u` | Eq. 4–5 | `[u_L, u_g, u_T]`, 27 entries |
//! | [`Model::f`] | Eq. 6 `f_ROM` | `ẋ = f_ROM(x, u)` |
//! | [`Model::jacobians`] | — | `∂f/∂x` (42×42), `∂f/∂u` (42×27) |
//! | [`kinematics::leg_vector`] | Eq. 1 | `l_i = l_h,i + R_x(γ) R_y(φ) [0, 0, −r]ᵀ` |
//! | [`ground::ground_force`] | Eq. 7 | compliant ground, Stribeck friction |
//! | [`integrate::euler_step`] | Eq. 8 | `x_k+1 = x_k + Δt f_ROM(x_k, u_k)` |
//!
//! Frames (DESIGN §2): the slope frame S has x up the slope, z along the surface normal; gravity is
//! tilted, `g_S(θ) = g (−sin θ, 0, −cos θ)`. `R` maps body vectors into S. Legs: 0 FR, 1 FL, 2 HR,
//! 3 HL. The frontal joint is proximal (torso → frontal → sagittal), as on the hardware.
//!
//! ## Panics
//! Functions taking a `leg: usize` panic if `leg >= 4` (a programming error, like an index).
//! Numerical input never panics: non-finite values propagate or are reported by the `check_*`
//! functions and [`Model::new`].
#![no_std]
#![forbid(unsafe_code)]

pub mod dynamics;
pub mod error;
pub mod ground;
pub mod integrate;
pub mod interp;
pub mod kinematics;
pub mod layout;
pub mod params;
pub mod so3;

pub use dynamics::{gravity_in_slope_frame, Model};
pub use error::HromError;
pub use params::{GroundParams, JointLimits, Params};

use nalgebra::{SMatrix, SVector};

/// Number of state entries (paper Eq. 5).
pub const NX: usize = 42;
/// Number of input entries: 12 joint accelerations, 12 GRF components, 3 thrust components.
pub const NU: usize = 27;
/// Number of leg joint coordinates `q_L` (3 per leg).
pub const NQ: usize = 12;
/// Number of legs (0 FR, 1 FL, 2 HR, 3 HL).
pub const N_LEGS: usize = 4;

/// HROM state `x` (paper Eq. 5), layout in [`layout`].
pub type State = SVector<f64, NX>;
/// HROM input `u = [u_L, u_g, u_T]`, layout in [`layout`].
pub type Input = SVector<f64, NU>;
/// `∂f/∂x`, NX×NX.
pub type Dfdx = SMatrix<f64, NX, NX>;
/// `∂f/∂u`, NX×NU.
pub type Dfdu = SMatrix<f64, NX, NU>;
/// Jacobian of a 3-vector (foot position or velocity) with respect to the state, 3×NX.
pub type Jac3x = SMatrix<f64, 3, NX>;

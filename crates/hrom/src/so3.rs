//! Small SO(3) toolkit: skew operator, exponential map and its inverse differential.
use nalgebra::{Matrix3, Vector3};

/// Skew operator `[a]×`, so that `[a]× b = a × b`.
#[inline]
pub fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// Exponential map `exp([θ]×)` (Rodrigues), accurate for small angles too.
pub fn exp(theta: &Vector3<f64>) -> Matrix3<f64> {
    let t2 = theta.norm_squared();
    let t = libm::sqrt(t2);
    let (a, b) = if t < 1e-4 {
        // Taylor series of sin t / t and (1 − cos t) / t², error < 1e-18.
        (1.0 - t2 / 6.0 + t2 * t2 / 120.0, 0.5 - t2 / 24.0 + t2 * t2 / 720.0)
    } else {
        (libm::sin(t) / t, (1.0 - libm::cos(t)) / t2)
    };
    let k = skew(theta);
    Matrix3::identity() + k * a + k * k * b
}

/// Logarithm of a rotation matrix, `θ` with `exp([θ]×) = R`, for rotation angles below π.
pub fn log(r: &Matrix3<f64>) -> Vector3<f64> {
    let c = ((r.trace() - 1.0) * 0.5).clamp(-1.0, 1.0);
    let t = libm::acos(c);
    let w = Vector3::new(r[(2, 1)] - r[(1, 2)], r[(0, 2)] - r[(2, 0)], r[(1, 0)] - r[(0, 1)]);
    let s = if t < 1e-6 { 0.5 + t * t / 12.0 } else { t / (2.0 * libm::sin(t)) };
    w * s
}

/// Inverse differential of `exp` for a body-frame (right-trivialised) rate, truncated after the
/// θ² term: if `R(t) = R_0 exp([θ(t)]×)` and `Ṙ = R [ω]×`, then
/// `θ̇ = dexp⁻¹_θ(ω) ≈ ω + ½ θ × ω + 1/12 θ × (θ × ω)`. This is the truncation that
/// Runge–Kutta–Munthe-Kaas of order 4 needs (Iserles et al., Acta Numerica 2000, §6).
#[inline]
pub fn dexp_inv(theta: &Vector3<f64>, w: &Vector3<f64>) -> Vector3<f64> {
    let tw = theta.cross(w);
    w + tw * 0.5 + theta.cross(&tw) / 12.0
}

/// Nearest rotation in the Frobenius sense, by a few Newton iterations `R ← (R + R⁻ᵀ)/2` —
/// used only to repair a matrix that drifted off SO(3) (e.g. after a plain Euler step).
pub fn orthonormalize(r: &Matrix3<f64>) -> Matrix3<f64> {
    let mut q = *r;
    for _ in 0..8 {
        let Some(inv) = q.try_inverse() else { return Matrix3::identity() };
        q = (q + inv.transpose()) * 0.5;
    }
    q
}

/// Rotation about x by `a` (rad).
#[inline]
pub fn rot_x(a: f64) -> Matrix3<f64> {
    let (s, c) = (libm::sin(a), libm::cos(a));
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// Rotation about y by `a` (rad).
#[inline]
pub fn rot_y(a: f64) -> Matrix3<f64> {
    let (s, c) = (libm::sin(a), libm::cos(a));
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

/// Rotation about z by `a` (rad).
#[inline]
pub fn rot_z(a: f64) -> Matrix3<f64> {
    let (s, c) = (libm::sin(a), libm::cos(a));
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_log_round_trip() {
        for th in [Vector3::new(0.3, -0.2, 0.9), Vector3::new(1e-7, 2e-7, -1e-7), Vector3::zeros()] {
            let r = exp(&th);
            assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-14);
            assert!((log(&r) - th).norm() < 1e-12);
        }
        assert!((exp(&Vector3::new(0.0, 0.4, 0.0)) - rot_y(0.4)).norm() < 1e-15);
        assert!((exp(&Vector3::new(0.4, 0.0, 0.0)) - rot_x(0.4)).norm() < 1e-15);
    }

    #[test]
    fn orthonormalize_repairs() {
        let r = exp(&Vector3::new(0.3, -0.2, 0.9)) + Matrix3::repeat(1e-4);
        let q = orthonormalize(&r);
        assert!((q.transpose() * q - Matrix3::identity()).norm() < 1e-14);
    }
}

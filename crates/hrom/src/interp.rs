//! Between the knots of a collocation plan (paper Eq. 13): the state on the cubic Hermite
//! interpolant of the knot states and their slopes `f_k = f_ROM(x_k, u_k)`, the input linear.
//! Shared by the planner (`colloc::Plan::sample`) and the onboard controller, which samples the
//! active plan every millisecond — one formula, so both see the same reference to the bit.
use crate::layout;
use crate::so3::orthonormalize;
use crate::{Input, State};

/// Interval index `k` and local fraction `s ∈ [0, 1]` of time `t` on the knot times `times`
/// (sorted, ≥ 2 entries; fewer give `(0, 0)`), clamped to the horizon: before the first knot
/// `(0, 0)`, after the last `(n − 2, 1)`.
pub fn locate(times: &[f64], t: f64) -> (usize, f64) {
    let n = times.len();
    if n < 2 || t <= times[0] {
        return (0, 0.0);
    }
    if t >= times[n - 1] {
        return (n - 2, 1.0);
    }
    let mut k = match times.binary_search_by(|a| a.total_cmp(&t)) {
        Ok(i) => i,
        Err(i) => i - 1,
    };
    if k >= n - 1 {
        k = n - 2;
    }
    let h = times[k + 1] - times[k];
    (k, ((t - times[k]) / h).clamp(0.0, 1.0))
}

/// One knot of a plan: state, its slope `f_ROM(x, u)` and input.
#[derive(Debug, Clone, Copy)]
pub struct Knot<'a> {
    /// Knot state `x_k`.
    pub x: &'a State,
    /// Hermite slope `f_k = f_ROM(x_k, u_k)`.
    pub xdot: &'a State,
    /// Knot input `u_k`.
    pub u: &'a Input,
}

/// State and input at fraction `s` of an interval of length `h` (s) between knots `a` and `b`:
/// cubic Hermite state with `R` re-orthonormalised ([`orthonormalize`]), linear input.
pub fn sample(a: Knot<'_>, b: Knot<'_>, h: f64, s: f64, x: &mut State, u: &mut Input) {
    let (s2, s3) = (s * s, s * s * s);
    let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
    let h10 = s3 - 2.0 * s2 + s;
    let h01 = -2.0 * s3 + 3.0 * s2;
    let h11 = s3 - s2;
    *x = a.x * h00 + a.xdot * (h10 * h) + b.x * h01 + b.xdot * (h11 * h);
    let r = orthonormalize(&layout::rotation(x));
    layout::set_rotation(x, &r);
    *u = a.u * (1.0 - s) + b.u * s;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn locate_clamps_and_finds_the_interval() {
        let t = [0.0, 0.1, 0.3];
        assert_eq!(locate(&t, -1.0), (0, 0.0));
        assert_eq!(locate(&t, 0.05).0, 0);
        assert!((locate(&t, 0.2).1 - 0.5).abs() < 1e-12);
        assert_eq!(locate(&t, 0.1), (1, 0.0));
        assert_eq!(locate(&t, 9.0), (1, 1.0));
        assert_eq!(locate(&t[..1], 0.5), (0, 0.0));
    }

    /// The interpolant meets the knots and their slopes; the input is linear.
    #[test]
    fn hermite_meets_knots_and_slopes() {
        let mut x0 = State::zeros();
        let mut x1 = State::zeros();
        layout::set_rotation(&mut x0, &nalgebra::Matrix3::identity());
        layout::set_rotation(&mut x1, &nalgebra::Matrix3::identity());
        x1[layout::P_B] = 1.0;
        let (mut f0, mut f1) = (State::zeros(), State::zeros());
        f0[layout::P_B] = 2.0;
        f1[layout::P_B] = -1.0;
        let (u0, u1) = (Input::from_element(1.0), Input::from_element(3.0));
        let (a, b) = (Knot { x: &x0, xdot: &f0, u: &u0 }, Knot { x: &x1, xdot: &f1, u: &u1 });
        let (mut x, mut u) = (State::zeros(), Input::zeros());
        sample(a, b, 0.5, 1.0, &mut x, &mut u);
        assert_eq!((x[layout::P_B], u[0]), (1.0, 3.0));
        sample(a, b, 0.5, 0.5, &mut x, &mut u);
        assert_eq!(u[0], 2.0);
        // slope at s = 0 by a one-sided difference: dp/dt = f0 = 2
        let eps = 1e-7;
        sample(a, b, 0.5, eps, &mut x, &mut u);
        assert!((x[layout::P_B] / (eps * 0.5) - 2.0).abs() < 1e-5);
    }
}

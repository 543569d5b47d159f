//! A counting global allocator proves that the model's hot paths never touch the heap.
use hrom::ground::{apply_ground, ground_forces, ground_jacobian};
use hrom::integrate::{euler_step, rk4_step, semi_implicit_step, Contact};
use hrom::kinematics::{
    foot_position, foot_position_jacobian, foot_velocity, foot_velocity_jacobian, leg_ik,
};
use hrom::{layout, Dfdu, Dfdx, Input, Jac3x, Model, Params, State, NX};
use nalgebra::{SMatrix, Vector3};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;
thread_local! {
    static COUNT: Cell<usize> = const { Cell::new(0) };
}
// SAFETY-free: the allocator only forwards to System and bumps a thread-local counter.
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        COUNT.with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
}
#[global_allocator]
static A: Counting = Counting;

fn allocations<R>(f: impl FnOnce() -> R) -> (usize, R) {
    let before = COUNT.with(|c| c.get());
    let r = f();
    (COUNT.with(|c| c.get()) - before, r)
}

#[test]
fn hot_paths_do_not_allocate() {
    let p = Params::husky();
    let m = Model::new(p, 0.7).unwrap();
    let mut x = layout::standing_state(&Vector3::new(0.1, 0.05, 0.3), 0.255);
    layout::set_omega(&mut x, &Vector3::new(0.1, 0.2, 0.3));
    let mut u = Input::from_fn(|i, _| (i as f64 * 0.37).sin());
    let mut xd = State::zeros();
    let mut a = Box::new(Dfdx::zeros());
    let mut b = Box::new(Dfdu::zeros());
    let mut jp = Jac3x::zeros();
    let mut g = Box::new(SMatrix::<f64, 12, NX>::zeros());
    let mut next = State::zeros();
    let (n, _) = allocations(|| {
        m.f(&x, &u, &mut xd);
        m.jacobians(&x, &u, &mut a, &mut b);
        for leg in 0..4 {
            let pf = foot_position(&p, &x, leg);
            let _ = foot_velocity(&p, &x, leg);
            foot_position_jacobian(&p, &x, leg, &mut jp);
            foot_velocity_jacobian(&p, &x, leg, &mut jp);
            let rel = layout::rotation(&x).transpose() * (pf - layout::position(&x));
            leg_ik(&p, leg, &rel).unwrap();
        }
        let _ = ground_forces(&p, &x);
        apply_ground(&p, &x, &mut u);
        ground_jacobian(&p, &x, &mut g);
        euler_step(&m, &x, &u, 1e-3, &mut next);
        rk4_step(&m, &x, &u, 1e-3, Contact::FromInput, &mut next);
        rk4_step(&m, &x, &u, 1e-6, Contact::GroundModel, &mut next);
        semi_implicit_step(&m, &x, &u, 1e-4, &mut next);
        let _ = m.static_grf(&x, &Vector3::zeros(), [true; 4]);
        let _ = Model::new(p, 0.2).unwrap();
    });
    x = next;
    assert!(x.iter().all(|v| v.is_finite()));
    assert_eq!(n, 0, "{n} heap allocations in the model's hot paths");
    // The counter itself works.
    let (n, v) = allocations(|| vec![1u8; 16]);
    assert!(n >= 1 && v.len() == 16);
}

//! A firmware step allocates nothing: a counting global allocator over 2000 steps with a plan
//! (sampling, estimator, four legs). Only the stepping thread's allocations count: the test
//! harness's own threads may allocate meanwhile (seen once in CI under load: 4 allocations in a
//! run whose stepping code has no allocator to call — `onboard` and `hrom` are `no_std` without
//! `alloc`).
mod common;
use common::{at_rest, standing_attitude};
use nalgebra::Vector3;
use onboard::{ActivePlan, ContactSchedule, Knots, Onboard, OnboardSettings};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    // const-initialised, no destructor: reading it inside the allocator allocates nothing
    static COUNTING: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

// The allocator only forwards to System and bumps a counter.
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        if COUNTING.with(|c| c.get()) {
            ALLOCS.fetch_add(1, Ordering::SeqCst);
        }
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
}

#[allow(unsafe_code)]
#[global_allocator]
static A: Counting = Counting;

#[test]
fn a_step_allocates_nothing() {
    let p = hrom::Params::husky();
    let r_wb = standing_attitude(30f64.to_radians(), 0.0);
    let q = Vector3::new(0.0, 0.0, 0.3);
    let mut robot = Onboard::new(OnboardSettings::default(), &p).unwrap();
    let none = ActivePlan::default();
    for k in 0..600 {
        robot.step(&at_rest(&p, &r_wb, &q, k as f64 * 1e-3), &none);
    }
    // a standing plan of the trot's schedule over the settled estimate
    let n = 9;
    let t: Vec<f64> = (0..n).map(|k| 0.6 + k as f64 * 0.0625).collect();
    let x = vec![robot.estimate().x; n];
    let mut u = hrom::Input::zeros();
    for leg in 0..4 {
        u[12 + 3 * leg + 2] = p.mass * p.gravity / 4.0;
    }
    let us = vec![u; n];
    let xdot = vec![hrom::State::zeros(); n];
    let stance = vec![[true; 4]; n - 1];
    let trot = ContactSchedule { period: 0.5, duty: [0.5; 4], phase_offset: [0.0, 0.5, 0.5, 0.0] };
    let mut plan = ActivePlan::default();
    plan.load(&Knots { t: &t, x: &x, xdot: &xdot, u: &us, stance: &stance }, trot, 0.5).unwrap();
    let frames: Vec<_> = (600..2600).map(|k| at_rest(&p, &r_wb, &q, k as f64 * 1e-3)).collect();
    let before = ALLOCS.load(Ordering::SeqCst);
    let mut ok = 0;
    COUNTING.with(|c| c.set(true));
    for f in &frames {
        ok += usize::from(robot.step(f, &plan).status.is_ok());
        plan.load(&Knots { t: &t, x: &x, xdot: &xdot, u: &us, stance: &stance }, trot, 0.5).unwrap();
    }
    COUNTING.with(|c| c.set(false));
    let n_alloc = ALLOCS.load(Ordering::SeqCst) - before;
    assert_eq!(ok, frames.len(), "some steps were rejected");
    assert_eq!(n_alloc, 0, "{n_alloc} allocations in {} steps", frames.len());
}

//! Heap allocations per MPC tick after construction and warm-up, counted by a global allocator.
#![allow(unsafe_code)]

use colloc::{Formulation, Mpc, MpcSettings, PlanSample};
use hrom::layout::standing_state;
use hrom::{Model, Params};
use nalgebra::Vector3;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

struct Counting;
static COUNT: AtomicUsize = AtomicUsize::new(0);
static BYTES: AtomicUsize = AtomicUsize::new(0);
static ON: AtomicBool = AtomicBool::new(false);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        if ON.load(Ordering::Relaxed) {
            COUNT.fetch_add(1, Ordering::Relaxed);
            BYTES.fetch_add(l.size(), Ordering::Relaxed);
        }
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        if ON.load(Ordering::Relaxed) {
            COUNT.fetch_add(1, Ordering::Relaxed);
            BYTES.fetch_add(n, Ordering::Relaxed);
        }
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Both transcriptions; one test so that the counter sees one MPC at a time.
#[test]
fn mpc_tick_allocations() {
    for formulation in [Formulation::torso(), Formulation::Full] {
        println!("{formulation:?}:");
        count_tick_allocations(formulation);
    }
}

fn count_tick_allocations(formulation: Formulation) {
    let p = Params::husky();
    let model = Model::new(p, 45f64.to_radians()).unwrap();
    let mut settings = MpcSettings::default();
    settings.problem.formulation = formulation;
    let dt = settings.problem.h();
    let period = settings.problem.gait.period;
    let mut mpc = Mpc::new(model, settings).unwrap();
    let mut x = standing_state(&Vector3::new(0.0, 0.0, p.nominal_leg_length), p.nominal_height());
    let mut s = PlanSample::default();
    // warm-up: `Mpc::new` built one Clarabel workspace per contact pattern of a gait period; the
    // first tick cold-starts with a tighter tolerance, which the first warm tick on that
    // pattern resets (one settings clone). One gait period of ticks visits every pattern.
    let warm_up = (period / dt).round() as usize + 2;
    for i in 0..warm_up {
        mpc.tick(i as f64 * dt, &x).unwrap();
        mpc.sample((i + 1) as f64 * dt, &mut s);
        x = s.x;
    }
    let ticks = 10;
    let mut solves = 0;
    ON.store(true, Ordering::SeqCst);
    for i in warm_up..warm_up + ticks {
        solves += mpc.tick(i as f64 * dt, &x).unwrap().report.qp_solves;
        mpc.sample((i + 1) as f64 * dt, &mut s);
        x = s.x;
    }
    ON.store(false, Ordering::SeqCst);
    let n = COUNT.swap(0, Ordering::SeqCst);
    let b = BYTES.swap(0, Ordering::SeqCst);
    println!(
        "heap allocations per MPC tick after warm-up: {:.1} ({:.0} bytes), {} Clarabel solves per tick",
        n as f64 / ticks as f64,
        b as f64 / ticks as f64,
        solves as f64 / ticks as f64
    );
    // colloc allocates nothing per tick. Clarabel 0.11 allocates once per `solve()`: its timer
    // map (`clarabel::timers::SubTimersMap`, a HashMap rebuilt on every solve, ~400 B) — not
    // avoidable through its public API. The bound below is exactly that one allocation per solve.
    assert!(n <= solves, "{n} allocations in {ticks} ticks with {solves} QP solves");
}

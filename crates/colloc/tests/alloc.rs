//! Heap allocations per MPC tick after construction and warm-up, counted by a global allocator
//! that also records each allocation's layout, on the closed loop's path: ticks at 50 Hz (off the
//! 62.5 ms knot grid) from the state the previous plan predicts, the slope estimate changing under
//! them (`Mpc::set_slope`).
//!
//! colloc allocates nothing per tick. Clarabel 0.11 allocates once per `solve()`: its timer map
//! (`clarabel::timers::SubTimersMap`, a `HashMap` rebuilt on every solve) — not avoidable through
//! its public API. That allocation is measured here on a solver of our own (its layout, its count
//! per solve) and subtracted exactly: the ticks must allocate exactly that, once per QP solve, and
//! nothing else — a single extra allocation in a tick fails the test.
#![allow(unsafe_code)]

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SupportedConeT};
use colloc::{Formulation, Mpc, MpcSettings, PlanSample};
use hrom::layout::standing_state;
use hrom::{Model, Params};
use nalgebra::Vector3;
use std::alloc::{GlobalAlloc, Layout, System};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

struct Counting;
static COUNT: AtomicUsize = AtomicUsize::new(0);
static ON: AtomicBool = AtomicBool::new(false);
/// (size, align) of the first `LOG` allocations while counting.
const LOG: usize = 4096;
static SIZES: [AtomicUsize; LOG] = [const { AtomicUsize::new(0) }; LOG];
static ALIGNS: [AtomicUsize; LOG] = [const { AtomicUsize::new(0) }; LOG];

fn record(l: Layout) {
    if ON.load(Ordering::Relaxed) {
        let i = COUNT.fetch_add(1, Ordering::Relaxed);
        if i < LOG {
            SIZES[i].store(l.size(), Ordering::Relaxed);
            ALIGNS[i].store(l.align(), Ordering::Relaxed);
        }
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        record(l);
        unsafe { System.alloc(l) }
    }
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        record(l);
        unsafe { System.alloc_zeroed(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        record(Layout::from_size_align(n, l.align()).unwrap());
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations (size, align) → count, made while `f` runs.
fn allocations_of(f: impl FnOnce()) -> BTreeMap<(usize, usize), usize> {
    COUNT.store(0, Ordering::SeqCst);
    ON.store(true, Ordering::SeqCst);
    f();
    ON.store(false, Ordering::SeqCst);
    let n = COUNT.swap(0, Ordering::SeqCst);
    assert!(n <= LOG, "{n} allocations, more than the log holds");
    let mut by_layout = BTreeMap::new();
    for i in 0..n {
        *by_layout.entry((SIZES[i].load(Ordering::SeqCst), ALIGNS[i].load(Ordering::SeqCst))).or_default() +=
            1;
    }
    by_layout
}

/// Clarabel's own allocations per `solve()`, on a small QP of ours (min ½‖x‖² + x₁ s.t. x₁ + x₂
/// = 1, x ≥ 0) with colloc's non-default settings (no presolve, no equilibration): after a first
/// solve, value updates and re-solves as colloc does them, per solve.
fn clarabel_per_solve() -> BTreeMap<(usize, usize), usize> {
    let p = CscMatrix::new(2, 2, vec![0, 1, 2], vec![0, 1], vec![1.0, 1.0]);
    let a = CscMatrix::new(3, 2, vec![0, 2, 4], vec![0, 1, 0, 2], vec![1.0, -1.0, 1.0, -1.0]);
    let cones = [SupportedConeT::ZeroConeT(1), SupportedConeT::NonnegativeConeT(2)];
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .input_sparse_dropzeros(false)
        .equilibrate_enable(false)
        .build()
        .unwrap();
    let mut solver = DefaultSolver::new(&p, &[1.0, 0.0], &a, &[1.0, 0.0, 0.0], &cones, settings).unwrap();
    solver.solve();
    let solves = 5;
    let mut q = vec![1.0, 0.0];
    let mut per = allocations_of(|| {
        for k in 0..solves {
            q[1] = 0.1 * k as f64;
            solver.update_q(&q).unwrap();
            solver.solve();
        }
    });
    for (layout, n) in per.iter_mut() {
        assert_eq!(*n % solves, 0, "Clarabel allocated {layout:?} {n} times in {solves} solves");
        *n /= solves;
    }
    per
}

/// Both transcriptions; one test so that the counter sees one solver at a time.
#[test]
fn mpc_tick_allocations() {
    let clarabel = clarabel_per_solve();
    println!("Clarabel per solve (size, align) → count: {clarabel:?}");
    assert!(!clarabel.is_empty(), "Clarabel no longer allocates per solve: tighten the test to zero");
    for formulation in [Formulation::torso(), Formulation::Full] {
        count_tick_allocations(formulation, &clarabel);
    }
}

fn count_tick_allocations(formulation: Formulation, clarabel: &BTreeMap<(usize, usize), usize>) {
    let p = Params::husky();
    let model = Model::new(p, 45f64.to_radians()).unwrap();
    let mut settings = MpcSettings::default();
    settings.problem.formulation = formulation;
    let period = settings.problem.gait.period;
    let mut mpc = Mpc::new(model, settings).unwrap();
    let mut x = standing_state(&Vector3::new(0.0, 0.0, p.nominal_leg_length), p.nominal_height());
    let mut s = PlanSample::default();
    // the closed loop: 50 Hz from 0.5 s (its start-up hold), the slope estimate moving by ±0.2°
    let dt = 0.02;
    let mut tick = |mpc: &mut Mpc, i: usize, x: &mut hrom::State| {
        let t = 0.5 + i as f64 * dt;
        mpc.set_slope(f64::to_radians(45.0 + 0.2 * (0.7 * i as f64).sin())).unwrap();
        let solves = mpc.tick(t, x).unwrap().report.qp_solves;
        mpc.sample(t + dt, &mut s);
        *x = s.x;
        solves
    };
    // warm-up: `Mpc::new` built one Clarabel workspace per contact pattern of a gait period; the
    // first tick cold-starts with a tighter tolerance, which the first warm tick on each pattern
    // resets (one settings clone). Two gait periods of ticks visit every pattern.
    let periods = (period / dt).round() as usize;
    for i in 0..2 * periods {
        tick(&mut mpc, i, &mut x);
    }
    let built = mpc.structures_built();
    // one more gait period, every pattern again
    let mut solves = 0;
    let got = allocations_of(|| {
        for i in 2 * periods..3 * periods + 1 {
            solves += tick(&mut mpc, i, &mut x);
        }
    });
    assert_eq!(mpc.structures_built(), built, "{formulation:?}: a tick built a QP structure");
    let ticks = periods + 1;
    let n: usize = got.values().sum();
    println!(
        "{}: {n} heap allocations in {ticks} ticks at 50 Hz with {solves} Clarabel solves: {got:?}",
        formulation.as_str()
    );
    let want: BTreeMap<(usize, usize), usize> = clarabel.iter().map(|(&l, &k)| (l, k * solves)).collect();
    assert!(solves >= ticks, "{solves} QP solves in {ticks} ticks");
    assert_eq!(
        got, want,
        "{formulation:?}: allocations (size, align) → count in {ticks} ticks with {solves} QP solves, against Clarabel's own per solve"
    );
}

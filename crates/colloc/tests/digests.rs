//! Pins colloc's numbers bit for bit: digests of open-loop plans (0 / 45 / 90°, both
//! transcriptions) and of MPC tick sequences (both transcriptions, on the knot grid and at the
//! closed loop's 50 Hz, with a reset and slope changes), recorded at commit `1603d67`, before the
//! crate was restructured around `trait Transcription`. The restructure kept every one of them
//! bit for bit (same floating-point operations in the same order; no tolerance needed).
//!
//! A digest is FNV-1a over the `to_bits()` of every number of a plan — knot times, states,
//! inputs, Hermite slopes, contact flags, foot targets — and of its report except the wall time.
//! `DIGEST_PRINT=1 cargo test --release -p colloc --test digests -- --nocapture` prints them.
//!
//! Re-record (and say why in the commit) only when a change is meant to change the numbers.

use colloc::{Formulation, Mpc, MpcSettings, Plan, PlanSample, Planner, ProblemSettings, ScpSettings};
use hrom::layout::standing_state;
use hrom::{Model, Params};
use nalgebra::Vector3;

/// FNV-1a; with `DIGEST_DUMP=dir` it also keeps every word, written to `dir/<case>.txt` (for
/// finding where two builds part).
struct Fnv(u64, Vec<u64>);

impl Fnv {
    fn new() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325, vec![])
    }
    fn u64(&mut self, v: u64) {
        if std::env::var_os("DIGEST_DUMP").is_some() {
            self.1.push(v);
        }
        for b in v.to_le_bytes() {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    fn f(&mut self, v: f64) {
        self.u64(v.to_bits());
    }
    fn fs<'a>(&mut self, v: impl IntoIterator<Item = &'a f64>) {
        for &a in v {
            self.f(a);
        }
    }
    fn b(&mut self, v: bool) {
        self.u64(v as u64);
    }
}

fn add_plan(h: &mut Fnv, p: &Plan) {
    h.u64(p.knots() as u64);
    h.fs(&p.t);
    for k in 0..p.knots() {
        h.fs(p.x[k].iter());
        h.fs(p.u[k].iter());
        h.fs(p.xdot[k].iter());
        for leg in 0..4 {
            h.b(p.force_ok[k][leg]);
            h.fs(p.foot_target[k][leg].iter());
        }
    }
    for s in &p.stance {
        s.iter().for_each(|&b| h.b(b));
    }
    let r = &p.report;
    h.u64(r.status as u64);
    h.u64(r.scp_iterations as u64);
    h.u64(r.qp_solves as u64);
    h.u64(r.qp_iterations as u64);
    for v in [
        r.max_defect,
        r.max_defect_full,
        r.max_foot_error,
        r.max_virtual_control,
        r.max_cone_use,
        r.mean_thrust_n,
        r.peak_thrust_n,
        r.cost,
        r.trust_radius,
    ] {
        h.f(v);
    }
}

fn x0() -> hrom::State {
    let p = Params::husky();
    standing_state(&Vector3::new(0.0, 0.0, p.nominal_leg_length), p.nominal_height())
}

fn check(name: &str, h: &Fnv, want: u64) -> bool {
    let got = h.0;
    if let Some(dir) = std::env::var_os("DIGEST_DUMP") {
        let text: String = h.1.iter().map(|w| format!("{w:016x}\n")).collect();
        std::fs::write(std::path::Path::new(&dir).join(format!("{name}.txt")), text).unwrap();
    }
    if std::env::var_os("DIGEST_PRINT").is_some() {
        println!("{name}: {got:#018x}");
    }
    if got != want {
        println!("{name}: digest {got:#018x}, recorded {want:#018x}");
    }
    got == want
}

fn torso() -> Formulation {
    MpcSettings::default().problem.formulation
}

/// Open-loop plans of the `Planner` (default problem: 17 knots, one trot period).
#[test]
fn open_loop_plans_are_unchanged() {
    let cases = [
        ("full 0°", Formulation::Full, 0.0, 0xb965_32eb_a850_04bf),
        ("full 45°", Formulation::Full, 45.0, 0x59c6_f285_259c_788d),
        ("full 90°", Formulation::Full, 90.0, 0xd1af_7fae_9e56_bab1),
        ("torso 0°", torso(), 0.0, 0x62e7_2e59_ad87_2296),
        ("torso 45°", torso(), 45.0, 0xd048_15d9_3d61_335f),
        ("torso 90°", torso(), 90.0, 0x37fa_cfef_2c44_a532),
    ];
    let mut ok = true;
    for (name, formulation, deg, want) in cases {
        let m = Model::new(Params::husky(), f64::to_radians(deg)).unwrap();
        let ps = ProblemSettings { formulation, ..ProblemSettings::default() };
        let plan = Planner::new(m, ps, ScpSettings::default()).unwrap().plan(0.0, &x0()).unwrap();
        let mut h = Fnv::new();
        add_plan(&mut h, &plan);
        ok &= check(name, &h, want);
    }
    assert!(ok, "open-loop plans changed");
}

/// MPC tick sequences: 40 ticks each fed the state its previous plan predicts one tick later
/// (cold start, warm starts, the horizon's tail beyond the previous plan), a reset and a second
/// cold start off the grid, then slope changes (`Mpc::set_slope`) under warm starts.
#[test]
fn mpc_tick_sequences_are_unchanged() {
    let h = MpcSettings::default().problem.h();
    let cases = [
        ("mpc torso h", torso(), h, 0x900d_a1a3_ddad_8b18),
        ("mpc torso 50 Hz", torso(), 0.02, 0x21f3_d3e7_8c0f_3c9b),
        ("mpc full h", Formulation::Full, h, 0x9a9e_deb9_590b_26b4),
        ("mpc full 50 Hz", Formulation::Full, 0.02, 0x5ff7_4cd5_8ae7_eac8),
    ];
    let mut ok = true;
    for (name, formulation, dt, want) in cases {
        let mut settings = MpcSettings::default();
        settings.problem.formulation = formulation;
        let model = Model::new(Params::husky(), 45f64.to_radians()).unwrap();
        let mut mpc = Mpc::new(model, settings).unwrap();
        let mut x = x0();
        let mut s = PlanSample::default();
        let mut hs = Fnv::new();
        let mut t = 0.0;
        for i in 0..40 {
            if i == 20 {
                mpc.reset();
                t += 0.0137;
            }
            if i >= 30 {
                mpc.set_slope(f64::to_radians(45.0 + (i - 29) as f64 * 0.7)).unwrap();
            }
            let plan = mpc.tick(t, &x).unwrap();
            add_plan(&mut hs, plan);
            mpc.sample(t + dt, &mut s);
            x = s.x;
            t += dt;
        }
        hs.u64(mpc.structures_built());
        ok &= check(name, &hs, want);
    }
    assert!(ok, "MPC plans changed");
}

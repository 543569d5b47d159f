//! Torque mapping: in static stance, a commanded GRF at a foot is reproduced by the contact force
//! measured from the solver within 5 %.
#![allow(clippy::needless_range_loop)] // legs are indexed in parallel arrays
use nalgebra::Vector3;
use onboard::static_grf;
use onboard::{LegController, LegControllerConfig, PlanReference};
use sim::{Plant, PlantConfig, PlantInput};

#[test]
fn commanded_grf_is_measured_at_the_feet() {
    let mut plant = Plant::new(PlantConfig::default()).unwrap();
    let ctrl = LegController::new(LegControllerConfig::default(), plant.params(), plant.config().foot_radius)
        .unwrap();
    let q_ref = Vector3::new(0.0, 0.0, 0.30);
    let mass = plant.total_mass();
    let mut u = PlantInput::default();
    let feet0 = plant.measurement().feet.map(|f| f.position);
    // Internal force modes that leave the torso in equilibrium: a tangential push apart along the
    // FR–HL diagonal (2 N) and a vertical diagonal twist (FR, HL +3 N; FL, HR −3 N).
    let diag = (feet0[0] - feet0[3]).xy().normalize();
    let t = Vector3::new(diag.x, diag.y, 0.0) * 2.0;
    let extra = [t + Vector3::z() * 3.0, -Vector3::z() * 3.0, -Vector3::z() * 3.0, -t + Vector3::z() * 3.0];
    let (settle, hold, avg) = (500, 1500, 300);
    let mut f_cmd = [Vector3::zeros(); 4];
    let mut f_meas = [Vector3::zeros(); 4];
    for k in 0..settle + hold {
        let m = *plant.measurement();
        let feet = m.feet.map(|f| f.contact_point);
        let mut grf = static_grf(mass, &plant.com(), &feet, [true; 4], &plant.gravity_s(), &Vector3::zeros());
        if k >= settle {
            for leg in 0..4 {
                grf[leg] += extra[leg];
            }
        }
        sim::control_on_truth(&ctrl, &m, &plant.gravity_s(), &PlanReference::stand(&q_ref, &grf), &mut u)
            .unwrap();
        plant.step(&u).unwrap();
        if k >= settle + hold - avg {
            for leg in 0..4 {
                f_cmd[leg] += grf[leg] / avg as f64;
                f_meas[leg] += plant.measurement().feet[leg].force / avg as f64;
            }
        }
    }
    let mut worst: f64 = 0.0;
    for leg in 0..4 {
        let err = (f_meas[leg] - f_cmd[leg]).norm() / f_cmd[leg].norm();
        let t_err = (f_meas[leg].xy() - f_cmd[leg].xy()).norm();
        println!(
            "leg {leg}: commanded {:?} N, measured {:?} N, relative error {:.3} %, tangential error {:.3} N",
            f_cmd[leg].as_slice(),
            f_meas[leg].as_slice(),
            100.0 * err,
            t_err
        );
        worst = worst.max(err);
    }
    assert!(worst < 0.05, "worst relative GRF error {worst}");
}

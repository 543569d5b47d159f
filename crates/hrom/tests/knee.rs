//! The planner's joint-torque map ([`KneeLeg::torque_map`], written through HROM's leg Jacobian
//! and the thigh/shin lengths) against the knee leg's own foot Jacobian: the transpose of
//! `J_p` at the joints that realise the same HROM leg.

use hrom::kinematics::KneeLeg;
use hrom::Params;
use nalgebra::Vector3;
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig { cases: 500, ..ProptestConfig::default() })]
    #[test]
    fn planner_torque_map_is_the_plants(
        phi in -1.0f64..1.0, gamma in -0.5f64..0.5, r in 0.14f64..0.37,
        fx in -40.0f64..40.0, fy in -40.0f64..40.0, fz in -40.0f64..40.0,
    ) {
        let leg = KneeLeg::from_params(&Params::husky());
        let q = Vector3::new(phi, gamma, r);
        let (theta, _) = leg.hrom_to_joints(&q, &Vector3::zeros()).unwrap();
        let f = Vector3::new(fx, fy, fz);
        let plant = leg.jacobian(&theta).transpose() * f;
        let planner = leg.torque_map(&q) * f;
        prop_assert!((plant - planner).norm() <= 1e-9 * (1.0 + plant.norm()), "{plant:?} vs {planner:?}");
    }
}

//! The planner's joint-torque map (`colloc::torso::knee_torque_map`, built from HROM's leg
//! Jacobian and the thigh/shin lengths alone) against the plant's own leg geometry: the
//! transpose of `sim`'s foot Jacobian at the joints `sim` maps the same HROM leg to.

use colloc::torso::knee_torque_map;
use hrom::Params;
use nalgebra::Vector3;
use proptest::prelude::*;
use sim::projection::LegGeometry;

proptest! {
    #![proptest_config(ProptestConfig { cases: 500, ..ProptestConfig::default() })]
    #[test]
    fn planner_torque_map_is_the_plants(
        phi in -1.0f64..1.0, gamma in -0.5f64..0.5, r in 0.14f64..0.37,
        fx in -40.0f64..40.0, fy in -40.0f64..40.0, fz in -40.0f64..40.0,
    ) {
        let p = Params::husky();
        let geom = LegGeometry::from_params(&p);
        let q = Vector3::new(phi, gamma, r);
        let (theta, _) = geom.hrom_to_joints(&q, &Vector3::zeros()).unwrap();
        let f = Vector3::new(fx, fy, fz);
        let plant = geom.jacobian(&theta).transpose() * f;
        let planner = knee_torque_map(&p, &q) * f;
        prop_assert!((plant - planner).norm() <= 1e-9 * (1.0 + plant.norm()), "{plant:?} vs {planner:?}");
    }
}

//! A broken or incomplete URDF gives an error that names the problem.

use exo_core::model::EXO_URDF;
use exo_core::{ExoError, Model};

#[test]
fn missing_file() {
    let e = Model::from_file("/no/such/exo.urdf").unwrap_err();
    assert!(matches!(e, ExoError::UrdfNotFound { .. }), "{e}");
    assert!(e.to_string().contains("/no/such/exo.urdf"));
}

#[test]
fn malformed_xml() {
    let e = Model::from_xml("<robot name='x'><link name=", "bad.urdf").unwrap_err();
    assert!(matches!(e, ExoError::UrdfMalformed { .. }), "{e}");
}

#[test]
fn missing_joint_is_named() {
    let xml = EXO_URDF.replace("name=\"knee_r\"", "name=\"knee_right\"");
    let e = Model::from_xml(&xml, "renamed.urdf").unwrap_err();
    assert!(e.to_string().contains("knee_r"), "{e}");
}

#[test]
fn missing_sensor_is_named() {
    let xml = EXO_URDF.replacen("sensor_back_left", "washer", 1);
    let e = Model::from_xml(&xml, "nosensor.urdf").unwrap_err();
    assert!(e.to_string().contains("sensor_back_left"), "{e}");
}

#[test]
fn bundled_model_matches_the_paper() {
    let m = Model::bundled_exo().unwrap();
    assert!((m.total_mass() - 20.4).abs() < 1e-9);
    assert_eq!(m.dof(), 14);
    let battery = m.link_index("battery").unwrap();
    assert!((m.links[battery].mass - 2.2).abs() < 1e-12);
    assert!(m.effort_limits().iter().all(|e| *e == 100.0));
}

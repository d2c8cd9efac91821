//! Link, joint, foot and sensor names: the one place they are spelled.

/// Number of actuated joints.
pub const NUM_JOINTS: usize = 8;
/// Number of feet.
pub const NUM_FEET: usize = 2;
/// Force sensors per foot.
pub const SENSORS_PER_FOOT: usize = 4;

/// Actuated joints, in the order used by every array (actions, torques, joint state).
pub const JOINTS: [&str; NUM_JOINTS] =
    ["hip_l", "knee_l", "ankle_dp_l", "ankle_ie_l", "hip_r", "knee_r", "ankle_dp_r", "ankle_ie_r"];

/// The floating root link (waist structure).
pub const PELVIS: &str = "pelvis";
/// Thighs (perturbation and strap attachment), left then right.
pub const THIGHS: [&str; NUM_FEET] = ["thigh_l", "thigh_r"];
/// Shanks (perturbation and strap attachment), left then right.
pub const SHANKS: [&str; NUM_FEET] = ["shank_l", "shank_r"];
/// Feet, left then right.
pub const FEET: [&str; NUM_FEET] = ["foot_l", "foot_r"];
/// Sensor collisions of each foot, in array order: front-left, front-right, back-left, back-right.
pub const SENSORS: [&str; SENSORS_PER_FOOT] =
    ["sensor_front_left", "sensor_front_right", "sensor_back_left", "sensor_back_right"];

/// Reward terms, in the order of `reward_terms` arrays.
pub const REWARD_TERMS: [&str; 7] = ["p", "v", "e", "root", "com", "cop", "torque"];

/// Bodies that receive perturbation forces, in the order of `perturbation_forces` arrays.
pub const PERTURBED: [&str; 5] = ["pelvis", "thigh_l", "thigh_r", "shank_l", "shank_r"];

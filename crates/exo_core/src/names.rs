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

/// `MIRRORED_JOINT[j]`: the joint that `j` becomes in the left-right mirror image (the other leg's
/// same joint). The URDF mirrors the right leg's axes, so a mirrored angle keeps its sign.
pub const MIRRORED_JOINT: [usize; NUM_JOINTS] = [4, 5, 6, 7, 0, 1, 2, 3];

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

/// Number of [`REWARD_TERMS`].
pub const NUM_REWARD_TERMS: usize = 8;
/// Reward terms, in the order of `reward_terms` arrays.
pub const REWARD_TERMS: [&str; NUM_REWARD_TERMS] = ["p", "v", "e", "root", "com", "cop", "torque", "slip"];

/// Number of [`FORCE_BODIES`].
pub const NUM_FORCE_BODIES: usize = 5;
/// The exoskeleton links that the pushes and the human's straps act on, in the order of the
/// `perturbation_forces` and `strap_forces` arrays (the paper's hip, femur and tibia).
pub const FORCE_BODIES: [&str; NUM_FORCE_BODIES] = ["pelvis", "thigh_l", "thigh_r", "shank_l", "shank_r"];
/// Labels of the per-foot arrays (`cop`, `sensor_forces`, ...), in array order.
pub const FOOT_SIDES: [&str; NUM_FEET] = ["left", "right"];

/// The human's root link (head-arms-trunk).
pub const HUMAN_PELVIS: &str = "human_pelvis";
/// Human links carrying the femur straps, left then right.
pub const HUMAN_THIGHS: [&str; NUM_FEET] = ["human_thigh_l", "human_thigh_r"];
/// Human links carrying the tibia straps, left then right.
pub const HUMAN_SHANKS: [&str; NUM_FEET] = ["human_shank_l", "human_shank_r"];
/// Human feet, welded to the exoskeleton's feet, left then right.
pub const HUMAN_FEET: [&str; NUM_FEET] = ["human_foot_l", "human_foot_r"];
/// Human links whose poses the env reports (`human_link_pos`, `human_link_quat`), in array order.
pub const HUMAN_LINKS: [&str; 7] =
    ["human_pelvis", "human_thigh_l", "human_thigh_r", "human_shank_l", "human_shank_r", "human_foot_l", "human_foot_r"];
/// Human joints that start at an exoskeleton joint's angle (about the joint's axis; the others start at zero).
pub const HUMAN_FOLLOWS: [(&str, &str); NUM_JOINTS] = [
    ("human_hip_l", "hip_l"),
    ("human_knee_l", "knee_l"),
    ("human_ankle_dp_l", "ankle_dp_l"),
    ("human_ankle_ie_l", "ankle_ie_l"),
    ("human_hip_r", "hip_r"),
    ("human_knee_r", "knee_r"),
    ("human_ankle_dp_r", "ankle_dp_r"),
    ("human_ankle_ie_r", "ankle_ie_r"),
];

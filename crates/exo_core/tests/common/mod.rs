//! Helpers shared by the world tests.

use exo_core::config::{ContactModel, EnvConfig};
use exo_core::world::WorldParams;

/// The world's defaults on rigid contacts and on the presets' elastic pads.
pub fn both_contacts() -> [(&'static str, WorldParams); 2] {
    let mut pads = EnvConfig::resolve("case1", "").unwrap().contact;
    pads.model = ContactModel::Compliant;
    [("rigid", WorldParams::default()), ("pads", WorldParams { pads: Some(pads), ..WorldParams::default() })]
}

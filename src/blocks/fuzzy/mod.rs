//! Fuzzy inference blocks: a generic zero-order Sugeno system whose membership functions,
//! singletons and rules are read from the diagram (the paper's MR-damper controller is one
//! such file).

pub mod mf;
pub mod sugeno;

use super::BlockType;

/// The fuzzy block types.
pub const TYPES: &[BlockType] = &[sugeno::FUZZY_SUGENO];

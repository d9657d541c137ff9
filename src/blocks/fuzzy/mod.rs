//! Fuzzy inference blocks.

use super::BlockType;

/// The fuzzy block types.
pub const TYPES: &[BlockType] = &[];

//! Primitive blocks: nonlinear.

use super::BlockType;

/// The nonlinear block types.
pub const TYPES: &[BlockType] = &[];

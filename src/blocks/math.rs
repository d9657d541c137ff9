//! Primitive blocks: math.

use super::BlockType;

/// The math block types.
pub const TYPES: &[BlockType] = &[];

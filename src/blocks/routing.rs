//! Primitive blocks: routing.

use super::BlockType;

/// The routing block types.
pub const TYPES: &[BlockType] = &[];

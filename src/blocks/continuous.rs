//! Primitive blocks: continuous.

use super::BlockType;

/// The continuous block types.
pub const TYPES: &[BlockType] = &[];

//! Primitive blocks: discrete.

use super::BlockType;

/// The discrete block types.
pub const TYPES: &[BlockType] = &[];

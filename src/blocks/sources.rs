//! Primitive blocks: sources.

use super::BlockType;

/// The sources block types.
pub const TYPES: &[BlockType] = &[];

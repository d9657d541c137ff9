//! Primitive blocks: sinks.

use super::BlockType;

/// The sinks block types.
pub const TYPES: &[BlockType] = &[];

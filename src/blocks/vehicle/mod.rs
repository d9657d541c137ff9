//! Vehicle-dynamics blocks of the seed paper's 10-DOF model (see `docs/model.md`).

use super::BlockType;

/// The vehicle block types.
pub const TYPES: &[BlockType] = &[];

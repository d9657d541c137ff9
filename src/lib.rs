//! blocksim: a block-diagram dataflow simulation engine.
//!
//! A YAML diagram of typed blocks is loaded ([`diagram`]), resolved into a flat list of primitive
//! blocks, wired into a graph and scheduled in topological order ([`graph`]), compiled into flat
//! arrays ([`model`]) and stepped by a fixed-step solver ([`solver`], [`sim`]); the results are
//! written as CSV and JSON ([`output`]).

pub mod blocks;
pub mod expr;
pub mod suggest;

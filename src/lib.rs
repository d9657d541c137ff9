//! blocksim: a block-diagram dataflow simulation engine.
//!
//! A YAML diagram of typed blocks is loaded and resolved into a flat list of primitive blocks
//! ([`diagram`]), wired into a graph and scheduled in topological order ([`graph`]), compiled
//! into flat arrays ([`model`]) and stepped by a fixed-step solver ([`solver`], [`sim`]); the
//! results are written as CSV and JSON ([`output`]).

pub mod accel;
pub mod blocks;
pub mod commands;
pub mod diagram;
pub mod error;
pub mod events;
pub mod expr;
pub mod fault;
pub mod files;
pub mod fmi;
pub mod graph;
pub mod interrupt;
pub mod metrics;
pub mod model;
pub mod output;
pub mod pipeline;
pub mod sim;
pub mod solver;
pub mod suggest;

//! Scheduling: the order in which block outputs are evaluated at every solver stage.
//!
//! Nodes are blocks — or, for a block whose outputs are partly state-only and partly
//! input-dependent ([`Feedthrough::PerOutput`]), the two halves of it. An edge runs from the node
//! that produces a signal to the node whose outputs read it directly. A topological order of
//! that graph is the schedule; a cycle is an algebraic loop, reported with every block on it.

use petgraph::algo::{tarjan_scc, toposort};
use petgraph::graph::{DiGraph, NodeIndex};

use super::build::{Driver, Wiring};
use crate::blocks::{Feedthrough, Wanted};
use crate::diagram::FlatDiagram;
use crate::error::{DiagramError, Result};

/// One entry of the schedule: evaluate these outputs of this block.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Step {
    /// Block index.
    pub block: usize,
    /// Which of its outputs.
    pub wanted: Wanted,
}

/// The dependency graph of a wired diagram: nodes are [`Step`]s, edges direct dependencies.
#[derive(Debug, Clone)]
pub struct DependencyGraph {
    /// The graph.
    pub graph: DiGraph<Step, ()>,
    /// Per block, per output: the node that computes it.
    output_node: Vec<Vec<NodeIndex>>,
}

/// Whether output `o` of a block is state-only (reads no input directly).
fn state_only(feedthrough: &Feedthrough, o: usize, n_inputs: usize) -> bool {
    !feedthrough.output_has_feedthrough(o, n_inputs)
}

impl DependencyGraph {
    /// Builds the graph of direct (feedthrough) dependencies.
    pub fn new(wiring: &Wiring) -> Self {
        let mut graph = DiGraph::new();
        let mut output_node: Vec<Vec<NodeIndex>> = Vec::with_capacity(wiring.specs.len());
        let mut input_node: Vec<Vec<Option<NodeIndex>>> = Vec::with_capacity(wiring.specs.len());
        for (b, spec) in wiring.specs.iter().enumerate() {
            let n_in = spec.inputs.len();
            let n_out = spec.outputs.len();
            let only: Vec<bool> = (0..n_out)
                .map(|o| state_only(&spec.feedthrough, o, n_in))
                .collect();
            let split = only.iter().any(|s| *s) && only.iter().any(|s| !*s);
            let (first, second) = if split {
                (
                    graph.add_node(Step {
                        block: b,
                        wanted: Wanted::StateOnly,
                    }),
                    Some(graph.add_node(Step {
                        block: b,
                        wanted: Wanted::InputDependent,
                    })),
                )
            } else {
                (
                    graph.add_node(Step {
                        block: b,
                        wanted: Wanted::All,
                    }),
                    None,
                )
            };
            let dependent = second.unwrap_or(first);
            output_node.push(
                only.iter()
                    .map(|s| if *s { first } else { dependent })
                    .collect(),
            );
            input_node.push(
                (0..n_in)
                    .map(|i| {
                        (0..n_out)
                            .any(|o| spec.feedthrough.depends(o, i))
                            .then_some(dependent)
                    })
                    .collect(),
            );
        }
        for (b, drivers) in wiring.drivers.iter().enumerate() {
            for (i, driver) in drivers.iter().enumerate() {
                if let (Driver::Output { block, port, .. }, Some(to)) = (driver, input_node[b][i]) {
                    let from = output_node[*block][*port];
                    graph.update_edge(from, to, ());
                }
            }
        }
        Self { graph, output_node }
    }

    /// The node computing output `port` of `block`.
    pub fn output_node(&self, block: usize, port: usize) -> NodeIndex {
        self.output_node[block][port]
    }
}

/// The evaluation order, or the algebraic loop that prevents one.
pub fn schedule(flat: &FlatDiagram, wiring: &Wiring) -> Result<Vec<Step>> {
    let deps = DependencyGraph::new(wiring);
    match toposort(&deps.graph, None) {
        Ok(order) => Ok(order
            .into_iter()
            .map(|n| deps.graph[n])
            .filter(|s| !wiring.specs[s.block].outputs.is_empty())
            .collect()),
        Err(cycle) => Err(algebraic_loop(flat, &deps, cycle.node_id())),
    }
}

/// Names every block of the loop through `start`, in order around it.
fn algebraic_loop(flat: &FlatDiagram, deps: &DependencyGraph, start: NodeIndex) -> DiagramError {
    let g = &deps.graph;
    let sccs = tarjan_scc(g);
    let component = sccs
        .into_iter()
        .find(|c| c.contains(&start))
        .unwrap_or_else(|| vec![start]);
    let path = cycle_through(g, start, &component);
    let names: Vec<String> = path
        .iter()
        .map(|n| format!("`{}`", flat.blocks[g[*n].block].path))
        .collect();
    let first = &flat.blocks[g[start].block];
    let mut members: Vec<String> = component
        .iter()
        .map(|n| flat.blocks[g[*n].block].path.clone())
        .collect();
    members.sort();
    members.dedup();
    DiagramError::at(
        first.loc.as_ref(),
        format!(
            "algebraic loop: {} → `{}`; each of these blocks passes its input straight to its output ({} blocks in the loop: {})",
            names.join(" → "),
            first.path,
            members.len(),
            members.join(", ")
        ),
    )
    .with_help("break the loop with a `memory` block (the previous step's value), or through a block with state (an integrator)")
}

/// A shortest cycle from `start` back to itself inside `component` (breadth-first).
fn cycle_through(
    g: &DiGraph<Step, ()>,
    start: NodeIndex,
    component: &[NodeIndex],
) -> Vec<NodeIndex> {
    use std::collections::{HashMap, VecDeque};
    let mut parent: HashMap<NodeIndex, NodeIndex> = HashMap::new();
    let mut queue = VecDeque::from([start]);
    while let Some(n) = queue.pop_front() {
        for next in g.neighbors(n) {
            if next == start {
                let mut path = vec![n];
                let mut cur = n;
                while cur != start {
                    cur = parent[&cur];
                    path.push(cur);
                }
                path.reverse();
                return path;
            }
            if component.contains(&next) && !parent.contains_key(&next) {
                parent.insert(next, n);
                queue.push_back(next);
            }
        }
    }
    vec![start]
}

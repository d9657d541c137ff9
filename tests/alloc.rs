//! The step loop allocates nothing: a counting global allocator around `Run::advance`.

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use blocksim::diagram::Overrides;
use blocksim::metrics::MetricSet;
use blocksim::pipeline::build;
use blocksim::sim::{Recording, Run};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made by the step loop of `diagram` with every signal logged, every `log_every`
/// step, and its metrics' probes recorded.
fn loop_allocations(diagram: &str, overrides: &Overrides, log_every: u64) -> (usize, u64) {
    let (model, info) = build(&common::path(diagram), overrides).unwrap();
    let metrics = MetricSet::new(&info, &model).unwrap();
    let recording = Recording {
        log: model.all_columns(),
        log_every,
        probes: metrics.probes.clone(),
        max_rows: None,
    };
    let mut run = Run::new(&model, &info.solver, recording);
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    run.advance(u64::MAX, None);
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    let steps = run.steps_done();
    assert_eq!(steps, info.solver.steps(), "{diagram} did not finish");
    (after - before, steps)
}

#[test]
fn the_step_loop_allocates_nothing() {
    for diagram in [
        "diagrams/mass_spring_damper.yaml",
        "diagrams/quarter_car.yaml",
        "diagrams/quarter_car_variants.yaml",
    ] {
        for every in [1, 7] {
            let (n, steps) = loop_allocations(diagram, &Overrides::default(), every);
            assert_eq!(
                n, 0,
                "{diagram} (log every {every}): {n} allocations in {steps} steps"
            );
        }
    }
}

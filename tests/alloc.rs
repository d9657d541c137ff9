//! The step loop allocates nothing: a counting global allocator (per thread, so that the tests
//! may run in parallel) around `Run::advance` and the variable-step methods' `step`.

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use blocksim::diagram::Overrides;
use blocksim::metrics::MetricSet;
use blocksim::pipeline::build;
use blocksim::sim::{Recording, Run};

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

/// Allocations made by this thread so far.
fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

fn count() {
    // a thread being torn down has no counter left: nothing to count then
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made by the step loop of `diagram` (accelerated as `overrides` say) with every
/// signal logged, every `log_every` step, and its metrics' probes recorded.
fn loop_allocations(diagram: &str, overrides: &Overrides, log_every: u64) -> (usize, u64) {
    let (model, info) = build(&common::path(diagram), overrides).unwrap();
    // accelerated, the run takes the compiled steps
    assert_eq!(model.has_rk4_step(), overrides.accelerate, "{diagram}");
    let metrics = MetricSet::new(&info, &model).unwrap();
    let recording = Recording {
        log: model.all_columns(),
        log_every,
        probes: metrics.probes.clone(),
        max_rows: None,
    };
    let mut run = Run::new(&model, &info.solver, recording);
    let before = allocations();
    run.advance(u64::MAX, None);
    let after = allocations();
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
        for (every, accelerate) in [(1, false), (7, false), (1, true), (7, true)] {
            let overrides = Overrides {
                accelerate,
                ..Overrides::default()
            };
            let (n, steps) = loop_allocations(diagram, &overrides, every);
            assert_eq!(
                n, 0,
                "{diagram} (log every {every}, accelerated: {accelerate}): {n} allocations in {steps} steps"
            );
        }
    }
}

#[test]
fn the_variable_step_methods_allocate_nothing_per_step() {
    use blocksim::solver::{Method, Tolerances, new_solver};
    use common::problems::{Robertson, VanDerPol};
    // Van der Pol μ = 1000 (relaxation jumps: rejections, Newton failures, refactorizations)
    // and Robertson, each after the solver's first step
    for method in [Method::Rk45, Method::TrBdf2, Method::Radau5] {
        for (system, y0, t_end) in [
            (
                &mut VanDerPol as &mut dyn blocksim::solver::System,
                vec![2.0, 0.0],
                3000.0,
            ),
            (&mut Robertson, vec![1.0, 0.0, 0.0], 1e5),
        ] {
            let tol = Tolerances {
                rtol: 1e-5,
                atol: 1e-9,
                ..Tolerances::default()
            };
            let mut solver = new_solver(method, y0.len(), tol, None);
            let mut y = y0.clone();
            let mut t = 0.0;
            t += solver.step(system, t, t_end, &mut y).unwrap();
            let before = allocations();
            let mut steps = 0;
            while t < t_end && steps < 5000 {
                let h_max = t_end - t;
                let h = solver.step(system, t, h_max, &mut y).unwrap();
                t = if h == h_max { t_end } else { t + h };
                steps += 1;
            }
            let n = allocations() - before;
            assert_eq!(n, 0, "{}: {n} allocations in {steps} steps", method.name());
            assert!(solver.stats().factorizations > 2 || method == Method::Rk45);
        }
    }
}

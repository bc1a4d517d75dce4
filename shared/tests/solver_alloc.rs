//! The solver allocates nothing per tick once a character is set up
//! (ozz-style runtime: every buffer lives in `Character`). Its own test
//! binary, with one test, so the counting allocator sees no other test.

use footfall::{
    analysis::{self, AnalysisOptions},
    demo,
    params::Params,
    solver::{tick, Character, Input, Locomotion},
    terrain::Heightfield,
};
use glam::{Quat, Vec3};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

struct Counting;
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    /// Set on the test's own thread: the harness's other threads may
    /// allocate at any time (seen once in a full `cargo test` run), and
    /// those allocations are not the solver's.
    static COUNTED: Cell<bool> = const { Cell::new(false) };
}

fn count() {
    if COUNTED.try_with(Cell::get).unwrap_or(false) {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
    }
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

#[test]
fn ticks_allocate_nothing() {
    COUNTED.with(|c| c.set(true));
    for name in demo::NAMES {
        let d = demo::build(name, &Default::default()).unwrap();
        let rig = d.truth_rig().unwrap();
        let analyses = analysis::analyse_all(&d.model, &rig, &AnalysisOptions::default()).unwrap();
        let loco =
            Locomotion::new(Arc::new(d.model.clone()), rig, analyses, &Params::default()).unwrap();
        let mut ch = Character::new(&loco).unwrap();
        let ground = Heightfield::rough(7, 64, 0.25, 0.05).unwrap();
        let run = |from: usize, to: usize, ch: &mut Character| {
            for k in from..to {
                let t = k as f32 / 60.0;
                // Walk, turn, stop and go: every branch of the tick.
                let speed = if (2.0..3.0).contains(&t) { 0.0 } else { 1.0 };
                let input = Input {
                    position: Vec3::new(0.0, 0.0, t),
                    orientation: Quat::from_rotation_y(0.2 * t),
                    velocity: Quat::from_rotation_y(0.2 * t) * Vec3::new(0.0, 0.0, speed),
                    angular_speed: 0.2,
                    dt: 1.0 / 60.0,
                };
                tick(&loco, ch, &input, &ground);
            }
        };
        // The first ticks may not allocate either, but warm up anyway.
        run(0, 10, &mut ch);
        let before = ALLOCATIONS.load(Ordering::Relaxed);
        run(10, 300, &mut ch);
        let after = ALLOCATIONS.load(Ordering::Relaxed);
        assert_eq!(
            after - before,
            0,
            "{name}: {} allocations in 290 ticks",
            after - before
        );
    }
}

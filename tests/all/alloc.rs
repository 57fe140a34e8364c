//! No allocation on the controller's path: a counting global allocator (per thread, so the
//! other tests running beside it do not count) around `Controller::step`.

use gaitlab::controller::Controller;
use gaitlab::gait::Mode;
use gaitlab::headless::apply_event;
use gaitlab::robot::{JointVector, RobotDescription};
use gaitlab::runner::Runner;
use gaitlab::scenario::EventSchedule;
use gaitlab::scenario::{EventSpec, Scenario};
use gaitlab::stepper::SolveMethod;

use gaitlab::wbc::{Actuation, BipedLayout};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: every call is forwarded to the system allocator unchanged; the counter is a
// thread-local `Cell` with a const initialiser, which does not allocate.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        // SAFETY: the caller's contract, passed on.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: the caller's contract, passed on.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        // SAFETY: the caller's contract, passed on.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        // SAFETY: the caller's contract, passed on.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static COUNTING: Counting = Counting;

fn allocations() -> usize {
    ALLOCATIONS.with(|c| c.get())
}

/// Walking, running, sneaking and walking on stones, a twin controller steps on the runner's measured states, with
/// the scenario's events applied to both (gait changes to the twin too); every tick on which it
/// allocates must be one where a QP left its warm active set for clarabel (which allocates per
/// interior-point solve).
#[test]
fn the_controller_allocates_only_when_clarabel_runs() {
    // The counter counts.
    let before = allocations();
    let probe: Vec<u8> = Vec::with_capacity(16);
    assert!(allocations() > before && probe.capacity() >= 16);
    for (name, mode) in [
        ("walk-forward", Mode::LipmWalking),
        ("run-forward", Mode::Running),
        ("sneaking", Mode::Sneaking),
        ("stepping-stones", Mode::LipmWalking),
    ] {
        let scenario = Scenario::load(name).unwrap();
        let config = scenario.runner_config();
        let mut runner = Runner::new(RobotDescription::bolt(), config.clone()).unwrap();
        let robot = RobotDescription::bolt();
        let layout = BipedLayout::bolt(&robot.model, &robot.source).unwrap();
        let actuation = Actuation {
            torque_limits: JointVector::from_slice(runner.torque_limits()),
            armature: config.sim.armature,
            period: config.sim.dt,
        };
        let first = runner.step();
        let mut twin = Controller::new(
            &robot.model,
            layout,
            config.controller,
            &actuation,
            &first.state,
        )
        .unwrap();
        twin.set_footholds(runner.footholds().cloned());
        let mut schedule = EventSchedule::new(&scenario);
        let (mut ticks, mut warm, mut allocating) = (0, 0, Vec::new());
        let (mut interior_allocations, mut in_mode) = (0, 0);
        while runner.time() < scenario.file.duration - 1e-9 {
            let now = runner.time();
            while let Some(event) = schedule.next_due(now, config.sim.dt) {
                if let EventSpec::SetGait { gait, .. } = event {
                    twin.set_gait(gait.params()).unwrap();
                }
                apply_event(&mut runner, event).unwrap();
            }
            let frame = runner.step();
            let before = allocations();
            let out = twin.step(&frame.state, frame.time);
            let count = allocations() - before;
            let interior = out
                .stepper
                .qp
                .is_none_or(|q| q.method == SolveMethod::InteriorPoint)
                || out.stepper.footholds.is_some_and(|f| f.interior_point)
                || out
                    .wbc
                    .inverse_dynamics
                    .is_none_or(|s| s.method == SolveMethod::InteriorPoint);
            ticks += 1;
            in_mode += usize::from(out.stepper.nominal.mode == mode);
            if interior {
                interior_allocations += count;
            } else {
                warm += 1;
                if count > 0 {
                    allocating.push((frame.time, count));
                }
            }
        }
        assert!(in_mode > 2000, "{name}: {in_mode} ticks in {mode}");
        // Most ticks re-solve warm: 88 % in run-forward, whose running swing moves the torque
        // bounds in and out of the active set more often than walking's.
        assert!(warm > ticks * 4 / 5, "{name}: {warm} warm ticks of {ticks}");
        // clarabel's solves do allocate, when there are any.
        assert!(warm == ticks || interior_allocations > 0, "{name}");
        assert!(
            allocating.is_empty(),
            "{name}: allocations on warm ticks (time, count): {allocating:?}"
        );
    }
}

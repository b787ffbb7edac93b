//! `fmi2DoStep` allocates nothing (MODEL.md section 8: "no heap allocation per step"; issue 6).
//!
//! A counting global allocator wraps the system allocator. Counting is armed only on the
//! thread that measures, around the calls measured, and the measurements run one at a time,
//! so the test harness's other threads cannot disturb the count. Every scenario warms up
//! first (the first calls may legitimately grow something once), then drives many steps with
//! inputs that change every step, set outside the counted section, and asserts that
//! `do_step` (the safe instance behind `fmi2DoStep`) and the core's `Integrator::advance`
//! allocate nothing: not on a rough track, not at contact losses and re-contacts, not with
//! held or interpolated inputs.
//!
//! The last test asserts the same of the master's other per-step calls (set the rail and its
//! derivative, get outputs and counters) and reports what debug logging of events costs.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

use hertzwheel::fmi::instance::{Instance, Interface, LogSink, Status};
use hertzwheel::integrator::{Integrator, Quadratic, State, Tolerance, WheelDynamics};
use hertzwheel::model::WheelRail;
use hertzwheel::variables::{value_reference, Var};

struct CountingAllocator;

/// Allocations (alloc, alloc_zeroed, realloc) made while a thread had counting armed.
static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

thread_local! {
    static ARMED: Cell<bool> = const { Cell::new(false) };
}

fn note_allocation() {
    // `try_with`: the allocator also runs while thread-locals are being torn down.
    if ARMED.try_with(Cell::get).unwrap_or(false) {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
    }
}

unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note_allocation();
        System.alloc(layout)
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note_allocation();
        System.alloc_zeroed(layout)
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note_allocation();
        System.realloc(ptr, layout, new_size)
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// One measurement at a time: the counter is shared.
static SERIAL: Mutex<()> = Mutex::new(());

/// Runs `f` with counting armed on this thread; returns the allocations it made.
fn allocations_in<R>(f: impl FnOnce() -> R) -> (u64, R) {
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    ARMED.with(|armed| armed.set(true));
    let result = f();
    ARMED.with(|armed| armed.set(false));
    (ALLOCATIONS.load(Ordering::SeqCst) - before, result)
}

#[test]
fn the_counter_sees_allocations() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let (count, v) = allocations_in(|| std::hint::black_box(vec![1_u8; 64]));
    drop(v);
    assert_eq!(count, 1);
    let (count, _) = allocations_in(|| std::hint::black_box(1 + 1));
    assert_eq!(count, 0);
}

struct Silent;

impl LogSink for Silent {
    fn log(&self, _: Status, _: &str, _: &str) {}
}

fn vr(var: Var) -> u32 {
    value_reference(var)
}

/// A rail that changes every step: a few incommensurate sines (m), and its time derivative.
fn rail(t: f64, amplitude: f64) -> (f64, f64) {
    let waves = [(1.0, 37.0), (0.5, 151.0), (0.25, 613.0)];
    let mut r = (0.0, 0.0);
    for (a, w) in waves {
        r.0 += amplitude * a * (w * t).sin();
        r.1 += amplitude * a * w * (w * t).cos();
    }
    r
}

#[derive(Clone, Copy, PartialEq)]
enum Rail {
    /// `r` set before each step and held over it.
    Held,
    /// `r` and its first derivative set before each step (`fmi2SetRealInputDerivatives`).
    Linear,
}

struct Scenario {
    realistic: bool,
    y_start_over_z: f64,
    rail_amplitude: f64,
    rail: Rail,
    /// Also change `F_ext` every step (N).
    force_amplitude: f64,
    h: f64,
}

/// An initialized Co-Simulation instance of `scenario`, logging off (as masters start it).
fn instance(scenario: &Scenario) -> Instance {
    let mut instance = Instance::new("wheel".into(), Interface::CoSimulation, Box::new(Silent), false);
    instance.setup_experiment(None, 0.0, None).unwrap();
    instance.enter_initialization_mode().unwrap();
    if scenario.realistic {
        let vrs = [vr(Var::Mass), vr(Var::Preload), vr(Var::WheelDiameter), vr(Var::WheelProfileRadius), vr(Var::RailHeadRadius)];
        instance.set_real(&vrs, &[800.0, 75e3, 0.92, f64::INFINITY, 0.3]).unwrap();
        instance.set_integer(&[vr(Var::StiffnessModel)], &[3]).unwrap();
    }
    let mut z = [0.0];
    instance.get_real(&[vr(Var::StaticDeflection)], &mut z).unwrap();
    instance.set_real(&[vr(Var::InitialOffset)], &[scenario.y_start_over_z * z[0]]).unwrap();
    let (r0, r0_rate) = rail(0.0, scenario.rail_amplitude);
    instance.set_real(&[vr(Var::Rail)], &[r0]).unwrap();
    if scenario.rail == Rail::Linear {
        instance.set_input_derivatives(&[vr(Var::Rail)], &[1], &[r0_rate]).unwrap();
    }
    instance.exit_initialization_mode().unwrap();
    instance
}

/// Sets the inputs of step `k` (not counted), then counts what `do_step` allocates.
fn step(instance: &mut Instance, scenario: &Scenario, k: usize) -> u64 {
    let t = k as f64 * scenario.h;
    let (r, r_rate) = rail(t, scenario.rail_amplitude);
    instance.set_real(&[vr(Var::Rail)], &[r]).unwrap();
    if scenario.rail == Rail::Linear {
        instance.set_input_derivatives(&[vr(Var::Rail)], &[1], &[r_rate]).unwrap();
    }
    if scenario.force_amplitude != 0.0 {
        instance.set_real(&[vr(Var::ExternalForce)], &[scenario.force_amplitude * (k % 7) as f64]).unwrap();
    }
    let (count, outcome) = allocations_in(|| instance.do_step(t, scenario.h));
    outcome.unwrap_or_else(|f| panic!("do_step at t = {t}: {f:?}"));
    count
}

fn counters(instance: &Instance) -> [i32; 2] {
    let mut values = [0; 2];
    instance.get_integer(&[vr(Var::SolverSteps), vr(Var::ContactLosses)], &mut values).unwrap();
    values
}

/// Warm-up, then `steps` counted steps; returns (allocations, accepted steps, contact losses)
/// over the counted part.
fn drive(scenario: &Scenario, steps: usize) -> (u64, i32, i32) {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let mut instance = instance(scenario);
    let warm_up = 100;
    for k in 0..warm_up {
        step(&mut instance, scenario, k);
    }
    let [steps_before, losses_before] = counters(&instance);
    let allocations: u64 = (warm_up..warm_up + steps).map(|k| step(&mut instance, scenario, k)).sum();
    let [steps_after, losses_after] = counters(&instance);
    (allocations, steps_after - steps_before, losses_after - losses_before)
}

#[test]
fn do_step_does_not_allocate_on_a_rough_track_with_interpolated_rail() {
    // The realistic preset (z* = 90 um) on a rail moving by millimetres, 1 ms steps.
    let scenario =
        Scenario { realistic: true, y_start_over_z: 0.0, rail_amplitude: 2e-3, rail: Rail::Linear, force_amplitude: 0.0, h: 1e-3 };
    let (allocations, steps, _) = drive(&scenario, 10_000);
    assert!(steps >= 10_000, "the integrator did work: {steps} steps");
    assert_eq!(allocations, 0, "do_step allocated {allocations} times in 10000 calls");
}

#[test]
fn do_step_does_not_allocate_with_held_inputs_and_external_force() {
    let scenario =
        Scenario { realistic: true, y_start_over_z: 0.2, rail_amplitude: 1e-4, rail: Rail::Held, force_amplitude: 500.0, h: 5e-4 };
    let (allocations, steps, _) = drive(&scenario, 10_000);
    assert!(steps >= 10_000);
    assert_eq!(allocations, 0, "do_step allocated {allocations} times in 10000 calls");
}

#[test]
fn do_step_does_not_allocate_at_contact_losses_and_recontacts() {
    // The paper preset released 1.5 z* above equilibrium loses contact every period.
    let scenario =
        Scenario { realistic: false, y_start_over_z: -1.5, rail_amplitude: 1e-8, rail: Rail::Held, force_amplitude: 0.0, h: 1e-3 };
    let (allocations, _, losses) = drive(&scenario, 10_000);
    assert!(losses > 500, "the scenario must exercise contact events: {losses} losses");
    assert_eq!(allocations, 0, "do_step allocated {allocations} times over {losses} contact losses");
}

#[test]
fn do_step_does_not_allocate_in_flight_on_a_rough_track() {
    // The paper preset's small preload on the same rough rail: mostly in flight, with impacts.
    let scenario =
        Scenario { realistic: false, y_start_over_z: 0.0, rail_amplitude: 2e-3, rail: Rail::Linear, force_amplitude: 0.0, h: 1e-3 };
    let (allocations, _, losses) = drive(&scenario, 10_000);
    assert!(losses > 0, "the scenario must lose contact");
    assert_eq!(allocations, 0, "do_step allocated {allocations} times over {losses} contact losses");
}

#[test]
fn the_core_integrator_does_not_allocate() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let p = WheelRail::paper();
    let d = p.derive();
    let tolerance = Tolerance { relative: 1e-8, length_scale: d.length_scale, rate_scale: d.rate_scale };
    let mut solver = Integrator::new(tolerance);
    // Released 1.5 z* above equilibrium: contact is lost and regained every period.
    let mut y = State::new(d.z_static * (1.0 - 1.5), 0.0);
    let h = 1e-3;
    let mut events = 0;
    let mut total = 0;
    for k in 0..11_000 {
        let tc = k as f64 * h;
        let (r, r_rate) = rail(tc, 1e-8);
        let dynamics = WheelDynamics {
            mass: p.mass,
            preload: p.preload,
            law: d.law,
            rail: Quadratic { t_start: tc, value: r, rate: r_rate, acceleration: 0.0 },
            external_force: Quadratic::constant(tc, 0.0),
        };
        let mut t = tc;
        let (count, result) = allocations_in(|| solver.advance(&dynamics, &mut t, &mut y, tc + h, |_| events += 1));
        result.unwrap();
        if k >= 1000 {
            total += count;
        }
    }
    assert!(events > 1000, "contact events were exercised: {events}");
    assert_eq!(total, 0, "Integrator::advance allocated {total} times");
}

/// The master's other calls of one step allocate nothing either; with debug logging of events
/// on, each located event formats its message (reported, for BENCHMARKS.md:
/// `cargo test --release --test no_alloc -- --nocapture`).
#[test]
fn the_masters_other_per_step_calls_do_not_allocate() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let scenario =
        Scenario { realistic: true, y_start_over_z: 0.0, rail_amplitude: 2e-3, rail: Rail::Linear, force_amplitude: 0.0, h: 1e-3 };
    let mut instance = instance(&scenario);
    let n = 1000;
    let mut counts = [0_u64; 6];
    let mut out = [0.0; 5];
    let mut ints = [0; 3];
    let outputs = [vr(Var::Displacement), vr(Var::Velocity), vr(Var::Acceleration), vr(Var::Deflection), vr(Var::ContactForce)];
    let integers = [vr(Var::SolverSteps), vr(Var::SolverEvaluations), vr(Var::ContactLosses)];
    for k in 0..n {
        let t = k as f64 * scenario.h;
        let (r, r_rate) = rail(t, scenario.rail_amplitude);
        counts[0] += allocations_in(|| instance.set_real(&[vr(Var::Rail)], &[r]).unwrap()).0;
        counts[1] += allocations_in(|| instance.set_input_derivatives(&[vr(Var::Rail)], &[1], &[r_rate]).unwrap()).0;
        counts[2] += allocations_in(|| instance.do_step(t, scenario.h).unwrap()).0;
        counts[3] += allocations_in(|| instance.get_real(&outputs[..1], &mut out[..1]).unwrap()).0;
        counts[4] += allocations_in(|| instance.get_real(&outputs, &mut out).unwrap()).0;
        counts[5] += allocations_in(|| instance.get_integer(&integers, &mut ints).unwrap()).0;
    }
    // Debug logging of events on: every located event formats a message.
    let loud = Scenario { realistic: false, y_start_over_z: -1.5, rail_amplitude: 0.0, rail: Rail::Held, force_amplitude: 0.0, h: 1e-3 };
    let mut logging = self::instance(&loud);
    logging.set_debug_logging(true, &["logEvents"]).unwrap();
    let mut logged = 0;
    for k in 0..n {
        logged += allocations_in(|| logging.do_step(k as f64 * loud.h, loud.h).unwrap()).0;
    }
    let losses = counters(&logging)[1];
    let names = [
        "set_real(r)                [fmi2SetReal]",
        "set_input_derivatives(r)   [fmi2SetRealInputDerivatives]",
        "do_step                    [fmi2DoStep]",
        "get_real(x)                [fmi2GetReal]",
        "get_real(x, v, a, delta, Fc)",
        "get_integer(3 counters)    [fmi2GetInteger]",
    ];
    eprintln!("allocations per call, mean over {n} steps of the realistic preset (logging off):");
    for (name, count) in names.iter().zip(counts) {
        eprintln!("  {name:<58} {:.2}", count as f64 / n as f64);
    }
    eprintln!("do_step with debug logging of logEvents on: {logged} allocations over {n} steps with {losses} contact losses");
    for (name, count) in names.iter().zip(counts) {
        assert_eq!(count, 0, "{name} allocated {count} times in {n} calls");
    }
}

//! `ControllerConfig::memory_estimate` is an upper bound of what a controller allocates: the
//! byte budget that refuses an oversized `horizon` or `window` before anything is allocated
//! is only as good as this estimate. A counting allocator (its own test binary, so that no
//! other test shares it) measures the peak of live bytes while a controller is built and run
//! through its excitation until the predictor has been refreshed, for each solver.

use mfosc::controller::{Controller, Inputs, SampleOutput};
use mfosc::fmu::{read_config, FmuRobot, MfoscPlanar2R, Planar2RFmu};
use mfosc::variables::PLANAR2R;
use mfosc_fmi2::Model;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// Tracks the live bytes and their peak.
struct Peak;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);
/// One measurement at a time: the counters are global.
static SERIAL: Mutex<()> = Mutex::new(());

fn grow(bytes: usize) {
    let live = LIVE.fetch_add(bytes, Ordering::Relaxed) + bytes;
    PEAK.fetch_max(live, Ordering::Relaxed);
}

// SAFETY: forwards every call unchanged to the system allocator.
unsafe impl GlobalAlloc for Peak {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        grow(layout.size());
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        grow(layout.size());
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if new_size >= layout.size() {
            grow(new_size - layout.size());
        } else {
            LIVE.fetch_sub(layout.size() - new_size, Ordering::Relaxed);
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Peak = Peak;

/// Peak bytes allocated while a controller with these sizes is built and excited until its
/// window has been full for a few samples (each sample refreshes the predictor), and its
/// estimate.
fn measure(horizon: i32, window: i32, method: i32) -> (usize, u64) {
    let _one = SERIAL.lock().unwrap();
    let mut v = MfoscPlanar2R::variables().start_values();
    v.set_i(PLANAR2R.horizon, horizon);
    v.set_i(PLANAR2R.window, window);
    v.set_i(PLANAR2R.predictor_method, method);
    let config = read_config::<Planar2RFmu>(&v).unwrap();
    let estimate = config.memory_estimate();
    let samples = 2 * horizon as usize + window as usize + 3;
    let base = LIVE.load(Ordering::Relaxed);
    PEAK.store(base, Ordering::Relaxed);
    {
        let mut controller = Controller::new(config, Planar2RFmu::robot(&v).unwrap()).unwrap();
        let r = [1.0, 1.0, 0.0, 0.0, 0.0, 0.0];
        let (tau_g, f) = ([0.0; 2], [0.0; 2]);
        for k in 0..samples {
            // A slowly turning arm: the data are not degenerate, the solvers do their full work.
            let t = k as f64 * 0.01;
            let y = [
                0.7 + 0.1 * t.sin(),
                1.5 + 0.1 * (1.3 * t).cos(),
                0.1 * t.cos(),
                -0.13 * (1.3 * t).sin(),
                -0.1 * t.sin(),
                -0.169 * (1.3 * t).cos(),
            ];
            let inputs = Inputs { r: &r, y: &y, tau_g: &tau_g, f: &f, tau_p: &[] };
            let mut out = SampleOutput::default();
            controller.sample(&inputs, &mut out).unwrap();
            controller.commit(&inputs, &out).unwrap();
        }
        assert!(controller.identifier().window().is_full());
    }
    (PEAK.load(Ordering::Relaxed) - base, estimate)
}

#[test]
fn the_memory_estimate_bounds_what_a_controller_allocates() {
    // (horizon, window, predictor_method): the default, longer horizons and windows, and the
    // explicit-data solvers (pseudo_inverse = 1, qr_svd = 2), whose workspaces grow with the window,
    // and the longest windows, where the window itself dominates.
    for (i, j, method) in [
        (10, 200, 4),
        (30, 400, 4),
        (10, 200, 3),
        (10, 300, 1),
        (20, 300, 2),
        (40, 100, 4),
        (1, 100_000, 4),
        (1, 100_000, 3),
        (2, 50_000, 4),
    ] {
        let (peak, estimate) = measure(i, j, method);
        assert!(
            (peak as u64) <= estimate,
            "horizon {i}, window {j}, method {method}: {peak} bytes allocated, estimate {estimate}"
        );
        // Tight enough to mean something: not more than 4 times what is used.
        assert!(estimate <= 4 * peak as u64 + (2 << 20), "horizon {i}, window {j}, method {method}: {peak} vs {estimate}");
    }
}

//! Benchmarks of the identification engine (docs/results.md, "Identification").
//!
//! * `from_scratch/<data>_n<n>_i<i>_j<j>/<method>`: the predictor from a full window; the
//!   Gram-based methods include the Gram build by the Hankel recursion (2.26), as in the
//!   thesis' Table 2.1 ("the faster Hankel matrix multiplication ... was used for all the
//!   methods"), QR/SVD and the pseudo-inverse work on the explicit data.
//! * `per_sample/<data>_n<n>_i<i>_j<j>`: one window update (2.32) plus one predictor refresh
//!   with the default method, i.e. the controller's per-sample cost at `predictor_period = 1`.
//!
//! Before the timings it checks, with a counting global allocator, that the per-sample path
//! does not allocate after construction (the library's unit tests cannot install a global
//! allocator without affecting every other test of the crate).
//!
//! Run: `cargo bench --bench identification`; then `python3 scripts/bench_identification_numpy.py`
//! for numpy on the same cases and the ratio table.

use std::alloc::{GlobalAlloc, Layout, System};
use std::hint::black_box;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

use criterion::{BenchmarkId, Criterion};
use mfosc::identification::synthetic::{random_record, ArmExcitation, Record};
use mfosc::identification::{IdentificationConfig, Identifier, PredictorMethod};

/// Counts allocations (and reallocations) made through the global allocator.
struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards every call unchanged to the system allocator.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[derive(Clone, Copy)]
enum Data {
    Random,
    Arm,
}

impl Data {
    fn name(self) -> &'static str {
        match self {
            Data::Random => "random",
            Data::Arm => "arm",
        }
    }

    fn record(self, n: usize, len: usize) -> Record {
        match self {
            Data::Random => random_record(n, len, 1.0, 2024),
            Data::Arm => {
                assert_eq!(n, 2, "arm data is the 2R arm");
                ArmExcitation::default().simulate(len)
            }
        }
    }
}

fn case_id(data: Data, n: usize, i: usize, j: usize) -> String {
    format!("{}_n{n}_i{i}_j{j}", data.name())
}

/// An identifier with a full window; for arm data the window starts 1 s into the excitation.
fn filled(data: Data, n: usize, i: usize, j: usize, method: PredictorMethod) -> (Identifier, Record) {
    let mut cfg = IdentificationConfig::new(n, i, j);
    cfg.method = method;
    let cap = cfg.samples_needed();
    let skip = match data {
        Data::Arm => 1000,
        Data::Random => 0,
    };
    let rec = data.record(n, skip + cap + 30_000);
    let mut id = Identifier::new(cfg).expect("valid config");
    for k in 0..skip + cap {
        id.push(rec.tau(k), rec.y(k)).expect("finite data");
    }
    (id, rec)
}

/// Drives the per-sample path (push + refresh) over the record, wrapping around.
struct Stepper {
    id: Identifier,
    rec: Record,
    k: usize,
    start: usize,
}

impl Stepper {
    fn new(data: Data, n: usize, i: usize, j: usize) -> Self {
        let (id, rec) = filled(data, n, i, j, PredictorMethod::RankDeficientCholesky);
        let start = id.window().total_pushed();
        Stepper { id, rec, k: start, start }
    }

    fn step(&mut self) -> usize {
        if self.k >= self.rec.len() {
            self.k = self.start;
        }
        self.id.push(self.rec.tau(self.k), self.rec.y(self.k)).expect("finite data");
        self.k += 1;
        self.id.refresh().expect("refresh").rank()
    }
}

/// Allocations in `steps` per-sample steps after `warmup` steps (which include a Gram rebuild).
fn allocations_per_sample_path(data: Data, n: usize, i: usize, j: usize) -> (usize, usize) {
    let mut s = Stepper::new(data, n, i, j);
    for _ in 0..1200 {
        s.step();
    }
    let steps = 2100; // covers two rebuilds (rebuild_period 1000)
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    for _ in 0..steps {
        black_box(s.step());
    }
    (ALLOCATIONS.load(Ordering::Relaxed) - before, steps)
}

/// Allocations of a repeated predictor computation with `method` after its first use.
fn allocations_from_scratch(method: PredictorMethod) -> usize {
    let (mut id, _) = filled(Data::Arm, 2, 10, 100, method);
    id.compute_candidate(method).expect("solve");
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    for _ in 0..5 {
        id.rebuild_gram().expect("full");
        black_box(id.compute_candidate(method).expect("solve").rank);
    }
    ALLOCATIONS.load(Ordering::Relaxed) - before
}

fn check_allocations() {
    let mut bad = false;
    for (data, n, i, j) in [(Data::Arm, 2, 10, 1000), (Data::Random, 6, 10, 600)] {
        let (allocs, steps) = allocations_per_sample_path(data, n, i, j);
        println!(
            "allocation check: per-sample path {} (n,i,j)=({n},{i},{j}): {allocs} allocations in {steps} steps",
            data.name()
        );
        bad |= allocs != 0;
    }
    for method in PredictorMethod::ALL {
        let allocs = allocations_from_scratch(method);
        println!(
            "allocation check: {} from scratch (n,i,j)=(2,10,100): {allocs} allocations in 5 calls after the first",
            method.name()
        );
        bad |= allocs != 0;
    }
    assert!(!bad, "the per-sample path allocated");
}

fn bench_from_scratch(c: &mut Criterion) {
    let cases: [(usize, usize, usize); 5] = [(2, 10, 100), (2, 10, 1000), (2, 100, 1000), (6, 10, 500), (6, 20, 1000)];
    for (n, i, j) in cases {
        let datas: &[Data] = if n == 2 { &[Data::Random, Data::Arm] } else { &[Data::Random] };
        for &data in datas {
            let mut group = c.benchmark_group(format!("from_scratch/{}", case_id(data, n, i, j)));
            let big = 8 * i * n >= 480;
            if big {
                group.sample_size(10);
                group.warm_up_time(Duration::from_millis(300));
                group.measurement_time(Duration::from_secs(2));
            } else {
                group.sample_size(20);
                group.warm_up_time(Duration::from_millis(300));
                group.measurement_time(Duration::from_secs(1));
            }
            for method in PredictorMethod::ALL {
                let (mut id, _) = filled(data, n, i, j, method);
                let rank = id.compute_candidate(method).expect("solve").rank;
                println!("from_scratch {} {}: rank {rank} of {}", case_id(data, n, i, j), method.name(), 5 * i * n);
                group.bench_function(BenchmarkId::from_parameter(method.name()), |b| {
                    b.iter(|| {
                        if method.uses_gram() {
                            id.rebuild_gram().expect("full");
                        }
                        black_box(id.compute_candidate(method).expect("solve").rank)
                    })
                });
            }
            group.finish();
        }
    }
}

fn bench_per_sample(c: &mut Criterion) {
    let mut group = c.benchmark_group("per_sample");
    group.sample_size(30);
    group.warm_up_time(Duration::from_millis(500));
    group.measurement_time(Duration::from_secs(3));
    for (data, n, i, j) in [(Data::Arm, 2, 10, 1000), (Data::Random, 2, 10, 1000), (Data::Random, 6, 10, 600)] {
        let mut s = Stepper::new(data, n, i, j);
        let rank = s.step();
        println!("per_sample {}: rank {rank}", case_id(data, n, i, j));
        group.bench_function(BenchmarkId::from_parameter(case_id(data, n, i, j)), |b| b.iter(|| black_box(s.step())));
    }
    group.finish();
}

fn main() {
    check_allocations();
    // No HTML plots: rendering them takes longer than the measurements here.
    let mut c = Criterion::default().without_plots().configure_from_args();
    bench_per_sample(&mut c);
    bench_from_scratch(&mut c);
    c.final_summary();
}

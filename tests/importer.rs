//! The packaged FMUs through the `fmi` crate's importer (rust-fmi): load both .fmu files,
//! couple them in a fixed-step loop, and check the excitation phase end to end.
//!
//! Needs `target/fmu/*.fmu`: the README's test command builds them first.

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::traits::FmiImport;
use std::path::PathBuf;

fn fmu_path(id: &str) -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target"));
    let p = target.join("fmu").join(format!("{id}.fmu"));
    assert!(p.is_file(), "{} is missing: run `cargo run -p fmu-build` first", p.display());
    p
}

struct Fmu {
    import: Fmi2Import,
}

impl Fmu {
    fn load(id: &str) -> Self {
        Fmu { import: fmi::import::from_path(fmu_path(id)).expect("the FMU loads") }
    }

    fn vr(&self, name: &str) -> u32 {
        self.import
            .model_description()
            .model_variables
            .variables
            .iter()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("no variable {name}"))
            .value_reference
    }

    fn vrs(&self, name: &str, n: usize) -> Vec<u32> {
        (1..=n).map(|k| self.vr(&format!("{name}[{k}]"))).collect()
    }

    fn instantiate(&self, name: &str) -> InstanceCS {
        self.import.instantiate_cs(name, false, false).expect("instantiation succeeds")
    }
}

/// Couple controller and plant for `seconds` at `dt`; returns (q trajectory, torques).
fn excitation_run(controller: &Fmu, plant: &Fmu, dt: f64, seconds: f64) -> (Vec<[f64; 2]>, Vec<[f64; 2]>) {
    let mut c = controller.instantiate("controller");
    let mut p = plant.instantiate("plant");
    c.setup_experiment(None, 0.0, None).unwrap();
    p.setup_experiment(None, 0.0, None).unwrap();
    c.set_real(&[controller.vr("sample_time")], &[dt]).unwrap();
    c.enter_initialization_mode().unwrap();
    p.enter_initialization_mode().unwrap();
    let (y_p, y_c) = (plant.vrs("y", 6), controller.vrs("y", 6));
    let (tau_c, tau_p) = (controller.vrs("tau_opt", 2), plant.vrs("tau", 2));
    let mut y = [0.0; 6];
    let mut tau = [0.0; 2];
    p.get_real(&y_p, &mut y).unwrap();
    c.set_real(&y_c, &y).unwrap();
    c.exit_initialization_mode().unwrap();
    p.exit_initialization_mode().unwrap();
    let steps = (seconds / dt).round() as usize;
    let (mut qs, mut taus) = (Vec::with_capacity(steps), Vec::with_capacity(steps));
    for k in 0..steps {
        let t = k as f64 * dt;
        p.get_real(&y_p, &mut y).unwrap();
        c.set_real(&y_c, &y).unwrap();
        c.get_real(&tau_c, &mut tau).unwrap();
        p.set_real(&tau_p, &tau).unwrap();
        c.do_step(t, dt, true).unwrap();
        p.do_step(t, dt, true).unwrap();
        qs.push([y[0], y[1]]);
        taus.push(tau);
    }
    c.terminate().unwrap();
    p.terminate().unwrap();
    (qs, taus)
}

#[test]
fn excitation_through_the_fmi_importer_moves_the_arm_within_the_torque_limits() {
    let controller = Fmu::load("MfoscPlanar2R");
    let plant = Fmu::load("Planar2RArm");
    assert_eq!(controller.import.model_description().fmi_version, "2.0");
    let (qs, taus) = excitation_run(&controller, &plant, 1e-3, 2.0);
    let q0 = qs[0];
    let excursion = qs.iter().map(|q| (q[0] - q0[0]).abs().max((q[1] - q0[1]).abs())).fold(0.0, f64::max);
    // PRBS of 8 and 3 N m on a 1 kg, 1 m arm held by 30 (q0 - q) - 10 qdot: the prototype saw
    // excursions of 0.1 to 0.16 rad; anything above 10 mrad shows the arm is being excited, and
    // the hold must keep it well inside 0.5 rad.
    assert!(excursion > 0.01 && excursion < 0.5, "joint excursion {excursion} rad");
    let tau_max = 200.0;
    assert!(taus.iter().flatten().all(|t| t.abs() <= tau_max));
    // The PRBS levels are +-8 and +-3 N m plus a small hold torque: both joints see both signs.
    for j in 0..2 {
        assert!(taus.iter().any(|t| t[j] > 1.0) && taus.iter().any(|t| t[j] < -1.0));
    }
    let (qs2, taus2) = excitation_run(&controller, &plant, 1e-3, 2.0);
    assert_eq!(qs, qs2, "a run with the same seed is deterministic");
    assert_eq!(taus, taus2);
}

#[test]
fn the_packaged_description_reads_back_with_fmi_schema() {
    for (id, outputs) in [("MfoscPlanar2R", 28), ("Planar2RArm", 13)] {
        let fmu = Fmu::load(id);
        let md = fmu.import.model_description();
        assert_eq!(md.model_name, id);
        assert_eq!(md.variable_naming_convention.as_deref(), Some("structured"));
        assert_eq!(md.co_simulation.as_ref().unwrap().model_identifier, id);
        assert_eq!(md.model_structure.outputs.unknowns.len(), outputs, "{id}");
        let checked_in =
            std::fs::read_to_string(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("modelDescription/{id}.xml")))
                .unwrap();
        assert!(checked_in.contains(&md.guid), "{id}: the packaged GUID is the checked-in one");
    }
}

//! `fmu-build`: builds the controller and plant FMUs.
//!
//! 1. `cargo build --release` of both cdylibs;
//! 2. reads each binary's own model description (`mfosc_model_description`, generated from
//!    the model's variable declarations) and checks it against the checked-in copy under
//!    `modelDescription/` (`--update` rewrites the copy instead);
//! 3. writes the C header of the exported functions with cbindgen;
//! 4. zips `target/fmu/<modelIdentifier>.fmu`: modelDescription.xml,
//!    binaries/linux64/<modelIdentifier>.so, documentation/index.html;
//! 5. packs both FMUs into the SSP of the closed loop, `target/fmu/Planar2RLoop.ssp` ([`ssp`]).
//!
//! Usage: `cargo run -p fmu-build [-- --update] [--debug]`

use fmu_build::{bode, c_header, workspace_root};
use std::ffi::{c_char, CStr};
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

mod ssp;

/// One FMU: its model identifier, the cargo package and the library file it builds.
struct Fmu {
    identifier: &'static str,
    package: &'static str,
    library: &'static str,
    summary: &'static str,
    /// A section of its documentation page, and the files under `documentation/` it shows.
    figures: Option<(&'static str, &'static [Figure])>,
}

/// A file of an FMU's documentation: its name and what renders it.
type Figure = (&'static str, fn() -> String);

/// The controller's documentation section: the Bode plot of its default weights.
const WEIGHTS_SECTION: &str = "<h2>Default weights</h2>\n<p>Magnitude of the default error weight W1 (per row block) and torque weight W2, s-domain and Tustin at 10 ms \
     (parameters w1_position, w1_velocity_gain, w1_acceleration_gain, w2).</p>\n<img src=\"weights_bode.svg\" alt=\"Bode plot of the default weights\">\n";

const FMUS: &[Fmu] = &[
    Fmu {
        identifier: "MfoscPlanar2R",
        package: "mfosc",
        library: "libmfosc.so",
        summary: "Model-free operational-space controller for a planar 2R arm (thesis chapters 2, 3, 6).",
        figures: Some((WEIGHTS_SECTION, &[("weights_bode.svg", bode::default_weights_svg)])),
    },
    Fmu {
        identifier: "Planar2RArm",
        package: "planar2r-arm",
        library: "libplanar2r_arm.so",
        summary: "Rigid two-link planar arm (thesis Section 6.2): the plant the controller is tested on.",
        figures: None,
    },
];

fn target_dir(root: &Path) -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from).unwrap_or_else(|| root.join("target"))
}

/// The model description a built FMU binary reports about itself.
fn description_of(library: &Path) -> Result<String, String> {
    // SAFETY: loading our own freshly built cdylib; its initializers are Rust statics only.
    let lib = unsafe { libloading::Library::new(library) }.map_err(|e| format!("loading {}: {e}", library.display()))?;
    // SAFETY: the symbol is `extern "C" fn() -> *const c_char` in fmi2_functions.rs and
    // returns a NUL-terminated string owned by the library, copied before unloading.
    unsafe {
        let f: libloading::Symbol<unsafe extern "C" fn() -> *const c_char> =
            lib.get(b"mfosc_model_description").map_err(|e| format!("{}: {e}", library.display()))?;
        Ok(CStr::from_ptr(f()).to_str().map_err(|e| e.to_string())?.to_owned())
    }
}

fn documentation(fmu: &Fmu, xml: &str) -> String {
    format!(
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{id}</title></head><body>\n<h1>{id}</h1>\n<p>{summary}</p>\n\
         <p>FMI 2.0 Co-Simulation, built by mfosc fmu-build. The variables, their units and start values are in the model description below; \
         the project README explains the use.</p>\n{bode}<h2>modelDescription.xml</h2>\n<pre>{xml}</pre>\n</body></html>\n",
        id = fmu.identifier,
        summary = fmu.summary,
        bode = fmu.figures.map_or("", |(section, _)| section),
        xml = xml.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
    )
}

fn zip_fmu(path: &Path, fmu: &Fmu, xml: &str, binary: &[u8]) -> Result<(), String> {
    use zip::write::SimpleFileOptions;
    let file = fs::File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let options = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    let mut add = |name: &str, bytes: &[u8]| -> Result<(), String> {
        zip.start_file(name, options).map_err(|e| e.to_string())?;
        zip.write_all(bytes).map_err(|e| e.to_string())
    };
    add("modelDescription.xml", xml.as_bytes())?;
    add(&format!("binaries/linux64/{}.so", fmu.identifier), binary)?;
    add("documentation/index.html", documentation(fmu, xml).as_bytes())?;
    for (name, render) in fmu.figures.map_or(&[][..], |(_, files)| files) {
        add(&format!("documentation/{name}"), render().as_bytes())?;
    }
    zip.finish().map_err(|e| e.to_string())?;
    Ok(())
}

fn run() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let update = args.iter().any(|a| a == "--update");
    let debug = args.iter().any(|a| a == "--debug");
    if let Some(bad) = args.iter().find(|a| !matches!(a.as_str(), "--update" | "--debug")) {
        return Err(format!("unknown argument {bad:?}; usage: fmu-build [--update] [--debug]"));
    }
    let root = workspace_root();
    let target = target_dir(&root);
    let profile = if debug { "debug" } else { "release" };

    let mut cargo = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    cargo.current_dir(&root).args(["build", "--lib"]);
    if !debug {
        cargo.arg("--release");
    }
    for f in FMUS {
        cargo.args(["-p", f.package]);
    }
    let status = cargo.status().map_err(|e| format!("running cargo: {e}"))?;
    if !status.success() {
        return Err("cargo build of the FMU libraries failed".into());
    }

    let out_dir = target.join("fmu");
    fs::create_dir_all(out_dir.join("include")).map_err(|e| e.to_string())?;
    let header = c_header(&root)?;
    fs::write(out_dir.join("include/mfosc_fmi2_exports.h"), header).map_err(|e| e.to_string())?;

    let mut stale = Vec::new();
    let mut descriptions = Vec::new();
    for f in FMUS {
        let library = target.join(profile).join(f.library);
        let xml = description_of(&library)?;
        let checked_in = root.join("modelDescription").join(format!("{}.xml", f.identifier));
        let current = fs::read_to_string(&checked_in).unwrap_or_default();
        if current != xml {
            if update {
                fs::write(&checked_in, &xml).map_err(|e| e.to_string())?;
                println!("updated {}", checked_in.display());
            } else {
                stale.push(checked_in.display().to_string());
                continue;
            }
        }
        let binary = fs::read(&library).map_err(|e| format!("{}: {e}", library.display()))?;
        let fmu_path = out_dir.join(format!("{}.fmu", f.identifier));
        zip_fmu(&fmu_path, f, &xml, &binary)?;
        println!("wrote {}", fmu_path.display());
        descriptions.push(xml);
    }
    if !stale.is_empty() {
        return Err(format!(
            "the checked-in model description differs from the one generated from the variables: {}\n\
             review the change and run `cargo run -p fmu-build -- --update`",
            stale.join(", ")
        ));
    }
    // FMUS lists the controller, then the plant.
    let ssp = ssp::write(&out_dir, &descriptions[0], &descriptions[1])?;
    println!("wrote {}", ssp.display());
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("fmu-build: {e}");
            ExitCode::FAILURE
        }
    }
}

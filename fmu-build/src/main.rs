//! `fmu-build`: builds the controller and plant FMUs.
//!
//! 1. `cargo build --release` of the 2R cdylibs and the 3-RPR plant's, and of the crates it
//!    writes for the arms of URDFs ([`robots`]: the UR5 by default, or the one of `--urdf`);
//! 2. reads each binary's own model description (`mfosc_model_description`, generated from
//!    the model's variable declarations) and checks it against the checked-in copy under
//!    `modelDescription/` (`--update` rewrites the copy instead);
//! 3. writes the C header of the exported functions with cbindgen;
//! 4. zips `target/fmu/<modelIdentifier>.fmu`: modelDescription.xml,
//!    binaries/linux64/<modelIdentifier>.so, documentation/index.html (and resources/robot.urdf);
//! 5. packs the 2R FMUs into the SSP of the closed loop, `target/fmu/Planar2RLoop.ssp` ([`ssp`]).
//!
//! Usage: `cargo run -p fmu-build [-- --update] [--debug]`, or for an arm of one's own
//! `cargo run -p fmu-build -- --urdf PATH --tip LINK [--base LINK] [--name NAME] [--plant[=NAME]]
//! [--q0 Q1,...] [--space position|pose]` (docs/robots.md).

use fmu_build::{bode, c_header, workspace_root};
use std::ffi::{c_char, CStr};
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

mod robots;
mod ssp;

/// One FMU: its model identifier, the library file it is built into, and what its zip holds
/// besides the model description and the binary.
struct Fmu {
    identifier: String,
    library: PathBuf,
    summary: String,
    /// A section of its documentation page, and the files under `documentation/` it shows.
    figures: Option<(&'static str, &'static [Figure])>,
    /// Files under `resources/` (name, content).
    resources: Vec<(String, Vec<u8>)>,
}

/// A file of an FMU's documentation: its name and what renders it.
type Figure = (&'static str, fn() -> String);

/// The controller's documentation section: the Bode plot of its default weights.
const WEIGHTS_SECTION: &str = "<h2>Default weights</h2>\n<p>Magnitude of the default error weight W1 (per row block) and torque weight W2, s-domain and Tustin at 10 ms \
     (parameters w1_position, w1_velocity_gain, w1_acceleration_gain, w2).</p>\n<img src=\"weights_bode.svg\" alt=\"Bode plot of the default weights\">\n";

/// The FMUs of the workspace's own crates: the 2R controller, then its plant (the SSP takes
/// these two first), then the 3-RPR parallel manipulator's plant.
fn planar2r_fmus(lib_dir: &Path) -> Vec<Fmu> {
    vec![
        Fmu {
            identifier: "MfoscPlanar2R".into(),
            library: lib_dir.join("libmfosc.so"),
            summary: "Model-free operational-space controller for a planar 2R arm (thesis chapters 2, 3, 6).".into(),
            figures: Some((WEIGHTS_SECTION, &[("weights_bode.svg", bode::default_weights_svg)])),
            resources: Vec::new(),
        },
        Fmu {
            identifier: "Planar2RArm".into(),
            library: lib_dir.join("libplanar2r_arm.so"),
            summary: "Rigid two-link planar arm (thesis Section 6.2): the plant the controller is tested on.".into(),
            figures: None,
            resources: Vec::new(),
        },
        Fmu {
            identifier: "Planar3RPR".into(),
            library: lib_dir.join("libplanar3rpr_plant.so"),
            summary: "Rigid 3-RPR planar parallel manipulator (thesis Section 5.2): actuated prismatic legs between passive revolutes, in minimal coordinates.".into(),
            figures: None,
            resources: Vec::new(),
        },
    ]
}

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
        summary = fmu.summary.replace('&', "&amp;").replace('<', "&lt;"),
        bode = fmu.figures.map_or("", |(section, _)| section),
        xml = xml.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
    )
}

/// Zip `out_dir/<identifier>.fmu` from the FMU's library and its model description.
fn write_fmu(out_dir: &Path, fmu: &Fmu, xml: &str) -> Result<(), String> {
    use zip::write::SimpleFileOptions;
    let binary = fs::read(&fmu.library).map_err(|e| format!("{}: {e}", fmu.library.display()))?;
    let path = out_dir.join(format!("{}.fmu", fmu.identifier));
    let file = fs::File::create(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let options = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    let mut add = |name: &str, bytes: &[u8]| -> Result<(), String> {
        zip.start_file(name, options).map_err(|e| e.to_string())?;
        zip.write_all(bytes).map_err(|e| e.to_string())
    };
    add("modelDescription.xml", xml.as_bytes())?;
    add(&format!("binaries/linux64/{}.so", fmu.identifier), &binary)?;
    add("documentation/index.html", documentation(fmu, xml).as_bytes())?;
    for (name, bytes) in &fmu.resources {
        add(&format!("resources/{name}"), bytes)?;
    }
    for (name, render) in fmu.figures.map_or(&[][..], |(_, files)| files) {
        add(&format!("documentation/{name}"), render().as_bytes())?;
    }
    zip.finish().map_err(|e| e.to_string())?;
    println!("wrote {}", path.display());
    Ok(())
}

const USAGE: &str = "usage: fmu-build [--update] [--debug]\n       \
     fmu-build --urdf PATH --tip LINK [--base LINK] [--name NAME] [--plant[=NAME]] [--q0 Q1,Q2,...] [--space position|pose] [--debug]";

/// What the command line asks for.
struct Options {
    update: bool,
    debug: bool,
    /// An arm of the user's (only its FMUs are built), else the default build.
    arm: Option<robots::Arm>,
}

fn parse(args: &[String]) -> Result<Options, String> {
    let (mut update, mut debug) = (false, false);
    let (mut urdf, mut tip, mut base, mut name, mut plant, mut q0) = (None, None, None, None, None, None);
    let mut pose = None;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let (key, inline) = match a.split_once('=') {
            Some((k, v)) => (k, Some(v.to_string())),
            None => (a.as_str(), None),
        };
        let mut value =
            |what: &str| inline.clone().or_else(|| it.next().cloned()).ok_or(format!("{what} needs a value\n{USAGE}"));
        match key {
            "--update" => update = true,
            "--debug" => debug = true,
            "--urdf" => urdf = Some(PathBuf::from(value("--urdf")?)),
            "--tip" => tip = Some(value("--tip")?),
            "--base" => base = Some(value("--base")?),
            "--name" => name = Some(value("--name")?),
            "--plant" => plant = Some(inline.clone()),
            "--q0" => {
                let text = value("--q0")?;
                let q: Result<Vec<f64>, _> = text.split(',').map(|x| x.trim().parse::<f64>()).collect();
                q0 = Some(q.map_err(|e| format!("--q0 {text:?}: {e}"))?);
            }
            "--space" => {
                pose = Some(match value("--space")?.as_str() {
                    "position" => false,
                    "pose" => true,
                    other => return Err(format!("--space {other:?}: position or pose")),
                })
            }
            _ => return Err(format!("unknown argument {a:?}\n{USAGE}")),
        }
    }
    let arm = match (urdf, tip) {
        (None, None) if base.is_none() && name.is_none() && plant.is_none() && q0.is_none() && pose.is_none() => None,
        (Some(urdf), Some(tip)) => {
            if update {
                return Err(
                    "--update rewrites the checked-in descriptions of the default build; it does not go with --urdf".into()
                );
            }
            let stem = urdf
                .file_stem()
                .map_or("Arm".to_string(), |s| s.to_string_lossy().replace(|c: char| !c.is_ascii_alphanumeric(), "_"));
            let controller = name.unwrap_or_else(|| format!("Mfosc_{stem}"));
            let plant = plant.map(|p| p.unwrap_or_else(|| format!("{controller}Arm")));
            Some(robots::Arm { urdf, base, tip, controller, plant, q0, pose: pose.unwrap_or(false) })
        }
        _ => return Err(format!("--urdf and --tip go together, and the other arm options need them\n{USAGE}")),
    };
    Ok(Options { update, debug, arm })
}

/// `cargo build --lib` of a manifest (None: the workspace's packages) into the target dir.
fn cargo_build(root: &Path, target: &Path, debug: bool, what: &[&str]) -> Result<(), String> {
    let mut cargo = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    cargo.current_dir(root).args(["build", "--lib"]).args(what).arg("--target-dir").arg(target);
    if !debug {
        cargo.arg("--release");
    }
    let status = cargo.status().map_err(|e| format!("running cargo: {e}"))?;
    if !status.success() {
        return Err(format!("cargo build {} failed", what.join(" ")));
    }
    Ok(())
}

/// Write the crates of an arm's FMUs and build them, into a target directory of their own:
/// the workspace's `libmfosc.rlib` has no hash in its name (the package is also a cdylib),
/// and the build without the 2R's FMI functions would overwrite it.
fn arm_fmus(root: &Path, target: &Path, debug: bool, arm: &robots::Arm) -> Result<Vec<Fmu>, String> {
    let robots_target = target.join("robots").join("target");
    let lib_dir = robots_target.join(if debug { "debug" } else { "release" });
    let mut fmus = Vec::new();
    for g in robots::generate(root, target, arm)? {
        let manifest = g.dir.join("Cargo.toml");
        cargo_build(root, &robots_target, debug, &["--manifest-path", &manifest.display().to_string()])?;
        fmus.push(Fmu {
            identifier: g.identifier,
            library: lib_dir.join(&g.library),
            summary: g.summary,
            figures: None,
            resources: vec![("robot.urdf".into(), g.urdf.into_bytes())],
        });
    }
    Ok(fmus)
}

/// The 3-RPR's controller FMU, built from its generated crate.
fn parallel_controller_fmu(root: &Path, target: &Path, debug: bool) -> Result<Fmu, String> {
    let robots_target = target.join("robots").join("target");
    let g = robots::parallel_controller(root, target)?;
    cargo_build(root, &robots_target, debug, &["--manifest-path", &g.dir.join("Cargo.toml").display().to_string()])?;
    Ok(Fmu {
        identifier: g.identifier,
        library: robots_target.join(if debug { "debug" } else { "release" }).join(&g.library),
        summary: g.summary,
        figures: None,
        resources: Vec::new(),
    })
}

fn run() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let options = parse(&args)?;
    let root = workspace_root();
    let target = target_dir(&root);
    let lib_dir = target.join(if options.debug { "debug" } else { "release" });
    let out_dir = target.join("fmu");
    fs::create_dir_all(out_dir.join("include")).map_err(|e| e.to_string())?;

    if let Some(arm) = &options.arm {
        for f in arm_fmus(&root, &target, options.debug, arm)? {
            write_fmu(&out_dir, &f, &description_of(&f.library)?)?;
        }
        return Ok(());
    }

    cargo_build(&root, &target, options.debug, &["-p", "mfosc", "-p", "planar2r-arm", "-p", "planar3rpr-plant"])?;
    let header = c_header(&root)?;
    fs::write(out_dir.join("include/mfosc_fmi2_exports.h"), header).map_err(|e| e.to_string())?;
    let mut fmus = planar2r_fmus(&lib_dir);
    for arm in robots::default_arms(&root) {
        fmus.extend(arm_fmus(&root, &target, options.debug, &arm)?);
    }
    fmus.push(parallel_controller_fmu(&root, &target, options.debug)?);

    let mut stale = Vec::new();
    let mut descriptions = Vec::new();
    for f in &fmus {
        let xml = description_of(&f.library)?;
        let checked_in = root.join("modelDescription").join(format!("{}.xml", f.identifier));
        let current = fs::read_to_string(&checked_in).unwrap_or_default();
        if current != xml {
            if options.update {
                fs::write(&checked_in, &xml).map_err(|e| e.to_string())?;
                println!("updated {}", checked_in.display());
            } else {
                stale.push(checked_in.display().to_string());
                continue;
            }
        }
        write_fmu(&out_dir, f, &xml)?;
        descriptions.push(xml);
    }
    if !stale.is_empty() {
        return Err(format!(
            "the checked-in model description differs from the one generated from the variables: {}\n\
             review the change and run `cargo run -p fmu-build -- --update`",
            stale.join(", ")
        ));
    }
    // The 2R controller, then its plant, come first.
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

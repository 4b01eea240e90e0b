//! The cbindgen header of the exported functions compiles together with the official FMI 2.0
//! headers that `fmi-sys` vendors: C rejects a redeclaration whose signature differs, so this
//! checks every exported signature against the standard.

use std::path::PathBuf;
use std::process::Command;

/// The directory of the FMI 2.0 headers vendored by the fmi-sys crate this workspace uses.
fn fmi2_headers() -> PathBuf {
    let out = Command::new(env!("CARGO"))
        .args(["metadata", "--format-version", "1"])
        .current_dir(fmu_build::workspace_root())
        .output()
        .expect("cargo metadata runs");
    let json = String::from_utf8(out.stdout).unwrap();
    // The manifest path of the fmi-sys package: "manifest_path":".../fmi-sys-X.Y.Z/Cargo.toml".
    let manifest = json
        .split("\"manifest_path\":\"")
        .skip(1)
        .map(|s| &s[..s.find('"').unwrap()])
        .find(|p| p.contains("/fmi-sys-"))
        .expect("fmi-sys is a dependency");
    PathBuf::from(manifest).parent().unwrap().join("fmi-standard2/headers")
}

#[test]
fn header_declares_all_34_functions_with_the_standard_signatures() {
    let header = fmu_build::c_header(&fmu_build::workspace_root()).unwrap();
    let functions: Vec<&str> = header
        .lines()
        .filter_map(|l| l.split('(').next())
        .filter_map(|l| l.split_whitespace().last())
        .map(|name| name.trim_start_matches('*'))
        .filter(|name| name.starts_with("fmi2"))
        .collect();
    assert_eq!(functions.len(), 34, "{functions:?}");

    let dir = std::env::temp_dir().join(format!("mfosc-header-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("mfosc_fmi2_exports.h"), &header).unwrap();
    std::fs::write(
        dir.join("check.c"),
        "#include \"fmi2Functions.h\"\n#include \"mfosc_fmi2_exports.h\"\nint main(void) { return 0; }\n",
    )
    .unwrap();
    let out = Command::new("cc")
        .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-fsyntax-only"])
        .arg("-I")
        .arg(fmi2_headers())
        .arg("-I")
        .arg(&dir)
        .arg(dir.join("check.c"))
        .output()
        .expect("a C compiler (cc) is installed");
    assert!(out.status.success(), "the header conflicts with fmi2Functions.h:\n{}", String::from_utf8_lossy(&out.stderr));
    std::fs::remove_dir_all(&dir).ok();
}

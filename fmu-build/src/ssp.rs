//! `target/fmu/Planar2RLoop.ssp`: the closed loop of `scripts/cosim.py` as an SSP 1.0 package,
//! so that an SSP tool (FMPy's `fmpy.ssp`, libcosim's SSP loader) runs it without a script.
//!
//! The archive holds
//! - `SystemStructure.ssd`: the components `controller` (MfoscPlanar2R) and `plant`
//!   (Planar2RArm), their connectors, the connections, and a DefaultExperiment of
//!   [`STOP_TIME`] s. SSP 1.0 has no attribute for a step size, so [`STEP`] goes in the Open
//!   Simulation Platform annotation that libcosim reads (`osp:FixedStepAlgorithm`);
//! - `resources/<modelIdentifier>.fmu`: the two FMUs as fmu-build has just written them;
//! - `resources/controller.ssv`: the controller's parameter set, bound to the controller.
//!
//! Names, causalities and types come from the model description each FMU binary reports about
//! itself (generated from its variable table; the plant crate cannot be linked beside `mfosc`,
//! both export the FMI functions). The connections are every plant output that has the name
//! of a controller input (y, tau_g, f), and the controller's `tau_opt` into the plant's inputs
//! (its torque `tau`, its only inputs). Each component declares a connector for each connected
//! input and for every output.
//!
//! The reference `r` is a controller input without a connection, held at the end-effector's
//! start position. SSP 1.0 has no start values on connectors; a parameter binding is how it
//! sets "start values of other variables" of an FMU, inputs included (`ParameterBinding` in
//! SystemStructureDescription.xsd), so `r` is in the parameter set with `sample_time`. It is
//! not a connector: FMPy's SSP loop sets every input connector before each step from its
//! connection (0 without one), which would overwrite the parameter set's value.

use mfosc::kinematics::{Kinematics, Planar2R};
use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, Event};
use quick_xml::{Reader, Writer, XmlVersion};
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The package's file name in the FMU directory.
pub const FILE_NAME: &str = "Planar2RLoop.ssp";
/// Communication step of the DefaultExperiment, and the controller's `sample_time` (s).
pub const STEP: f64 = 0.01;
/// Stop time of the DefaultExperiment (s).
pub const STOP_TIME: f64 = 20.0;
/// Where the controller's parameter set sits in the archive.
const PARAMETER_SET: &str = "resources/controller.ssv";

const NS_SSD: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
const NS_SSC: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";
const NS_SSV: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";
const NS_OSP: &str = "http://opensimulationplatform.com/SSP/OSPAnnotations";

/// A scalar variable as a model description declares it.
#[derive(Debug)]
struct Variable {
    name: String,
    vr: u32,
    causality: String,
    /// The type element: Real, Integer, Boolean, Enumeration or String.
    ty: String,
    start: Option<String>,
}

/// One component of the system: its instance name, model identifier and variables.
struct Component {
    name: &'static str,
    identifier: String,
    variables: Vec<Variable>,
}

impl Component {
    /// Reads the model identifier and the variables from a model description.
    fn new(name: &'static str, description: &str) -> Result<Self, String> {
        let err = |e: &dyn std::fmt::Display| format!("SSP: model description of {name}: {e}");
        let attr = |e: &BytesStart, key: &str| -> Result<Option<String>, String> {
            match e.try_get_attribute(key).map_err(|x| err(&x))? {
                Some(a) => Ok(Some(a.normalized_value(XmlVersion::Explicit1_0).map_err(|x| err(&x))?.into_owned())),
                None => Ok(None),
            }
        };
        let (mut identifier, mut variables, mut open) = (None, Vec::new(), None::<Variable>);
        let mut reader = Reader::from_str(description);
        loop {
            match reader.read_event().map_err(|x| err(&x))? {
                Event::Start(e) | Event::Empty(e) => match e.name().as_ref() {
                    "CoSimulation" => identifier = attr(&e, "modelIdentifier")?,
                    "ScalarVariable" => {
                        let get = |key| attr(&e, key)?.ok_or_else(|| err(&format!("a ScalarVariable without {key}")));
                        let vr = get("valueReference")?.parse().map_err(|x| err(&x))?;
                        let causality = attr(&e, "causality")?.unwrap_or_else(|| "local".into());
                        open = Some(Variable { name: get("name")?, vr, causality, ty: String::new(), start: None });
                    }
                    ty @ ("Real" | "Integer" | "Boolean" | "Enumeration" | "String") => {
                        if let Some(v) = open.as_mut() {
                            v.ty = ty.to_owned();
                            v.start = attr(&e, "start")?;
                        }
                    }
                    _ => {}
                },
                Event::End(e) if e.name().as_ref() == "ScalarVariable" => variables.extend(open.take()),
                Event::Eof => break,
                _ => {}
            }
        }
        let identifier = identifier.ok_or_else(|| err(&"no CoSimulation modelIdentifier"))?;
        Ok(Component { name, identifier, variables })
    }

    fn source(&self) -> String {
        format!("resources/{}.fmu", self.identifier)
    }

    fn named(&self, name: &str) -> Result<&Variable, String> {
        self.variables.iter().find(|v| v.name == name).ok_or_else(|| format!("SSP: {} has no variable {name}", self.name))
    }

    fn with_vr(&self, vr: u32) -> Result<&Variable, String> {
        self.variables.iter().find(|v| v.vr == vr).ok_or_else(|| format!("SSP: {} has no value reference {vr}", self.name))
    }

    /// The variables of a block of the controller's variable table (`mfosc::variables`).
    fn block(&self, b: mfosc_fmi2::Block) -> Result<Vec<&Variable>, String> {
        (0..b.len).map(|k| self.with_vr(b.at(k))).collect()
    }

    fn start(&self, name: &str) -> Result<f64, String> {
        let v = self.named(name)?;
        v.start.as_deref().and_then(|s| s.parse().ok()).ok_or_else(|| format!("SSP: {name} has no Real start value"))
    }

    fn with_causality<'a>(&'a self, causality: &'a str) -> impl Iterator<Item = &'a Variable> + 'a {
        self.variables.iter().filter(move |v| v.causality == causality)
    }
}

/// A connection: start element and connector, end element and connector.
struct Connection {
    start: (&'static str, String),
    end: (&'static str, String),
}

/// The closed loop: the two components, their connections and the controller's parameters.
struct System {
    controller: Component,
    plant: Component,
    connections: Vec<Connection>,
    parameters: Vec<(String, f64)>,
}

impl System {
    fn new(controller: Component, plant: Component) -> Result<Self, String> {
        let connections = connections(&controller, &plant)?;
        let parameters = parameters(&controller, &plant)?;
        let system = System { controller, plant, connections, parameters };
        system.check()?;
        Ok(system)
    }

    fn is_connected(&self, c: &Component, v: &Variable) -> bool {
        self.connections.iter().any(|k| k.end.0 == c.name && k.end.1 == v.name)
    }

    /// The variables of `c` that get a connector: its connected inputs and all its outputs.
    fn connectors<'a>(&'a self, c: &'a Component) -> impl Iterator<Item = &'a Variable> + 'a {
        c.variables.iter().filter(move |v| v.causality == "output" || (v.causality == "input" && self.is_connected(c, v)))
    }

    /// Refuses a controller input that is neither connected nor in the parameter set (it would
    /// silently stay at its start value), a parameter that is not a Real, and a connector type
    /// other than Real, Integer, Boolean (libcosim refuses Enumeration connectors).
    fn check(&self) -> Result<(), String> {
        let c = &self.controller;
        let set = |v: &Variable| self.parameters.iter().any(|(name, _)| *name == v.name);
        if let Some(v) = c.with_causality("input").find(|v| !self.is_connected(c, v) && !set(v)) {
            return Err(format!("SSP: controller input {} is neither connected nor in the parameter set", v.name));
        }
        if let Some(v) = c.variables.iter().find(|v| set(v) && v.ty != "Real") {
            return Err(format!("SSP: parameter {} is a {}, not a Real", v.name, v.ty));
        }
        let mut connectors = self.connectors(c).chain(self.connectors(&self.plant));
        match connectors.find(|v| !matches!(v.ty.as_str(), "Real" | "Integer" | "Boolean")) {
            Some(v) => Err(format!("SSP: connector {} would be an {}", v.name, v.ty)),
            None => Ok(()),
        }
    }
}

/// Every plant output into the controller input of the same name (y, tau_g, f), and the
/// controller's `tau_opt` into the plant's inputs, element by element.
fn connections(controller: &Component, plant: &Component) -> Result<Vec<Connection>, String> {
    let mut out = Vec::new();
    for v in plant.with_causality("output") {
        if controller.with_causality("input").any(|u| u.name == v.name && u.ty == v.ty) {
            out.push(Connection { start: (plant.name, v.name.clone()), end: (controller.name, v.name.clone()) });
        }
    }
    let torque = controller.block(mfosc::variables::PLANAR2R.tau_opt)?;
    let driven: Vec<_> = plant.with_causality("input").collect();
    if driven.len() != torque.len() {
        return Err(format!("SSP: the plant has {} inputs for the {} elements of tau_opt", driven.len(), torque.len()));
    }
    for (v, sink) in torque.iter().zip(driven) {
        out.push(Connection { start: (controller.name, v.name.clone()), end: (plant.name, sink.name.clone()) });
    }
    Ok(out)
}

/// The controller's parameter set: `sample_time` = [`STEP`], and the reference `r` at the
/// end-effector's start position, by the controller's kinematics of the arm (the plant's
/// forward kinematics, the same expression) from the plant's start values of `link_length`
/// and `q_start`, velocity and acceleration zero.
fn parameters(controller: &Component, plant: &Component) -> Result<Vec<(String, f64)>, String> {
    let arm = Planar2R::new(plant.start("link_length[1]")?, plant.start("link_length[2]")?);
    let mut x0 = [0.0; 2];
    arm.forward(&[plant.start("q_start[1]")?, plant.start("q_start[2]")?], &mut x0);
    let reference = [x0[0], x0[1], 0.0, 0.0, 0.0, 0.0];
    let mut out: Vec<_> =
        controller.block(mfosc::variables::PLANAR2R.sample_time)?.iter().map(|v| (v.name.clone(), STEP)).collect();
    let r = controller.block(mfosc::variables::PLANAR2R.r)?;
    out.extend(r.iter().zip(reference).map(|(v, x)| (v.name.clone(), x)));
    Ok(out)
}

/// A small indented event writer.
struct Xml(Writer<Vec<u8>>);

impl Xml {
    fn new() -> Self {
        let mut x = Xml(Writer::new_with_indent(Vec::new(), b' ', 2));
        x.emit(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)));
        x
    }

    fn emit(&mut self, e: Event) {
        self.0.write_event(e).expect("writing to a Vec cannot fail");
    }

    fn element(name: &str, attributes: &[(&str, &str)]) -> BytesStart<'static> {
        let mut e = BytesStart::new(name.to_owned());
        e.extend_attributes(attributes.iter().copied());
        e
    }

    fn open(&mut self, name: &str, attributes: &[(&str, &str)]) {
        self.emit(Event::Start(Self::element(name, attributes)));
    }

    fn empty(&mut self, name: &str, attributes: &[(&str, &str)]) {
        self.emit(Event::Empty(Self::element(name, attributes)));
    }

    fn close(&mut self, name: &str) {
        self.emit(Event::End(BytesEnd::new(name.to_owned())));
    }

    fn finish(self) -> String {
        String::from_utf8(self.0.into_inner()).expect("quick-xml writes UTF-8")
    }
}

/// Shortest decimal text that reads back as the same f64.
fn real(x: f64) -> String {
    format!("{x:?}")
}

/// `SystemStructure.ssd`.
fn system_structure(system: &System) -> String {
    let mut x = Xml::new();
    let root = [
        ("xmlns:ssd", NS_SSD),
        ("xmlns:ssc", NS_SSC),
        ("xmlns:osp", NS_OSP),
        ("version", "1.0"),
        ("name", "Planar2RLoop"),
        ("generationTool", "mfosc fmu-build"),
    ];
    x.open("ssd:SystemStructureDescription", &root);
    let description = "MfoscPlanar2R controlling Planar2RArm, the reference held at the start position";
    x.open("ssd:System", &[("name", "Planar2RLoop"), ("description", description)]);
    x.open("ssd:Elements", &[]);
    for c in [&system.controller, &system.plant] {
        x.open("ssd:Component", &[("name", c.name), ("source", &c.source()), ("implementation", "CoSimulation")]);
        x.open("ssd:Connectors", &[]);
        for v in system.connectors(c) {
            x.open("ssd:Connector", &[("name", &v.name), ("kind", &v.causality)]);
            x.empty(&format!("ssc:{}", v.ty), &[]);
            x.close("ssd:Connector");
        }
        x.close("ssd:Connectors");
        if c.name == system.controller.name {
            x.open("ssd:ParameterBindings", &[]);
            x.empty("ssd:ParameterBinding", &[("source", PARAMETER_SET)]);
            x.close("ssd:ParameterBindings");
        }
        x.close("ssd:Component");
    }
    x.close("ssd:Elements");
    x.open("ssd:Connections", &[]);
    for k in &system.connections {
        let attributes =
            [("startElement", k.start.0), ("startConnector", &k.start.1), ("endElement", k.end.0), ("endConnector", &k.end.1)];
        x.empty("ssd:Connection", &attributes);
    }
    x.close("ssd:Connections");
    x.close("ssd:System");
    x.open("ssd:DefaultExperiment", &[("startTime", "0.0"), ("stopTime", &real(STOP_TIME))]);
    x.open("ssd:Annotations", &[]);
    x.open("ssc:Annotation", &[("type", "com.opensimulationplatform")]);
    x.open("osp:Algorithm", &[]);
    x.empty("osp:FixedStepAlgorithm", &[("baseStepSize", &real(STEP))]);
    for name in ["osp:Algorithm", "ssc:Annotation", "ssd:Annotations", "ssd:DefaultExperiment", "ssd:SystemStructureDescription"]
    {
        x.close(name);
    }
    x.finish()
}

/// The controller's parameter set (`resources/controller.ssv`).
fn parameter_set(system: &System) -> String {
    let mut x = Xml::new();
    x.open("ssv:ParameterSet", &[("xmlns:ssv", NS_SSV), ("version", "1.0"), ("name", "closed_loop")]);
    x.open("ssv:Parameters", &[]);
    for (name, value) in &system.parameters {
        x.open("ssv:Parameter", &[("name", name)]);
        x.empty("ssv:Real", &[("value", &real(*value))]);
        x.close("ssv:Parameter");
    }
    x.close("ssv:Parameters");
    x.close("ssv:ParameterSet");
    x.finish()
}

/// Writes `<fmu_dir>/Planar2RLoop.ssp` around the two FMUs already in `fmu_dir`, named by the
/// model descriptions `controller` and `plant` (the XML their binaries report); returns its path.
pub fn write(fmu_dir: &Path, controller: &str, plant: &str) -> Result<PathBuf, String> {
    use zip::write::SimpleFileOptions;
    let system = System::new(Component::new("controller", controller)?, Component::new("plant", plant)?)?;
    let path = fmu_dir.join(FILE_NAME);
    let file = fs::File::create(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let deflated = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    // An FMU is a zip archive already: stored as it is.
    let stored = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    let mut add = |name: &str, bytes: &[u8], options| -> Result<(), String> {
        zip.start_file(name, options).map_err(|e| e.to_string())?;
        zip.write_all(bytes).map_err(|e| e.to_string())
    };
    add("SystemStructure.ssd", system_structure(&system).as_bytes(), deflated)?;
    add(PARAMETER_SET, parameter_set(&system).as_bytes(), deflated)?;
    for c in [&system.controller, &system.plant] {
        let fmu = fmu_dir.join(format!("{}.fmu", c.identifier));
        add(&c.source(), &fs::read(&fmu).map_err(|e| format!("{}: {e}", fmu.display()))?, stored)?;
    }
    zip.finish().map_err(|e| e.to_string())?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn system() -> System {
        let root = fmu_build::workspace_root().join("modelDescription");
        let read = |id: &str| fs::read_to_string(root.join(format!("{id}.xml"))).unwrap();
        let controller = Component::new("controller", &read("MfoscPlanar2R")).unwrap();
        System::new(controller, Component::new("plant", &read("Planar2RArm")).unwrap()).unwrap()
    }

    #[test]
    fn connections_close_the_loop() {
        let system = system();
        let names: Vec<String> =
            system.connections.iter().map(|k| format!("{}.{} -> {}.{}", k.start.0, k.start.1, k.end.0, k.end.1)).collect();
        let mut expected: Vec<String> = ["y[1]", "y[2]", "y[3]", "y[4]", "y[5]", "y[6]", "tau_g[1]", "tau_g[2]", "f[1]", "f[2]"]
            .iter()
            .map(|v| format!("plant.{v} -> controller.{v}"))
            .collect();
        expected.extend(["controller.tau_opt[1] -> plant.tau[1]".to_owned(), "controller.tau_opt[2] -> plant.tau[2]".to_owned()]);
        assert_eq!(names, expected);
        assert!(system.connectors(&system.controller).all(|v| !v.name.starts_with("r[")));
    }

    #[test]
    fn reference_is_the_start_position() {
        let system = system();
        let value = |name: &str| system.parameters.iter().find(|(n, _)| n == name).map(|(_, v)| *v).unwrap();
        assert_eq!(value("sample_time"), STEP);
        // Unit links at q_start = (0.7, 1.5).
        assert!((value("r[1]") - (0.7f64.cos() + 2.2f64.cos())).abs() < 1e-15);
        assert!((value("r[2]") - (0.7f64.sin() + 2.2f64.sin())).abs() < 1e-15);
        assert!((3..=6).all(|k| value(&format!("r[{k}]")) == 0.0));
        assert!(parameter_set(&system).contains(&format!("<ssv:Real value=\"{:?}\"/>", value("r[1]"))));
    }
}

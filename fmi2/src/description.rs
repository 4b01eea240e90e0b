//! `modelDescription.xml`, generated from a model's [`ModelInfo`] and [`VariableTable`].
//!
//! Written with quick-xml's event writer, element by element in the order of the FMI 2.0
//! schema (fmiModelDescription.xsd): CoSimulation, UnitDefinitions, TypeDefinitions,
//! LogCategories, DefaultExperiment, ModelVariables, ModelStructure.

use crate::variables::{Causality, Initial, Type, VariableTable, UNITS};
use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, Event};
use quick_xml::Writer;

/// Log categories every model declares; models add their own after these.
pub const STANDARD_LOG_CATEGORIES: &[(&str, &str)] = &[
    ("logEvents", "Lifecycle: instantiation, initialization, mode changes, termination"),
    ("logStatusWarning", "Messages sent with status fmi2Warning"),
    ("logStatusDiscard", "Messages sent with status fmi2Discard"),
    ("logStatusError", "Messages sent with status fmi2Error"),
    ("logStatusFatal", "Messages sent with status fmi2Fatal"),
    ("logAll", "Everything, including per-step debug messages"),
];

/// Start, stop and step of the `<DefaultExperiment>`.
#[derive(Clone, Copy, Debug)]
pub struct DefaultExperiment {
    pub start_time: f64,
    pub stop_time: f64,
    pub step_size: f64,
}

/// The model-level facts of the model description.
#[derive(Debug)]
pub struct ModelInfo {
    pub model_name: &'static str,
    pub model_identifier: &'static str,
    pub description: &'static str,
    pub version: &'static str,
    /// Model-specific log categories, after [`STANDARD_LOG_CATEGORIES`].
    pub log_categories: &'static [(&'static str, &'static str)],
    /// The categories that loggingOn at fmi2Instantiate leaves off (per-sample messages):
    /// fmi2SetDebugLogging turns them on by name or with logAll.
    pub verbose_log_categories: &'static [&'static str],
    pub default_experiment: DefaultExperiment,
    /// The outputs that may depend directly on inputs at the same communication point, with
    /// those inputs (ModelStructure `dependencies`); every other output depends on none.
    /// A model whose feedthrough is a parameter declares the most it can have and says at run
    /// time whether it has it ([`crate::Model::direct_feedthrough`]).
    /// By name (`name[k]` of an array: all of its elements), so that the facts hold for any
    /// size of the arrays.
    pub feedthrough: &'static [(&'static str, &'static [&'static str])],
    pub enum_types: &'static [&'static crate::variables::EnumType],
}

impl ModelInfo {
    /// All log categories of the model: the standard ones, then the model's own.
    pub fn all_log_categories(&self) -> impl Iterator<Item = &(&'static str, &'static str)> {
        STANDARD_LOG_CATEGORIES.iter().chain(self.log_categories.iter())
    }

    /// The GUID: a hash of everything the binary and the description must agree on (model
    /// identifier, version, variables with their value references and types), so that a
    /// description from another build of the variables is refused at instantiation.
    pub fn guid(&self, table: &VariableTable) -> String {
        let mut canon = format!("{}|{}|", self.model_identifier, self.version);
        for s in &table.scalars {
            canon.push_str(&format!("{}:{}:{:?}:{:?}:{:?};", s.name, s.vr, s.decl.causality, s.decl.variability, s.kind()));
        }
        let a = fnv1a64(canon.as_bytes(), FNV_OFFSET);
        let b = fnv1a64(canon.as_bytes(), 0x8422_2325_cbf2_9ce4);
        format!(
            "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
            (a >> 32) as u32,
            (a >> 16) as u16,
            a as u16,
            (b >> 48) as u16,
            b & 0xffff_ffff_ffff
        )
    }
}

/// The standard FNV-1a 64-bit offset basis.
pub(crate) const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;

/// 64-bit FNV-1a from a given offset basis (the standard one is `FNV_OFFSET`).
pub(crate) fn fnv1a64(bytes: &[u8], offset: u64) -> u64 {
    bytes.iter().fold(offset, |h, b| (h ^ u64::from(*b)).wrapping_mul(0x0100_0000_01b3))
}

/// Shortest decimal text that reads back as the same f64.
fn real_str(x: f64) -> String {
    format!("{x:?}")
}

/// The 1-based indices of the inputs the output at index `i` depends on, space-separated
/// (empty: none).
fn output_dependencies(info: &ModelInfo, table: &VariableTable, i: usize) -> String {
    let output = table.scalars[i - 1].decl.name;
    let Some((_, inputs)) = info.feedthrough.iter().find(|(out, _)| *out == output) else {
        return String::new();
    };
    let mut indices: Vec<usize> =
        table.scalars.iter().enumerate().filter(|(_, s)| inputs.contains(&s.decl.name)).map(|(p, _)| p + 1).collect();
    indices.sort_unstable();
    indices.iter().map(|i| i.to_string()).collect::<Vec<_>>().join(" ")
}

/// Generate the full `modelDescription.xml` text.
pub fn model_description(info: &ModelInfo, table: &VariableTable) -> String {
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    let mut emit = |e: Event| w.write_event(e).expect("writing to a Vec cannot fail");
    emit(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)));

    let guid = info.guid(table);
    let mut root = BytesStart::new("fmiModelDescription");
    root.push_attribute(("fmiVersion", "2.0"));
    root.push_attribute(("modelName", info.model_name));
    root.push_attribute(("guid", guid.as_str()));
    root.push_attribute(("description", info.description));
    root.push_attribute(("version", info.version));
    root.push_attribute(("generationTool", "mfosc fmu-build"));
    root.push_attribute(("variableNamingConvention", "structured"));
    root.push_attribute(("numberOfEventIndicators", "0"));
    emit(Event::Start(root));

    let mut cs = BytesStart::new("CoSimulation");
    for (k, v) in [
        ("modelIdentifier", info.model_identifier),
        ("needsExecutionTool", "false"),
        ("canHandleVariableCommunicationStepSize", "true"),
        ("canInterpolateInputs", "false"),
        ("maxOutputDerivativeOrder", "0"),
        ("canRunAsynchronuously", "false"),
        ("canBeInstantiatedOnlyOncePerProcess", "false"),
        ("canNotUseMemoryManagementFunctions", "true"),
        ("canGetAndSetFMUstate", "true"),
        ("canSerializeFMUstate", "true"),
        ("providesDirectionalDerivative", "false"),
    ] {
        cs.push_attribute((k, v));
    }
    emit(Event::Empty(cs));

    // Units actually used, in the order of UNITS.
    let used: Vec<&(&str, [i32; 4])> = UNITS
        .iter()
        .filter(|(u, _)| table.declarations.iter().any(|d| matches!(d.ty, Type::Real { unit: Some(x), .. } if x == *u)))
        .collect();
    if !used.is_empty() {
        emit(Event::Start(BytesStart::new("UnitDefinitions")));
        for (name, [kg, m, s, rad]) in used {
            let mut u = BytesStart::new("Unit");
            u.push_attribute(("name", *name));
            emit(Event::Start(u));
            let mut base = BytesStart::new("BaseUnit");
            for (k, e) in [("kg", kg), ("m", m), ("s", s), ("rad", rad)] {
                if *e != 0 {
                    base.push_attribute((k, e.to_string().as_str()));
                }
            }
            emit(Event::Empty(base));
            emit(Event::End(BytesEnd::new("Unit")));
        }
        emit(Event::End(BytesEnd::new("UnitDefinitions")));
    }

    if !info.enum_types.is_empty() {
        emit(Event::Start(BytesStart::new("TypeDefinitions")));
        for ty in info.enum_types {
            let mut st = BytesStart::new("SimpleType");
            st.push_attribute(("name", ty.name));
            st.push_attribute(("description", ty.description));
            emit(Event::Start(st));
            emit(Event::Start(BytesStart::new("Enumeration")));
            for (name, value, description) in ty.items {
                let mut item = BytesStart::new("Item");
                item.push_attribute(("name", *name));
                item.push_attribute(("value", value.to_string().as_str()));
                item.push_attribute(("description", *description));
                emit(Event::Empty(item));
            }
            emit(Event::End(BytesEnd::new("Enumeration")));
            emit(Event::End(BytesEnd::new("SimpleType")));
        }
        emit(Event::End(BytesEnd::new("TypeDefinitions")));
    }

    emit(Event::Start(BytesStart::new("LogCategories")));
    for (name, description) in info.all_log_categories() {
        let mut c = BytesStart::new("Category");
        c.push_attribute(("name", *name));
        c.push_attribute(("description", *description));
        emit(Event::Empty(c));
    }
    emit(Event::End(BytesEnd::new("LogCategories")));

    let de = info.default_experiment;
    let mut exp = BytesStart::new("DefaultExperiment");
    exp.push_attribute(("startTime", real_str(de.start_time).as_str()));
    exp.push_attribute(("stopTime", real_str(de.stop_time).as_str()));
    exp.push_attribute(("stepSize", real_str(de.step_size).as_str()));
    emit(Event::Empty(exp));

    emit(Event::Start(BytesStart::new("ModelVariables")));
    for (pos, s) in table.scalars.iter().enumerate() {
        emit(Event::Comment(quick_xml::events::BytesText::new(&format!(" index {} ", pos + 1))));
        let d = &s.decl;
        let mut sv = BytesStart::new("ScalarVariable");
        sv.push_attribute(("name", s.name.as_str()));
        sv.push_attribute(("valueReference", s.vr.to_string().as_str()));
        sv.push_attribute(("description", d.description.as_ref()));
        sv.push_attribute(("causality", d.causality.name()));
        sv.push_attribute(("variability", d.variability.name()));
        match d.initial() {
            Some(Initial::Exact) if d.causality != Causality::Parameter => sv.push_attribute(("initial", "exact")),
            Some(Initial::Calculated) => sv.push_attribute(("initial", "calculated")),
            Some(Initial::Approx) => sv.push_attribute(("initial", "approx")),
            _ => {}
        }
        emit(Event::Start(sv));
        let el = match d.ty {
            Type::Real { min, max, unit, .. } => {
                let mut e = BytesStart::new("Real");
                if let Some(u) = unit {
                    e.push_attribute(("unit", u));
                }
                if let Some(x) = s.start_real() {
                    e.push_attribute(("start", real_str(x).as_str()));
                }
                if let Some(m) = min {
                    e.push_attribute(("min", real_str(m).as_str()));
                }
                if let Some(m) = max {
                    e.push_attribute(("max", real_str(m).as_str()));
                }
                e
            }
            Type::Integer { min, max, .. } => {
                let mut e = BytesStart::new("Integer");
                if let Some(x) = s.start_integer() {
                    e.push_attribute(("start", x.to_string().as_str()));
                }
                if let Some(m) = min {
                    e.push_attribute(("min", m.to_string().as_str()));
                }
                if let Some(m) = max {
                    e.push_attribute(("max", m.to_string().as_str()));
                }
                e
            }
            Type::Enumeration { ty, start } => {
                let mut e = BytesStart::new("Enumeration");
                e.push_attribute(("declaredType", ty.name));
                if let Some(x) = start {
                    e.push_attribute(("start", x.to_string().as_str()));
                }
                e
            }
            Type::Boolean { .. } => {
                let mut e = BytesStart::new("Boolean");
                if let Some(x) = s.start_boolean() {
                    e.push_attribute(("start", if x { "true" } else { "false" }));
                }
                e
            }
        };
        emit(Event::Empty(el));
        emit(Event::End(BytesEnd::new("ScalarVariable")));
    }
    emit(Event::End(BytesEnd::new("ModelVariables")));

    emit(Event::Start(BytesStart::new("ModelStructure")));
    let outputs = table.indices_of(Causality::Output);
    if !outputs.is_empty() {
        emit(Event::Start(BytesStart::new("Outputs")));
        for &i in &outputs {
            let mut u = BytesStart::new("Unknown");
            u.push_attribute(("index", i.to_string().as_str()));
            u.push_attribute(("dependencies", output_dependencies(info, table, i).as_str()));
            emit(Event::Empty(u));
        }
        emit(Event::End(BytesEnd::new("Outputs")));
    }
    let initial_unknowns: Vec<usize> = table
        .scalars
        .iter()
        .enumerate()
        .filter(|(_, s)| {
            matches!(s.decl.causality, Causality::Output | Causality::CalculatedParameter)
                && matches!(s.decl.initial(), Some(Initial::Approx | Initial::Calculated))
        })
        .map(|(i, _)| i + 1)
        .collect();
    if !initial_unknowns.is_empty() {
        emit(Event::Start(BytesStart::new("InitialUnknowns")));
        for i in initial_unknowns {
            let mut u = BytesStart::new("Unknown");
            u.push_attribute(("index", i.to_string().as_str()));
            emit(Event::Empty(u));
        }
        emit(Event::End(BytesEnd::new("InitialUnknowns")));
    }
    emit(Event::End(BytesEnd::new("ModelStructure")));
    emit(Event::End(BytesEnd::new("fmiModelDescription")));
    let mut text = String::from_utf8(w.into_inner()).expect("the writer emits UTF-8");
    text.push('\n');
    text
}

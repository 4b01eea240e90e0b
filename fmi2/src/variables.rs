//! Variables: the one source of truth for names, value references, causality, variability,
//! type, start, unit and description. The model description, the value store and the
//! argument checks of fmi2Get*/fmi2Set* are all derived from a model's [`VariableTable`].

use serde::{Deserialize, Serialize};
use std::borrow::Cow;

/// A block of `len` consecutive value references starting at `vr`: `name[1..len]` in the
/// structured naming convention, or a scalar when `len == 1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Block {
    pub vr: u32,
    pub len: usize,
}

impl Block {
    pub const fn scalar(vr: u32) -> Self {
        Block { vr, len: 1 }
    }
    pub const fn array(vr: u32, len: usize) -> Self {
        Block { vr, len }
    }
    /// The block of `len` value references from `*vr` (a scalar when `len == 1`), moving `*vr`
    /// past it: a layout's blocks in declaration order, dense from 0.
    pub const fn next(vr: &mut u32, len: usize) -> Self {
        let b = if len == 1 { Block::scalar(*vr) } else { Block::array(*vr, len) };
        *vr += len as u32;
        b
    }
    /// The value reference of element `k` (0-based).
    pub const fn at(&self, k: usize) -> u32 {
        self.vr + k as u32
    }
    /// Whether `vr` is one of the block's value references.
    pub fn holds(&self, vr: u32) -> bool {
        (self.vr..self.vr + self.len as u32).contains(&vr)
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
    Independent,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

impl Causality {
    /// The attribute value in the model description.
    pub fn name(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
            Causality::Independent => "independent",
        }
    }
}

impl Variability {
    /// The attribute value in the model description.
    pub fn name(self) -> &'static str {
        match self {
            Variability::Constant => "constant",
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

/// An enumeration type of the model description (`<TypeDefinitions>`).
#[derive(Debug)]
pub struct EnumType {
    pub name: &'static str,
    pub description: &'static str,
    /// (name, value, description)
    pub items: &'static [(&'static str, i32, &'static str)],
}

impl EnumType {
    pub fn contains(&self, value: i32) -> bool {
        self.items.iter().any(|(_, v, _)| *v == value)
    }
    pub fn name_of(&self, value: i32) -> Option<&'static str> {
        self.items.iter().find(|(_, v, _)| *v == value).map(|(n, _, _)| *n)
    }
}

/// The storage class of a variable's value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Real,
    Integer,
    Boolean,
}

/// Type and start value of a variable declaration; arrays share one start value or list one
/// per element. Start vectors are borrowed from a static table or built for a robot
/// (`Cow::Owned`, e.g. one excitation amplitude per joint).
#[derive(Clone, Debug)]
pub enum Type {
    Real { start: Option<Cow<'static, [f64]>>, min: Option<f64>, max: Option<f64>, unit: Option<&'static str> },
    Integer { start: Option<Cow<'static, [i32]>>, min: Option<i32>, max: Option<i32> },
    Enumeration { ty: &'static EnumType, start: Option<i32> },
    Boolean { start: Option<Cow<'static, [bool]>> },
}

impl Type {
    pub fn kind(&self) -> Kind {
        match self {
            Type::Real { .. } => Kind::Real,
            Type::Integer { .. } | Type::Enumeration { .. } => Kind::Integer,
            Type::Boolean { .. } => Kind::Boolean,
        }
    }
}

/// One declaration in a model's variable list: a scalar or an array block.
#[derive(Clone, Debug)]
pub struct Declaration {
    pub name: &'static str,
    pub block: Block,
    pub ty: Type,
    pub causality: Causality,
    pub variability: Variability,
    /// Fixed text, or built for a robot (naming its joints).
    pub description: Cow<'static, str>,
}

impl Declaration {
    /// The `initial` attribute implied by causality and variability (FMI 2.0, table 2.2.7).
    pub fn initial(&self) -> Option<Initial> {
        match (self.causality, self.variability) {
            (Causality::Parameter, _) => Some(Initial::Exact),
            (Causality::Input, _) | (Causality::Independent, _) => None,
            (_, Variability::Constant) => None,
            (Causality::Output, _) | (Causality::Local, _) | (Causality::CalculatedParameter, _) => {
                if self.has_start() {
                    Some(Initial::Exact)
                } else {
                    Some(Initial::Calculated)
                }
            }
        }
    }

    fn has_start(&self) -> bool {
        match &self.ty {
            Type::Real { start, .. } => start.is_some(),
            Type::Integer { start, .. } => start.is_some(),
            Type::Enumeration { start, .. } => start.is_some(),
            Type::Boolean { start } => start.is_some(),
        }
    }
}

/// One scalar variable: element `index` of a declaration.
#[derive(Clone, Debug)]
pub struct ScalarVariable {
    pub name: String,
    pub vr: u32,
    pub decl: Declaration,
    pub index: usize,
}

impl ScalarVariable {
    pub fn kind(&self) -> Kind {
        self.decl.ty.kind()
    }
    pub fn start_real(&self) -> Option<f64> {
        match &self.decl.ty {
            Type::Real { start: Some(s), .. } => Some(element(s, self.index)),
            _ => None,
        }
    }
    pub fn start_integer(&self) -> Option<i32> {
        match &self.decl.ty {
            Type::Integer { start: Some(s), .. } => Some(element(s, self.index)),
            Type::Enumeration { start, .. } => *start,
            _ => None,
        }
    }
    pub fn start_boolean(&self) -> Option<bool> {
        match &self.decl.ty {
            Type::Boolean { start: Some(s) } => Some(element(s, self.index)),
            _ => None,
        }
    }
}

fn element<T: Copy>(s: &[T], k: usize) -> T {
    if s.len() == 1 {
        s[0]
    } else {
        s[k]
    }
}

/// Why a variable table is malformed.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum TableError {
    #[error("value reference {vr} is used twice ({a} and {b})")]
    DuplicateVr { vr: u32, a: String, b: String },
    #[error("value references must be dense from 0: {0} is missing")]
    Gap(u32),
    #[error("variable {0}: start vector has {1} elements for an array of {2}")]
    StartLength(String, usize, usize),
    #[error("variable {0}: start value {1} outside [min, max]")]
    StartRange(String, String),
    #[error("variable {0}: {1}")]
    Combination(String, &'static str),
}

/// The expanded, checked variable list of one model, indexed by value reference.
#[derive(Debug)]
pub struct VariableTable {
    pub declarations: Vec<Declaration>,
    /// Scalars in declaration order (the order of `<ModelVariables>`); `vr == position`.
    pub scalars: Vec<ScalarVariable>,
}

impl VariableTable {
    /// Expand and check the declarations. Value references must cover 0..N exactly once.
    pub fn new(declarations: &[Declaration]) -> Result<Self, TableError> {
        let mut scalars: Vec<ScalarVariable> = Vec::new();
        for d in declarations {
            check_declaration(d)?;
            for k in 0..d.block.len {
                let name = if d.block.len == 1 { d.name.to_string() } else { format!("{}[{}]", d.name, k + 1) };
                scalars.push(ScalarVariable { name, vr: d.block.at(k), decl: d.clone(), index: k });
            }
        }
        let mut by_vr: Vec<Option<usize>> = vec![None; scalars.len()];
        for (pos, s) in scalars.iter().enumerate() {
            let slot = by_vr.get_mut(s.vr as usize).ok_or(TableError::Gap(scalars.len() as u32))?;
            if let Some(other) = *slot {
                return Err(TableError::DuplicateVr { vr: s.vr, a: scalars[other].name.clone(), b: s.name.clone() });
            }
            *slot = Some(pos);
        }
        if let Some(missing) = by_vr.iter().position(|p| p.is_none()) {
            return Err(TableError::Gap(missing as u32));
        }
        // Keep <ModelVariables> in value-reference order so that vr == position - 1.
        scalars.sort_by_key(|s| s.vr);
        Ok(VariableTable { declarations: declarations.to_vec(), scalars })
    }

    pub fn get(&self, vr: u32) -> Option<&ScalarVariable> {
        self.scalars.get(vr as usize)
    }

    pub fn len(&self) -> usize {
        self.scalars.len()
    }

    pub fn is_empty(&self) -> bool {
        self.scalars.is_empty()
    }

    /// 1-based indices (into `<ModelVariables>`) of the variables with the given causality.
    pub fn indices_of(&self, causality: Causality) -> Vec<usize> {
        self.scalars.iter().enumerate().filter(|(_, s)| s.decl.causality == causality).map(|(i, _)| i + 1).collect()
    }

    /// The start values of every variable, as a fresh value store.
    pub fn start_values(&self) -> Values {
        let n = self.scalars.len();
        let mut v = Values { real: vec![0.0; n], integer: vec![0; n], boolean: vec![false; n] };
        for s in &self.scalars {
            let i = s.vr as usize;
            match s.kind() {
                Kind::Real => v.real[i] = s.start_real().unwrap_or(0.0),
                Kind::Integer => v.integer[i] = s.start_integer().unwrap_or(0),
                Kind::Boolean => v.boolean[i] = s.start_boolean().unwrap_or(false),
            }
        }
        v
    }
}

fn check_declaration(d: &Declaration) -> Result<(), TableError> {
    let name = || d.name.to_string();
    use Causality as C;
    use Variability as V;
    match (d.causality, d.variability) {
        (C::Parameter, V::Fixed | V::Tunable) | (C::CalculatedParameter, V::Fixed | V::Tunable) => {}
        (C::Parameter | C::CalculatedParameter, _) => {
            return Err(TableError::Combination(name(), "parameters are fixed or tunable"))
        }
        (C::Input | C::Output, V::Fixed | V::Tunable) => {
            return Err(TableError::Combination(name(), "inputs and outputs are constant, discrete or continuous"))
        }
        (C::Input, V::Constant) => return Err(TableError::Combination(name(), "an input cannot be constant")),
        _ => {}
    }
    if matches!(d.causality, C::Parameter | C::Input) && !d.has_start() {
        return Err(TableError::Combination(name(), "parameters and inputs need a start value"));
    }
    if matches!(d.ty, Type::Real { .. }) && d.variability == V::Continuous && d.causality == C::Parameter {
        return Err(TableError::Combination(name(), "a parameter cannot be continuous"));
    }
    if !matches!(d.ty, Type::Real { .. }) && d.variability == V::Continuous {
        return Err(TableError::Combination(name(), "only Real variables can be continuous"));
    }
    let check_len = |len: usize| {
        if len == 1 || len == d.block.len {
            Ok(())
        } else {
            Err(TableError::StartLength(name(), len, d.block.len))
        }
    };
    match &d.ty {
        &Type::Real { ref start, min, max, .. } => {
            if let Some(s) = start {
                check_len(s.len())?;
                for x in s.iter() {
                    if min.is_some_and(|m| *x < m) || max.is_some_and(|m| *x > m) || !x.is_finite() {
                        return Err(TableError::StartRange(name(), x.to_string()));
                    }
                }
            }
        }
        &Type::Integer { ref start, min, max } => {
            if let Some(s) = start {
                check_len(s.len())?;
                for x in s.iter() {
                    if min.is_some_and(|m| *x < m) || max.is_some_and(|m| *x > m) {
                        return Err(TableError::StartRange(name(), x.to_string()));
                    }
                }
            }
        }
        &Type::Enumeration { ty, start } => {
            if let Some(s) = start {
                if !ty.contains(s) {
                    return Err(TableError::StartRange(name(), s.to_string()));
                }
            }
        }
        Type::Boolean { start } => {
            if let Some(s) = start {
                check_len(s.len())?;
            }
        }
    }
    Ok(())
}

/// A model's variable table, built on first use and freed when the library is unloaded: a
/// `static` table would stay allocated after `dlclose`, a leak at every load of the library.
pub struct TableCell {
    table: std::sync::atomic::AtomicPtr<VariableTable>,
}

impl TableCell {
    pub const fn new() -> Self {
        TableCell { table: std::sync::atomic::AtomicPtr::new(std::ptr::null_mut()) }
    }

    /// The table of `declarations`, built by the first caller.
    pub fn get(&'static self, declarations: impl FnOnce() -> Cow<'static, [Declaration]>) -> &'static VariableTable {
        use std::sync::atomic::Ordering::{AcqRel, Acquire};
        let current = self.table.load(Acquire);
        if !current.is_null() {
            // SAFETY: a table set below is freed only by `release`, after its last use.
            return unsafe { &*current };
        }
        let built = Box::into_raw(Box::new(VariableTable::new(&declarations()).expect("the model's variable table is valid")));
        match self.table.compare_exchange(std::ptr::null_mut(), built, AcqRel, Acquire) {
            // SAFETY: as above, for the table just published.
            Ok(_) => unsafe { &*built },
            Err(other) => {
                // SAFETY: `built` was never shared; another caller's table won the race.
                drop(unsafe { Box::from_raw(built) });
                unsafe { &*other }
            }
        }
    }

    /// Free the table.
    ///
    /// # Safety
    /// No reference from [`TableCell::get`] may be used afterwards: call it only when the
    /// library is unloaded with no instance left (`fmi2_functions.rs`).
    pub unsafe fn release(&self) {
        let table = self.table.swap(std::ptr::null_mut(), std::sync::atomic::Ordering::AcqRel);
        if !table.is_null() {
            // SAFETY: the pointer came from Box::into_raw in `get` and is taken out once.
            drop(unsafe { Box::from_raw(table) });
        }
    }
}

impl Default for TableCell {
    fn default() -> Self {
        Self::new()
    }
}

/// The value store of one instance: every variable's current value, indexed by value
/// reference (a slot is used only by the variable's own kind).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Values {
    pub real: Vec<f64>,
    pub integer: Vec<i32>,
    pub boolean: Vec<bool>,
}

impl Values {
    /// The values of a Real block.
    pub fn real(&self, b: Block) -> &[f64] {
        &self.real[b.vr as usize..b.vr as usize + b.len]
    }
    pub fn real_mut(&mut self, b: Block) -> &mut [f64] {
        &mut self.real[b.vr as usize..b.vr as usize + b.len]
    }
    /// The value of a scalar Real.
    pub fn r(&self, b: Block) -> f64 {
        self.real[b.vr as usize]
    }
    pub fn set_r(&mut self, b: Block, x: f64) {
        self.real[b.vr as usize] = x;
    }
    pub fn i(&self, b: Block) -> i32 {
        self.integer[b.vr as usize]
    }
    pub fn set_i(&mut self, b: Block, x: i32) {
        self.integer[b.vr as usize] = x;
    }
    pub fn b(&self, b: Block) -> bool {
        self.boolean[b.vr as usize]
    }
    pub fn set_b(&mut self, b: Block, x: bool) {
        self.boolean[b.vr as usize] = x;
    }
    /// Two-element Real block as an array.
    pub fn real2(&self, b: Block) -> [f64; 2] {
        let s = self.real(b);
        [s[0], s[1]]
    }
}

/// Units used by the models, with their SI base-unit exponents (kg, m, s, rad) for
/// `<UnitDefinitions>`.
pub const UNITS: &[(&str, [i32; 4])] = &[
    ("s", [0, 0, 1, 0]),
    ("m", [0, 1, 0, 0]),
    ("m/s", [0, 1, -1, 0]),
    ("m/s2", [0, 1, -2, 0]),
    ("kg", [1, 0, 0, 0]),
    ("kg.m2", [1, 2, 0, 0]),
    ("rad", [0, 0, 0, 1]),
    ("rad/s", [0, 0, -1, 1]),
    ("rad/s2", [0, 0, -2, 1]),
    ("N", [1, 1, -2, 0]),
    ("N/m", [1, 0, -2, 0]),
    ("N.s/m", [1, 0, -1, 0]),
    ("N.m", [1, 2, -2, 0]),
    ("N.m.s/rad", [1, 2, -1, -1]),
    ("N.m/s", [1, 2, -3, 0]),
    ("J", [1, 2, -2, 0]),
];

#[cfg(test)]
mod tests {
    use super::*;

    const A: Block = Block::array(0, 2);
    const B: Block = Block::scalar(2);

    fn decl(name: &'static str, block: Block, causality: Causality, variability: Variability, ty: Type) -> Declaration {
        Declaration { name, block, ty, causality, variability, description: Cow::Borrowed("") }
    }

    #[test]
    fn expands_arrays_and_start_values() {
        let t = VariableTable::new(&[
            decl(
                "a",
                A,
                Causality::Parameter,
                Variability::Fixed,
                Type::Real { start: Some(Cow::Borrowed(&[1.0, 2.0])), min: None, max: None, unit: None },
            ),
            decl("b", B, Causality::Output, Variability::Discrete, Type::Integer { start: None, min: None, max: None }),
        ])
        .unwrap();
        assert_eq!(t.len(), 3);
        assert_eq!(t.get(1).unwrap().name, "a[2]");
        assert_eq!(t.get(2).unwrap().decl.initial(), Some(Initial::Calculated));
        let v = t.start_values();
        assert_eq!(v.real(A), &[1.0, 2.0]);
        assert_eq!(t.indices_of(Causality::Output), vec![3]);
    }

    #[test]
    fn rejects_duplicates_gaps_and_bad_combinations() {
        let real = Type::Real { start: Some(Cow::Borrowed(&[0.0])), min: None, max: None, unit: None };
        let dup = VariableTable::new(&[
            decl("a", A, Causality::Input, Variability::Continuous, real.clone()),
            decl("b", Block::scalar(1), Causality::Input, Variability::Continuous, real.clone()),
        ]);
        assert!(matches!(dup, Err(TableError::DuplicateVr { vr: 1, .. })));
        let gap = VariableTable::new(&[decl("b", Block::scalar(1), Causality::Input, Variability::Continuous, real.clone())]);
        assert!(matches!(gap, Err(TableError::Gap(_))));
        let bad = VariableTable::new(&[decl("p", Block::scalar(0), Causality::Parameter, Variability::Continuous, real.clone())]);
        assert!(matches!(bad, Err(TableError::Combination(..))));
        let range = VariableTable::new(&[decl(
            "p",
            Block::scalar(0),
            Causality::Parameter,
            Variability::Fixed,
            Type::Real { start: Some(Cow::Borrowed(&[-1.0])), min: Some(0.0), max: None, unit: None },
        )]);
        assert!(matches!(range, Err(TableError::StartRange(..))));
    }
}

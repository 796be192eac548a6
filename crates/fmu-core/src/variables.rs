//! The variable table: the one description of a model's interface. It drives get/set checks in
//! the instance and the generated modelDescription.xml alike.

/// Value reference, as the C ABI passes it (`fmi2ValueReference` is `unsigned int`).
pub type ValueReference = u32;

/// A variable's type: every scalar type of FMI 3.0 (FMI 2.0 has `Float64` as Real, `Int32` as
/// Integer, `Boolean` and `String`; a variable of another type is left out of its description and
/// refused by its functions).
///
/// Numbers and Booleans live in the model's value array of `f64` slots, one per value reference:
/// `Float32` and the integers up to 32 bits as the `f64` of the same value (exact), `Boolean` as
/// 0.0 / 1.0, and `Int64` / `UInt64` as their 64 bits (`slot::int64`, `slot::uint64`), since an
/// `f64` holds integers exactly only up to 2^53. `String` and `Binary` values are bytes, held in
/// the model's byte values (`Model::bytes`) at the same index; a String's bytes are UTF-8 without
/// a NUL. The discriminants are part of the GUID: new types are appended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Type {
    /// IEEE double (FMI 2.0 Real).
    Float64 = 0,
    /// 32-bit signed integer (FMI 2.0 Integer).
    Int32 = 1,
    /// Boolean.
    Boolean = 2,
    /// IEEE single.
    Float32 = 3,
    /// 8-bit signed integer.
    Int8 = 4,
    /// 8-bit unsigned integer.
    UInt8 = 5,
    /// 16-bit signed integer.
    Int16 = 6,
    /// 16-bit unsigned integer.
    UInt16 = 7,
    /// 32-bit unsigned integer.
    UInt32 = 8,
    /// 64-bit signed integer.
    Int64 = 9,
    /// 64-bit unsigned integer.
    UInt64 = 10,
    /// UTF-8 text.
    String = 11,
    /// Bytes.
    Binary = 12,
}

impl Type {
    /// Every type, in discriminant order.
    pub const ALL: [Type; 13] = [
        Type::Float64,
        Type::Int32,
        Type::Boolean,
        Type::Float32,
        Type::Int8,
        Type::UInt8,
        Type::Int16,
        Type::UInt16,
        Type::UInt32,
        Type::Int64,
        Type::UInt64,
        Type::String,
        Type::Binary,
    ];

    /// A floating-point type: its values may be non-finite, which a set refuses.
    pub const fn is_float(self) -> bool {
        matches!(self, Type::Float64 | Type::Float32)
    }

    /// Held as bytes (`Model::bytes`), not in the value array.
    pub const fn is_bytes(self) -> bool {
        matches!(self, Type::String | Type::Binary)
    }

    /// FMI 2.0 has a type for it (Real, Integer, Boolean, String).
    pub const fn in_fmi2(self) -> bool {
        matches!(self, Type::Float64 | Type::Int32 | Type::Boolean | Type::String)
    }

    /// The element name of FMI 3.0 (`<Float64>`, `<UInt8>`, ...).
    pub const fn fmi3_name(self) -> &'static str {
        match self {
            Type::Float64 => "Float64",
            Type::Int32 => "Int32",
            Type::Boolean => "Boolean",
            Type::Float32 => "Float32",
            Type::Int8 => "Int8",
            Type::UInt8 => "UInt8",
            Type::Int16 => "Int16",
            Type::UInt16 => "UInt16",
            Type::UInt32 => "UInt32",
            Type::Int64 => "Int64",
            Type::UInt64 => "UInt64",
            Type::String => "String",
            Type::Binary => "Binary",
        }
    }

    /// The range of an integer type up to 32 bits, which its slot must lie in.
    const fn integer_range(self) -> Option<(f64, f64)> {
        match self {
            Type::Int8 => Some((i8::MIN as f64, i8::MAX as f64)),
            Type::UInt8 => Some((0.0, u8::MAX as f64)),
            Type::Int16 => Some((i16::MIN as f64, i16::MAX as f64)),
            Type::UInt16 => Some((0.0, u16::MAX as f64)),
            Type::Int32 => Some((i32::MIN as f64, i32::MAX as f64)),
            Type::UInt32 => Some((0.0, u32::MAX as f64)),
            _ => None,
        }
    }

    /// The number a slot of this type holds, as an `f64` (64-bit integers rounded), for
    /// comparisons with a declared range and for messages.
    pub fn number(self, slot: f64) -> f64 {
        match self {
            Type::Int64 => slot::int64(slot) as f64,
            Type::UInt64 => slot::uint64(slot) as f64,
            _ => slot,
        }
    }

    /// What a slot of this type must hold and `x` does not, if it does not (an FMU state's
    /// values are checked with it).
    pub fn refuses(self, x: f64) -> Option<&'static str> {
        match self {
            Type::Boolean if x != 0.0 && x != 1.0 => Some("0 or 1 (a Boolean)"),
            Type::Float32 if x.is_finite() && x as f32 as f64 != x => Some("a Float32"),
            _ => match self.integer_range() {
                Some((lo, hi)) if !(x == x.trunc() && lo <= x && x <= hi) => Some("an integer of its type's range"),
                _ => None,
            },
        }
    }
}

/// The slot encoding of 64-bit integers: their bits, so that every value is exact.
pub mod slot {
    /// The Int64 a slot holds.
    pub const fn int64(slot: f64) -> i64 {
        slot.to_bits() as i64
    }

    /// The slot that holds `x`.
    pub const fn from_int64(x: i64) -> f64 {
        f64::from_bits(x as u64)
    }

    /// The UInt64 a slot holds.
    pub const fn uint64(slot: f64) -> u64 {
        slot.to_bits()
    }

    /// The slot that holds `x`.
    pub const fn from_uint64(x: u64) -> f64 {
        f64::from_bits(x)
    }
}

/// The `causality` attribute: the variable's role towards the importer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    /// Set by the importer before initialization ends (or while stepping, if tunable).
    Parameter,
    /// Computed by the model from parameters during initialization.
    CalculatedParameter,
    /// Set by the importer from outside.
    Input,
    /// Computed by the model for the outside.
    Output,
    /// Internal, readable for inspection.
    Local,
}

/// The `variability` attribute: when the value may change.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    /// Never.
    Constant,
    /// Not after initialization.
    Fixed,
    /// Only between steps or events, by the importer.
    Tunable,
    /// Only at events.
    Discrete,
    /// At any time (floats only).
    Continuous,
}

/// The `initial` attribute: how the start value is meant.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Initial {
    /// The start value is the initial value.
    Exact,
    /// The start value is a guess for an iteration.
    Approx,
    /// The model computes the initial value.
    Calculated,
}

/// Which inputs an output depends on directly (ModelStructure `dependencies`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dependencies {
    /// The attribute is omitted: depends on every known (used for InitialUnknowns).
    All,
    /// An explicit list, possibly empty (no direct feedthrough).
    On(&'static [ValueReference]),
}

/// One variable of a model: everything both descriptions say of it and everything the instance
/// checks, declared once with the constructors and builders below.
#[derive(Clone, Copy, Debug)]
pub struct Variable {
    /// The value reference, also its slot in the value array.
    pub vr: ValueReference,
    /// The unique name.
    pub name: &'static str,
    /// What it is; left out of the descriptions when empty.
    pub description: &'static str,
    /// Its type (`Type`).
    pub ty: Type,
    /// Its causality.
    pub causality: Causality,
    /// Its variability.
    pub variability: Variability,
    /// `None` leaves the attribute out where the standard forbids or defaults it.
    pub initial: Option<Initial>,
    /// Start value as its slot (`Type`): booleans as 0.0 / 1.0, 64-bit integers as their bits.
    pub start: Option<f64>,
    /// The start value of a String (UTF-8, no NUL) or Binary.
    pub start_bytes: Option<&'static [u8]>,
    /// FMI 3.0: the fixed dimensions of an array (empty for a scalar). An array of n elements
    /// holds the slots `vr .. vr + n` in row-major order, so the next variable's value
    /// reference is at least `vr + n`; every element starts at `start`. FMI 2.0 has no arrays:
    /// its description leaves them out. Numbers and Booleans only.
    pub dimensions: &'static [usize],
    /// The unit, one of `ModelInfo::units` (floats).
    pub unit: Option<&'static str>,
    /// The unit an importer shows by default, one of the unit's display units.
    pub display_unit: Option<&'static str>,
    /// The range the model is designed for, exported as `min` / `max` and enforced by the
    /// instance: a settable variable other than an input is not set outside it (fmiDiscard,
    /// as FMI 2.0 §2.2.7 recommends for parameters); an input outside it is set, with a warning.
    pub min: Option<f64>,
    /// The upper bound (see `min`).
    pub max: Option<f64>,
    /// The `nominal` attribute (a Float64's magnitude, for the importer's error control).
    pub nominal: Option<f64>,
    /// Direct dependencies of an output (on inputs) or of a state derivative (on states and
    /// inputs), for ModelStructure.
    pub dependencies: Dependencies,
    /// For a state derivative: the value reference of its state (the `derivative` attribute).
    pub derivative_of: Option<ValueReference>,
    /// Also depends directly on time (an output or a state derivative, for ModelStructure).
    /// FMI 3.0 counts the independent variable among the knowns of `dependencies`; FMI 2.0 has
    /// no variable for time to name.
    pub depends_on_time: bool,
}

impl Variable {
    const fn base(vr: ValueReference, name: &'static str, description: &'static str) -> Self {
        Variable {
            vr,
            name,
            description,
            ty: Type::Float64,
            causality: Causality::Local,
            variability: Variability::Continuous,
            initial: None,
            start: None,
            start_bytes: None,
            dimensions: &[],
            unit: None,
            display_unit: None,
            min: None,
            max: None,
            nominal: None,
            dependencies: Dependencies::On(&[]),
            derivative_of: None,
            depends_on_time: false,
        }
    }

    /// The time derivative of the continuous state `state` (Model Exchange).
    pub const fn derivative(vr: ValueReference, name: &'static str, state: ValueReference, description: &'static str) -> Self {
        Variable { derivative_of: Some(state), ..Self::base(vr, name, description) }
    }

    /// A fixed Real parameter with a start value.
    pub const fn parameter(vr: ValueReference, name: &'static str, start: f64, description: &'static str) -> Self {
        Variable {
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            initial: Some(Initial::Exact),
            start: Some(start),
            ..Self::base(vr, name, description)
        }
    }

    /// A fixed Boolean parameter.
    pub const fn flag(vr: ValueReference, name: &'static str, start: bool, description: &'static str) -> Self {
        Variable {
            ty: Type::Boolean,
            start: Some(if start { 1.0 } else { 0.0 }),
            ..Self::parameter(vr, name, 0.0, description)
        }
    }

    /// A constant: its start value, for ever.
    pub const fn constant(vr: ValueReference, name: &'static str, value: f64, description: &'static str) -> Self {
        Variable { variability: Variability::Constant, initial: Some(Initial::Exact), start: Some(value), ..Self::base(vr, name, description) }
    }

    /// A calculated parameter: computed from parameters during initialization.
    pub const fn calculated(vr: ValueReference, name: &'static str, description: &'static str) -> Self {
        Variable {
            causality: Causality::CalculatedParameter,
            variability: Variability::Fixed,
            initial: Some(Initial::Calculated),
            ..Self::base(vr, name, description)
        }
    }

    /// A continuous Real input; inputs must have a start value in FMI 2.0.
    pub const fn input(vr: ValueReference, name: &'static str, start: f64, description: &'static str) -> Self {
        Variable { causality: Causality::Input, start: Some(start), ..Self::base(vr, name, description) }
    }

    /// An output computed by the model (`initial="calculated"`).
    pub const fn output(vr: ValueReference, name: &'static str, description: &'static str) -> Self {
        Variable {
            causality: Causality::Output,
            initial: Some(Initial::Calculated),
            ..Self::base(vr, name, description)
        }
    }

    /// An output that is a state with a settable initial value (`initial="exact"`).
    pub const fn state_output(vr: ValueReference, name: &'static str, start: f64, description: &'static str) -> Self {
        Variable {
            causality: Causality::Output,
            initial: Some(Initial::Exact),
            start: Some(start),
            ..Self::base(vr, name, description)
        }
    }

    /// Of type `ty` instead of Float64. A type other than a float cannot be continuous: a
    /// continuous variable becomes discrete (parameters keep their variability).
    pub const fn of_type(self, ty: Type) -> Self {
        let variability = match (ty.is_float(), self.variability) {
            (false, Variability::Continuous) => Variability::Discrete,
            (_, v) => v,
        };
        Variable { ty, variability, ..self }
    }

    /// An Int32 (FMI 2.0 Integer) variable instead of a Float64.
    pub const fn int32(self) -> Self {
        self.of_type(Type::Int32)
    }

    /// A Boolean instead of a Float64; its start value is `start != 0`.
    pub const fn boolean(self) -> Self {
        let start = match self.start {
            Some(s) => Some(if s != 0.0 { 1.0 } else { 0.0 }),
            None => None,
        };
        Variable { start, ..self.of_type(Type::Boolean) }
    }

    /// A Float32 instead of a Float64.
    pub const fn float32(self) -> Self {
        self.of_type(Type::Float32)
    }

    /// An Int8 instead of a Float64.
    pub const fn int8(self) -> Self {
        self.of_type(Type::Int8)
    }

    /// A UInt8 instead of a Float64.
    pub const fn uint8(self) -> Self {
        self.of_type(Type::UInt8)
    }

    /// An Int16 instead of a Float64.
    pub const fn int16(self) -> Self {
        self.of_type(Type::Int16)
    }

    /// A UInt16 instead of a Float64.
    pub const fn uint16(self) -> Self {
        self.of_type(Type::UInt16)
    }

    /// A UInt32 instead of a Float64.
    pub const fn uint32(self) -> Self {
        self.of_type(Type::UInt32)
    }

    /// An Int64; a start value given as an `f64` (exact up to 2^53) becomes its slot.
    pub const fn int64(self) -> Self {
        let start = match self.start {
            Some(s) => Some(slot::from_int64(s as i64)),
            None => None,
        };
        Variable { start, ..self.of_type(Type::Int64) }
    }

    /// A UInt64; a start value given as an `f64` (exact up to 2^53) becomes its slot.
    pub const fn uint64(self) -> Self {
        let start = match self.start {
            Some(s) => Some(slot::from_uint64(s as u64)),
            None => None,
        };
        Variable { start, ..self.of_type(Type::UInt64) }
    }

    /// A String, starting as `start` where it has a start value.
    pub const fn string(self, start: &'static str) -> Self {
        let start_bytes = match self.start {
            Some(_) => Some(start.as_bytes()),
            None => None,
        };
        Variable { start: None, start_bytes, ..self.of_type(Type::String) }
    }

    /// A Binary, starting as `start` where it has a start value.
    pub const fn binary(self, start: &'static [u8]) -> Self {
        let start_bytes = match self.start {
            Some(_) => Some(start),
            None => None,
        };
        Variable { start: None, start_bytes, ..self.of_type(Type::Binary) }
    }

    /// An FMI 3.0 array of the fixed `dimensions` (see `dimensions`).
    pub const fn array(self, dimensions: &'static [usize]) -> Self {
        Variable { dimensions, ..self }
    }

    /// The number of elements: 1 for a scalar.
    pub const fn elements(&self) -> usize {
        let mut n = 1;
        let mut i = 0;
        while i < self.dimensions.len() {
            n *= self.dimensions[i];
            i += 1;
        }
        n
    }

    /// Listed in the FMI 2.0 description: of an FMI 2.0 type, and a scalar.
    pub const fn in_fmi2(&self) -> bool {
        self.ty.in_fmi2() && self.dimensions.is_empty()
    }

    /// The inclusive range `[min, max]` (`min`, `max` alone for a half-open one).
    pub const fn range(self, min: f64, max: f64) -> Self {
        Variable { min: Some(min), max: Some(max), ..self }
    }

    /// The lower bound alone.
    pub const fn min(self, min: f64) -> Self {
        Variable { min: Some(min), ..self }
    }

    /// The upper bound alone.
    pub const fn max(self, max: f64) -> Self {
        Variable { max: Some(max), ..self }
    }

    /// The nominal magnitude (floats).
    pub const fn nominal(self, nominal: f64) -> Self {
        Variable { nominal: Some(nominal), ..self }
    }

    /// Why `x` lies outside the declared range, if it does (the message names the variable).
    pub fn out_of_range(&self, slot: f64) -> Option<String> {
        let x = self.ty.number(slot);
        match (self.min, self.max) {
            (Some(lo), Some(hi)) if !(lo <= x && x <= hi) => Some(format!("{} must lie in [{lo:?}, {hi:?}], is {x}", self.name)),
            (Some(0.0), None) if !(x >= 0.0) => Some(format!("{} must not be negative, is {x}", self.name)),
            (Some(lo), None) if !(x >= lo) => Some(format!("{} must be at least {lo:?}, is {x}", self.name)),
            (None, Some(hi)) if !(x <= hi) => Some(format!("{} must be at most {hi:?}, is {x}", self.name)),
            _ => None,
        }
    }

    /// The unit.
    pub const fn unit(self, unit: &'static str) -> Self {
        Variable { unit: Some(unit), ..self }
    }

    /// The display unit.
    pub const fn display(self, display_unit: &'static str) -> Self {
        Variable { display_unit: Some(display_unit), ..self }
    }

    /// A parameter the importer may change between steps (variability `tunable`).
    pub const fn tunable(self) -> Self {
        Variable { variability: Variability::Tunable, ..self }
    }

    /// An output that depends on every known (ModelStructure without `dependencies`).
    pub const fn depends_on_all(self) -> Self {
        Variable { dependencies: Dependencies::All, ..self }
    }

    /// Changes only at events (variability `discrete`).
    pub const fn discrete(self) -> Self {
        Variable { variability: Variability::Discrete, ..self }
    }

    /// Depends directly on these knowns (ModelStructure `dependencies`).
    pub const fn depends_on(self, knowns: &'static [ValueReference]) -> Self {
        Variable { dependencies: Dependencies::On(knowns), ..self }
    }

    /// Depends on time as well as on its `dependencies`.
    pub const fn and_time(self) -> Self {
        Variable { depends_on_time: true, ..self }
    }

    /// Is the value derived by the model from others (calculated parameters, calculated
    /// outputs, locals), so that reading it must wait for a refresh? Inputs, parameters and
    /// outputs with an exact start value (states) hold what was set or integrated.
    pub fn derived(&self) -> bool {
        !matches!(
            (self.causality, self.initial),
            (Causality::Input | Causality::Parameter, _) | (Causality::Output, Some(Initial::Exact))
        )
    }

    /// May the importer write this variable in the given phase? (FMI 2.0 §2.2.7, §4.2.4)
    pub fn settable(&self, phase: SetPhase) -> bool {
        let has_start = (matches!(self.initial, Some(Initial::Exact | Initial::Approx)) && self.variability != Variability::Constant)
            || self.causality == Causality::Input;
        match phase {
            SetPhase::Instantiated => has_start,
            SetPhase::Initialization => has_start,
            SetPhase::Stepping => {
                self.causality == Causality::Input
                    || (self.causality == Causality::Parameter && self.variability == Variability::Tunable)
            }
        }
    }
}

/// What the get and set paths check of a variable, packed into one word so that the checks of
/// a call cost one load per value reference: one bit for its type, and the flags.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Access(u32);

impl Access {
    /// Bits 0..13: the type (`1 << ty as u8`).
    const DERIVED: u32 = 1 << 16;
    const PARAMETER: u32 = 1 << 17;
    const SET_INSTANTIATED: u32 = 1 << 18;
    const SET_INITIALIZATION: u32 = 1 << 19;
    const SET_STEPPING: u32 = 1 << 20;
    const DERIVATIVE: u32 = 1 << 21;
    /// A declared min or max.
    const RANGED: u32 = 1 << 22;

    /// The access of `v`.
    pub fn of(v: &Variable) -> Access {
        let mut bits = Self::type_bit(v.ty);
        for (flag, set) in [
            (Self::DERIVED, v.derived()),
            (Self::PARAMETER, v.causality == Causality::Parameter),
            (Self::DERIVATIVE, v.derivative_of.is_some()),
            (Self::RANGED, v.min.is_some() || v.max.is_some()),
        ] {
            bits |= if set { flag } else { 0 };
        }
        for (phase, flag) in [
            (SetPhase::Instantiated, Self::SET_INSTANTIATED),
            (SetPhase::Initialization, Self::SET_INITIALIZATION),
            (SetPhase::Stepping, Self::SET_STEPPING),
        ] {
            bits |= if v.settable(phase) { flag } else { 0 };
        }
        Access(bits)
    }

    /// No such variable: fails every requirement.
    pub const NONE: Access = Access(0);

    const fn type_bit(ty: Type) -> u32 {
        1 << ty as u8
    }

    fn phase_bit(phase: SetPhase) -> u32 {
        match phase {
            SetPhase::Instantiated => Self::SET_INSTANTIATED,
            SetPhase::Initialization => Self::SET_INITIALIZATION,
            SetPhase::Stepping => Self::SET_STEPPING,
        }
    }
    /// What a variable must have to be read as `ty`.
    pub fn readable(ty: Type) -> Access {
        Access(Self::type_bit(ty))
    }

    /// What a variable must have to be written as `ty` in `phase`.
    pub fn writable(ty: Type, phase: SetPhase) -> Access {
        Access(Self::type_bit(ty) | Self::phase_bit(phase))
    }

    /// Every bit of `required` is set: one test for all the checks of a call.
    pub fn meets(self, required: Access) -> bool {
        self.0 & required.0 == required.0
    }

    /// A state derivative: computed only when asked for.
    pub fn derivative(self) -> bool {
        self.0 & Self::DERIVATIVE != 0
    }

    /// Calculated values (outputs, locals, calculated parameters); a derivative is one too.
    pub const DERIVED_VALUES: Access = Access(Self::DERIVED);
    /// The state derivatives.
    pub const DERIVATIVES: Access = Access(Self::DERIVATIVE);
    /// Both classes of calculated values.
    pub const CALCULATED: Access = Access(Self::DERIVED | Self::DERIVATIVE);

    /// Shares a bit with `other`: a variable of a class that is out of date.
    pub fn overlaps(self, other: Access) -> bool {
        self.0 & other.0 != 0
    }

    /// The bits of both.
    pub fn with(self, other: Access) -> Access {
        Access(self.0 | other.0)
    }

    /// These bits without those of `other`.
    pub fn without(self, other: Access) -> Access {
        Access(self.0 & !other.0)
    }

    /// A parameter: writing it makes the calculated parameters stale.
    pub fn parameter(self) -> bool {
        self.0 & Self::PARAMETER != 0
    }

    /// Has a declared range, which a set must check.
    pub fn ranged(self) -> bool {
        self.0 & Self::RANGED != 0
    }

    /// May be set in `phase`.
    pub fn settable(self, phase: SetPhase) -> bool {
        self.0 & Self::phase_bit(phase) != 0
    }
}

/// The phases that differ in what fmi2Set* / fmi3Set* may write.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SetPhase {
    /// After instantiation, before initialization mode.
    Instantiated,
    /// Initialization mode.
    Initialization,
    /// After initialization: stepping, events, continuous time.
    Stepping,
}

/// A unit of the modelDescription: SI base-unit exponents and the display units offered.
#[derive(Clone, Copy, Debug)]
pub struct Unit {
    /// The unit's name, as variables refer to it.
    pub name: &'static str,
    /// Exponents of kg, m, s, A, K, mol, cd, rad.
    pub base: [i8; 8],
    /// Display units: name and factor (display value = factor × value).
    pub display: &'static [(&'static str, f64)],
}

/// The units the core's own variables use (FMI 3.0's `time`), listed after a model's own.
pub const CORE_UNITS: &[Unit] = &[Unit { name: "s", base: [0, 0, 1, 0, 0, 0, 0, 0], display: &[] }];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_64_bit_integer_survives_its_slot() {
        for x in [i64::MIN, -1, 0, 1, (1 << 53) + 1, i64::MAX] {
            assert_eq!(slot::int64(slot::from_int64(x)), x);
        }
        for x in [0, 1, (1 << 53) + 1, u64::MAX] {
            assert_eq!(slot::uint64(slot::from_uint64(x)), x);
        }
        // A start value declared as a number becomes the slot of that integer.
        let v = Variable::input(1, "n", -3.0, "").int64();
        assert_eq!(slot::int64(v.start.unwrap()), -3);
        assert_eq!(v.variability, Variability::Discrete);
    }

    #[test]
    fn a_slot_outside_its_type_is_refused() {
        assert!(Type::UInt8.refuses(256.0).is_some());
        assert!(Type::UInt8.refuses(255.0).is_none());
        assert!(Type::Int8.refuses(-128.5).is_some());
        assert!(Type::Int32.refuses(f64::NAN).is_some());
        assert!(Type::Float32.refuses(0.1).is_some());
        assert!(Type::Float32.refuses(0.1f32 as f64).is_none());
        assert!(Type::Float32.refuses(f64::INFINITY).is_none());
        assert!(Type::Boolean.refuses(0.5).is_some());
        // Any bits are an Int64.
        assert!(Type::Int64.refuses(f64::NAN).is_none());
    }

    #[test]
    fn each_type_has_its_own_access_bit() {
        let all: Vec<Access> = Type::ALL.iter().map(|&ty| Access::of(&Variable::output(1, "y", "").of_type(ty))).collect();
        for (i, a) in all.iter().enumerate() {
            for (j, &ty) in Type::ALL.iter().enumerate() {
                assert_eq!(a.meets(Access::readable(ty)), i == j, "{:?} read as {ty:?}", Type::ALL[i]);
            }
        }
    }

    #[test]
    fn an_array_counts_its_elements() {
        let m = Variable::input(4, "m", 0.0, "").array(&[2, 3]);
        assert_eq!(m.elements(), 6);
        assert!(!m.in_fmi2());
        assert_eq!(Variable::input(4, "x", 0.0, "").elements(), 1);
    }
}

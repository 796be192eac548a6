//! The variable table: the one description of a model's interface. It drives get/set checks in
//! the instance and the generated modelDescription.xml alike.

/// Value reference, as the C ABI passes it (`fmi2ValueReference` is `unsigned int`).
pub type ValueReference = u32;

/// A variable's type. Every value is held in the model's value array as an `f64`, which holds
/// each of these exactly: FMI 2.0 `Real` and FMI 3.0 `Float64`, FMI 2.0 `Integer` and FMI 3.0
/// `Int32`, `Boolean` as 0.0 / 1.0.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Type {
    Float64,
    Int32,
    Boolean,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Initial {
    Exact,
    Approx,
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

#[derive(Clone, Copy, Debug)]
pub struct Variable {
    pub vr: ValueReference,
    pub name: &'static str,
    pub description: &'static str,
    pub ty: Type,
    pub causality: Causality,
    pub variability: Variability,
    /// `None` leaves the attribute out where the standard forbids or defaults it.
    pub initial: Option<Initial>,
    /// Start value; booleans are stored as 0.0 / 1.0 like every value of an instance.
    pub start: Option<f64>,
    pub unit: Option<&'static str>,
    pub display_unit: Option<&'static str>,
    /// The range the model is designed for, exported as `min` / `max` and enforced by the
    /// instance: a settable variable other than an input is not set outside it (fmiDiscard,
    /// as FMI 2.0 §2.2.7 recommends for parameters); an input outside it is set, with a warning.
    pub min: Option<f64>,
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

    /// An Int32 (FMI 2.0 Integer) variable instead of a Float64.
    pub const fn int32(self) -> Self {
        Variable { ty: Type::Int32, ..self }
    }

    /// A Boolean instead of a Float64; its start value is `start != 0`.
    pub const fn boolean(self) -> Self {
        Variable { ty: Type::Boolean, ..self }
    }

    /// The inclusive range `[min, max]` (`min`, `max` alone for a half-open one).
    pub const fn range(self, min: f64, max: f64) -> Self {
        Variable { min: Some(min), max: Some(max), ..self }
    }

    pub const fn min(self, min: f64) -> Self {
        Variable { min: Some(min), ..self }
    }

    pub const fn max(self, max: f64) -> Self {
        Variable { max: Some(max), ..self }
    }

    pub const fn nominal(self, nominal: f64) -> Self {
        Variable { nominal: Some(nominal), ..self }
    }

    /// Why `x` lies outside the declared range, if it does (the message names the variable).
    pub fn out_of_range(&self, x: f64) -> Option<String> {
        match (self.min, self.max) {
            (Some(lo), Some(hi)) if !(lo <= x && x <= hi) => Some(format!("{} must lie in [{lo:?}, {hi:?}], is {x}", self.name)),
            (Some(0.0), None) if !(x >= 0.0) => Some(format!("{} must not be negative, is {x}", self.name)),
            (Some(lo), None) if !(x >= lo) => Some(format!("{} must be at least {lo:?}, is {x}", self.name)),
            (None, Some(hi)) if !(x <= hi) => Some(format!("{} must be at most {hi:?}, is {x}", self.name)),
            _ => None,
        }
    }

    pub const fn unit(self, unit: &'static str) -> Self {
        Variable { unit: Some(unit), ..self }
    }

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

    pub const fn discrete(self) -> Self {
        Variable { variability: Variability::Discrete, ..self }
    }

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

/// What the get and set paths check of a variable, packed into one byte so that the checks of
/// a call cost one load per value reference.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Access(u16);

impl Access {
    const REAL: u16 = 1 << 0;
    const BOOLEAN: u16 = 1 << 1;
    const DERIVED: u16 = 1 << 2;
    const PARAMETER: u16 = 1 << 3;
    const SET_INSTANTIATED: u16 = 1 << 4;
    const SET_INITIALIZATION: u16 = 1 << 5;
    const SET_STEPPING: u16 = 1 << 6;
    const DERIVATIVE: u16 = 1 << 7;
    const INT32: u16 = 1 << 8;
    /// A declared min or max.
    const RANGED: u16 = 1 << 9;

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

    fn type_bit(ty: Type) -> u16 {
        match ty {
            Type::Float64 => Self::REAL,
            Type::Int32 => Self::INT32,
            Type::Boolean => Self::BOOLEAN,
        }
    }

    fn phase_bit(phase: SetPhase) -> u16 {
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

    pub fn without(self, other: Access) -> Access {
        Access(self.0 & !other.0)
    }

    pub fn parameter(self) -> bool {
        self.0 & Self::PARAMETER != 0
    }

    /// Has a declared range, which a set must check.
    pub fn ranged(self) -> bool {
        self.0 & Self::RANGED != 0
    }

    pub fn settable(self, phase: SetPhase) -> bool {
        self.0 & Self::phase_bit(phase) != 0
    }
}

/// The phases that differ in what fmi2Set* may write.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SetPhase {
    Instantiated,
    Initialization,
    Stepping,
}

/// A unit of the modelDescription: SI base-unit exponents and the display units offered.
#[derive(Clone, Copy, Debug)]
pub struct Unit {
    pub name: &'static str,
    /// Exponents of kg, m, s, A, K, mol, cd, rad.
    pub base: [i8; 8],
    pub display: &'static [(&'static str, f64)],
}

/// The units the core's own variables use (FMI 3.0's `time`), listed after a model's own.
pub const CORE_UNITS: &[Unit] = &[Unit { name: "s", base: [0, 0, 1, 0, 0, 0, 0, 0], display: &[] }];

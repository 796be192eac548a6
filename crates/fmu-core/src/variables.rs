//! The variable table: the one description of a model's interface. It drives get/set checks in
//! the instance and the generated modelDescription.xml alike.

/// Value reference, as the C ABI passes it (`fmi2ValueReference` is `unsigned int`).
pub type ValueReference = u32;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Type {
    Real,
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
            ty: Type::Real,
            causality: Causality::Local,
            variability: Variability::Continuous,
            initial: None,
            start: None,
            unit: None,
            display_unit: None,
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

    pub const fn unit(self, unit: &'static str) -> Self {
        Variable { unit: Some(unit), ..self }
    }

    pub const fn display(self, display_unit: &'static str) -> Self {
        Variable { display_unit: Some(display_unit), ..self }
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
        let has_start = matches!(self.initial, Some(Initial::Exact | Initial::Approx))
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
pub struct Access(u8);

impl Access {
    const REAL: u8 = 1 << 0;
    const BOOLEAN: u8 = 1 << 1;
    const DERIVED: u8 = 1 << 2;
    const PARAMETER: u8 = 1 << 3;
    const SET_INSTANTIATED: u8 = 1 << 4;
    const SET_INITIALIZATION: u8 = 1 << 5;
    const SET_STEPPING: u8 = 1 << 6;
    const DERIVATIVE: u8 = 1 << 7;

    pub fn of(v: &Variable) -> Access {
        let mut bits = match v.ty {
            Type::Real => Self::REAL,
            Type::Boolean => Self::BOOLEAN,
        };
        for (flag, set) in [
            (Self::DERIVED, v.derived()),
            (Self::PARAMETER, v.causality == Causality::Parameter),
            (Self::DERIVATIVE, v.derivative_of.is_some()),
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

    fn type_bit(ty: Type) -> u8 {
        match ty {
            Type::Real => Self::REAL,
            Type::Boolean => Self::BOOLEAN,
        }
    }

    fn phase_bit(phase: SetPhase) -> u8 {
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

const DEG_PER_RAD: f64 = 180.0 / core::f64::consts::PI;

/// Every unit the models use; the description lists the ones a model refers to.
pub const UNITS: &[Unit] = &[
    Unit { name: "rad", base: [0, 0, 0, 0, 0, 0, 0, 1], display: &[("deg", DEG_PER_RAD)] },
    Unit { name: "rad/s", base: [0, 0, -1, 0, 0, 0, 0, 1], display: &[("deg/s", DEG_PER_RAD)] },
    Unit { name: "rad/s2", base: [0, 0, -2, 0, 0, 0, 0, 1], display: &[("deg/s2", DEG_PER_RAD)] },
    Unit { name: "V", base: [1, 2, -3, -1, 0, 0, 0, 0], display: &[] },
    Unit { name: "V/s", base: [1, 2, -4, -1, 0, 0, 0, 0], display: &[] },
    Unit { name: "V2.s", base: [2, 4, -5, -2, 0, 0, 0, 0], display: &[] },
    Unit { name: "V2", base: [2, 4, -6, -2, 0, 0, 0, 0], display: &[] },
    Unit { name: "rad2", base: [0, 0, 0, 0, 0, 0, 0, 2], display: &[] },
    Unit { name: "s", base: [0, 0, 1, 0, 0, 0, 0, 0], display: &[] },
    Unit { name: "rad2.s", base: [0, 0, 1, 0, 0, 0, 0, 2], display: &[] },
    Unit { name: "kg", base: [1, 0, 0, 0, 0, 0, 0, 0], display: &[] },
    Unit { name: "m", base: [0, 1, 0, 0, 0, 0, 0, 0], display: &[] },
    Unit { name: "m/s2", base: [0, 1, -2, 0, 0, 0, 0, 0], display: &[] },
    Unit { name: "kg.m2", base: [1, 2, 0, 0, 0, 0, 0, 0], display: &[] },
    Unit { name: "N.m.s/rad", base: [1, 2, -1, 0, 0, 0, 0, -1], display: &[] },
    Unit { name: "N.m/V", base: [0, 0, 1, 1, 0, 0, 0, 0], display: &[] },
    Unit { name: "Hz", base: [0, 0, -1, 0, 0, 0, 0, 0], display: &[] },
    Unit { name: "1/s", base: [0, 0, -1, 0, 0, 0, 0, 0], display: &[] },
    Unit { name: "1/s2", base: [0, 0, -2, 0, 0, 0, 0, 0], display: &[] },
];

pub fn unit(name: &str) -> Option<&'static Unit> {
    UNITS.iter().find(|u| u.name == name)
}

//! Every variable type through one model: each output is its input. The Reference FMU
//! `Feedthrough`, written from its documented variable list (names, value references, start
//! values; each output depends on its input alone). FMI 3.0 has every type; FMI 2.0 has the
//! Real, Integer, Boolean and String ones, and its description lists only those.
//!
//! Beside the Reference FMU's list: two FMI 3.0 arrays of fixed dimensions, a vector and a
//! 2×2 matrix (row-major), each with its output, at value references 35–48. Left out: its
//! `Enumeration_input` / `Enumeration_output` (33, 34), since fmu-core has no enumeration types.

use fmu_core::model::{CoSimulation, DefaultExperiment, Model, ModelInfo};
use fmu_core::variables::Variable;

const fn input(vr: u32, name: &'static str) -> Variable {
    Variable::input(vr, name, 0.0, "")
}

/// The output at `vr`, which repeats the input at `vr - 1`.
const fn output(vr: u32, name: &'static str, input: &'static [u32]) -> Variable {
    Variable::output(vr, name, "").depends_on(input)
}

pub static INFO: ModelInfo = ModelInfo {
    model_identifier: "Feedthrough",
    description: "A model to test different variable types, causalities, and variabilities",
    variables: &[
        input(1, "Float32_continuous_input").float32(),
        output(2, "Float32_continuous_output", &[1]).float32(),
        input(3, "Float32_discrete_input").float32().discrete(),
        output(4, "Float32_discrete_output", &[3]).float32().discrete(),
        Variable::parameter(5, "Float64_fixed_parameter", 0.0, ""),
        Variable::parameter(6, "Float64_tunable_parameter", 0.0, "").tunable(),
        input(7, "Float64_continuous_input"),
        output(8, "Float64_continuous_output", &[7]),
        input(9, "Float64_discrete_input").discrete(),
        output(10, "Float64_discrete_output", &[9]).discrete(),
        input(11, "Int8_input").int8(),
        output(12, "Int8_output", &[11]).int8(),
        input(13, "UInt8_input").uint8(),
        output(14, "UInt8_output", &[13]).uint8(),
        input(15, "Int16_input").int16(),
        output(16, "Int16_output", &[15]).int16(),
        input(17, "UInt16_input").uint16(),
        output(18, "UInt16_output", &[17]).uint16(),
        input(19, "Int32_input").int32(),
        output(20, "Int32_output", &[19]).int32(),
        input(21, "UInt32_input").uint32(),
        output(22, "UInt32_output", &[21]).uint32(),
        input(23, "Int64_input").int64(),
        output(24, "Int64_output", &[23]).int64(),
        input(25, "UInt64_input").uint64(),
        output(26, "UInt64_output", &[25]).uint64(),
        input(27, "Boolean_input").boolean(),
        output(28, "Boolean_output", &[27]).boolean(),
        input(29, "String_input").string("Set me!"),
        output(30, "String_output", &[29]).string(""),
        input(31, "Binary_input").binary(b"foo"),
        output(32, "Binary_output", &[31]).binary(b""),
        input(35, "Float64_vector_input").array(&[3]),
        output(38, "Float64_vector_output", &[35]).array(&[3]),
        input(41, "Int32_matrix_input").int32().array(&[2, 2]),
        output(45, "Int32_matrix_output", &[41]).int32().array(&[2, 2]),
    ],
    experiment: DefaultExperiment { start_time: 0.0, stop_time: 2.0, step_size: 1e-3 },
    co_simulation: CoSimulation::FromModelExchange { step: 0.1 },
    time: 0,
    ..ModelInfo::DEFAULT
};

/// The inputs and the outputs they drive, by value reference.
const NUMBERS: [(usize, usize); 20] = [(35, 38), (36, 39), (37, 40), (41, 45), (42, 46), (43, 47), (44, 48), (1, 2), (3, 4), (7, 8), (9, 10), (11, 12), (13, 14), (15, 16), (17, 18), (19, 20), (21, 22), (23, 24), (25, 26), (27, 28)];
const BYTES: [(usize, usize); 2] = [(29, 30), (31, 32)];

pub struct Feedthrough {
    values: Vec<f64>,
    bytes: Vec<Vec<u8>>,
}

impl Model for Feedthrough {
    const INFO: &'static ModelInfo = &INFO;

    fn new() -> Self {
        Feedthrough { values: INFO.start_values(), bytes: INFO.start_bytes() }
    }

    fn values(&self) -> &[f64] {
        &self.values
    }

    fn values_mut(&mut self) -> &mut [f64] {
        &mut self.values
    }

    fn bytes(&self) -> &[Vec<u8>] {
        &self.bytes
    }

    fn bytes_mut(&mut self) -> &mut [Vec<u8>] {
        &mut self.bytes
    }

    fn update_outputs(&mut self, _t: f64) {
        // Slots copy every type exactly, the 64-bit integers' bits included.
        for (input, output) in NUMBERS {
            self.values[output] = self.values[input];
        }
        for (input, output) in BYTES {
            let (head, tail) = self.bytes.split_at_mut(output);
            tail[0].clone_from(&head[input]);
        }
    }
}

fmu_core::export_fmus!(Feedthrough);

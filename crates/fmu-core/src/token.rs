//! The FMI 2.0 GUID and the FMI 3.0 instantiationToken of a model, computed at compile time
//! from the model's declared facts (`ModelInfo`): every fact that reaches a modelDescription
//! is hashed, so the token changes exactly when the interface can. The shipped binary holds
//! the token as a constant; nothing is rendered to find it.

use crate::model::{CoSimulation, ModelInfo};
use crate::variables::{Dependencies, Unit, Variable};

/// A token in the GUID's braces format, `{xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}`.
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct Token([u8; 38]);

impl Token {
    /// The token of `info` for FMI `fmi_version` (2 or 3): the two versions' tokens differ, so
    /// that an FMU of one version cannot be instantiated with the other's description.
    pub const fn of(info: &ModelInfo, fmi_version: u8) -> Token {
        let mut h = Hasher::new();
        h = h.bytes(env!("CARGO_PKG_VERSION").as_bytes()).byte(fmi_version);
        h = h.str(info.model_identifier).str(info.description).str(info.documentation);
        h = match info.reference {
            Some(r) => h.byte(1).str(r),
            None => h.byte(0),
        };
        h = h.refs(info.states).refs(info.derivatives).u64(info.event_indicators as u64).byte(info.directional_derivatives as u8);
        h = h.f64(info.experiment.start_time).f64(info.experiment.stop_time).f64(info.experiment.step_size);
        h = match &info.clock {
            Some(c) => h.byte(1).u64(c.vr as u64).str(c.name).str(c.description).u64(c.period as u64).refs(c.clocked),
            None => h.byte(0),
        };
        h = h.byte(info.interfaces.model_exchange as u8).byte(info.interfaces.co_simulation as u8);
        h = match info.co_simulation {
            CoSimulation::Own => h.byte(0),
            CoSimulation::FromModelExchange { step } => h.byte(1).f64(step),
        };
        h = h.u64(info.time as u64).u64(info.first_event_indicator as u64);
        let mut i = 0;
        while i < info.units.len() {
            h = h.unit(&info.units[i]);
            i += 1;
        }
        let mut i = 0;
        while i < info.variables.len() {
            h = h.variable(&info.variables[i]);
            i += 1;
        }
        Token::format(h.0)
    }

    const fn format(hash: u128) -> Token {
        const HEX: &[u8; 16] = b"0123456789abcdef";
        let mut out = [0u8; 38];
        out[0] = b'{';
        out[37] = b'}';
        let (mut digit, mut pos) = (0, 1);
        while digit < 32 {
            if matches!(pos, 9 | 14 | 19 | 24) {
                out[pos] = b'-';
                pos += 1;
            }
            out[pos] = HEX[((hash >> (124 - 4 * digit)) & 0xf) as usize];
            digit += 1;
            pos += 1;
        }
        Token(out)
    }

    /// The token's text, `{xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}`.
    pub const fn as_str(&self) -> &str {
        match core::str::from_utf8(&self.0) {
            Ok(s) => s,
            Err(_) => panic!("a token is ASCII"),
        }
    }
}

impl core::fmt::Debug for Token {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// FNV-1a, 128-bit, over a canonical byte form of the facts: stable, and computable in a const.
/// Every variable-length field is preceded by its length, so that no two different sets of
/// facts give the same bytes.
#[derive(Clone, Copy)]
struct Hasher(u128);

impl Hasher {
    const fn new() -> Hasher {
        Hasher(0x6c62272e07bb014262b821756295c58d)
    }

    const fn byte(self, b: u8) -> Hasher {
        Hasher((self.0 ^ b as u128).wrapping_mul(0x0000000001000000000000000000013B))
    }

    const fn bytes(self, bytes: &[u8]) -> Hasher {
        let mut h = self.u64(bytes.len() as u64);
        let mut i = 0;
        while i < bytes.len() {
            h = h.byte(bytes[i]);
            i += 1;
        }
        h
    }

    const fn u64(self, x: u64) -> Hasher {
        let b = x.to_le_bytes();
        let mut h = self;
        let mut i = 0;
        while i < 8 {
            h = h.byte(b[i]);
            i += 1;
        }
        h
    }

    const fn f64(self, x: f64) -> Hasher {
        self.u64(x.to_bits())
    }

    const fn str(self, s: &str) -> Hasher {
        self.bytes(s.as_bytes())
    }

    const fn opt_str(self, s: Option<&str>) -> Hasher {
        match s {
            Some(s) => self.byte(1).str(s),
            None => self.byte(0),
        }
    }

    const fn refs(self, vrs: &[u32]) -> Hasher {
        let mut h = self.u64(vrs.len() as u64);
        let mut i = 0;
        while i < vrs.len() {
            h = h.u64(vrs[i] as u64);
            i += 1;
        }
        h
    }

    const fn opt_f64(self, x: Option<f64>) -> Hasher {
        match x {
            Some(x) => self.byte(1).f64(x),
            None => self.byte(0),
        }
    }

    const fn unit(self, u: &Unit) -> Hasher {
        let mut h = self.str(u.name);
        let mut i = 0;
        while i < u.base.len() {
            h = h.byte(u.base[i] as u8);
            i += 1;
        }
        let mut i = 0;
        while i < u.display.len() {
            h = h.str(u.display[i].0).f64(u.display[i].1);
            i += 1;
        }
        h
    }

    const fn variable(self, v: &Variable) -> Hasher {
        let mut h = self.u64(v.vr as u64).str(v.name).str(v.description);
        h = h.byte(v.ty as u8).byte(v.causality as u8).byte(v.variability as u8);
        h = match v.initial {
            Some(i) => h.byte(1 + i as u8),
            None => h.byte(0),
        };
        h = h.opt_f64(v.start);
        // Only where there is one, so that the tokens of models without bytes stay as they were.
        if let Some(b) = v.start_bytes {
            h = h.byte(0xb).bytes(b);
        }
        h = h.opt_str(v.unit).opt_str(v.display_unit).opt_f64(v.min).opt_f64(v.max).opt_f64(v.nominal);
        h = match v.dependencies {
            Dependencies::All => h.byte(0),
            Dependencies::On(list) => h.byte(1).refs(list),
        };
        h = match v.derivative_of {
            Some(s) => h.byte(1).u64(s as u64),
            None => h.byte(0),
        };
        h.byte(v.depends_on_time as u8)
    }
}

#[cfg(test)]
mod tests {
    use super::Token;

    #[test]
    fn the_format_is_the_guid_braces_format() {
        let t = Token::format(0x0123456789abcdef_fedcba9876543210);
        assert_eq!(t.as_str(), "{01234567-89ab-cdef-fedc-ba9876543210}");
    }
}

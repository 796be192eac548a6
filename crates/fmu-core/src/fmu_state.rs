//! FMU state: a snapshot of everything an instance needs to continue bit-identically (the
//! interface and the state machine's state, time, stop time, the bounds of fmiSetTime, every
//! value, and each model's hidden state such as its discrete states outside the value array),
//! and its self-describing byte form.
//!
//! Bytes (little-endian): magic "AEROFMUS", format version u32, GUID length u32 + GUID,
//! payload length u64, payload (first the FMI version of the instance that saved it, then its
//! interface), FNV-1a 64 checksum of everything before it. The GUID is the model's FMI 2.0
//! GUID for either version: the FMI version is a field of its own, so that a state of the
//! other version is refused with that reason. Hand-written rather
//! than a serde format: the layout is a dozen fields, and every field is validated on the way in.

use crate::handle::Tagged;
use crate::instance::{Interface, Since, State, TimeFloor, Version};

const MAGIC: &[u8; 8] = b"AEROFMUS";
/// Raised with every change of the layout, so that a state written by another build is refused
/// with that reason instead of being misread.
const VERSION: u32 = 6;

#[derive(Clone, Debug, PartialEq)]
#[repr(C)]
pub struct Snapshot {
    tag: u64,
    pub guid: &'static str,
    pub version: Version,
    pub interface: Interface,
    pub state: State,
    pub time: f64,
    pub stop_time: Option<f64>,
    pub floor: TimeFloor,
    /// FMI 3.0: the sample clock's activation in the Event Mode the state was saved in.
    pub clock_active: bool,
    /// `CoSimulation::FromModelExchange`: the next time event of the integration.
    pub next_time_event: Option<f64>,
    /// The model asked to end the simulation.
    pub terminate_requested: bool,
    pub values: Vec<f64>,
    pub hidden: Vec<f64>,
    /// The model's String and Binary values (`Model::bytes`).
    pub bytes: Vec<Vec<u8>>,
}

// SAFETY: #[repr(C)] with the u64 tag first.
unsafe impl Tagged for Snapshot {
    const TAG: u64 = 0x534E_4150_5348_4F54; // "SNAPSHOT"
}

impl Snapshot {
    pub fn new(guid: &'static str) -> Self {
        Snapshot {
            tag: Self::TAG,
            guid,
            version: Version::Fmi2,
            interface: Interface::CoSimulation,
            state: State::Instantiated,
            time: 0.0,
            stop_time: None,
            floor: TimeFloor::start(0.0),
            clock_active: false,
            next_time_event: None,
            terminate_requested: false,
            values: Vec::new(),
            hidden: Vec::new(),
            bytes: Vec::new(),
        }
    }

    fn payload(&self, out: &mut Vec<u8>) {
        out.push(self.version as u8);
        out.push((self.interface == Interface::ModelExchange) as u8);
        out.push(state_code(self.state));
        out.extend_from_slice(&self.time.to_le_bytes());
        out.push(self.stop_time.is_some() as u8);
        out.extend_from_slice(&self.stop_time.unwrap_or(0.0).to_le_bytes());
        out.extend_from_slice(&self.floor.earliest.to_le_bytes());
        out.push(self.floor.since as u8);
        out.push(self.floor.last_completed.is_some() as u8);
        out.extend_from_slice(&self.floor.last_completed.unwrap_or(0.0).to_le_bytes());
        out.push(self.clock_active as u8);
        out.push(self.next_time_event.is_some() as u8);
        out.extend_from_slice(&self.next_time_event.unwrap_or(0.0).to_le_bytes());
        out.push(self.terminate_requested as u8);
        for list in [&self.values, &self.hidden] {
            out.extend_from_slice(&(list.len() as u32).to_le_bytes());
            for x in list.iter() {
                out.extend_from_slice(&x.to_le_bytes());
            }
        }
        out.extend_from_slice(&(self.bytes.len() as u32).to_le_bytes());
        for b in &self.bytes {
            out.extend_from_slice(&(b.len() as u64).to_le_bytes());
            out.extend_from_slice(b);
        }
    }

    pub fn to_bytes(&self) -> Vec<u8> {
        let mut payload = Vec::new();
        self.payload(&mut payload);
        let mut out = Vec::with_capacity(payload.len() + 80);
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&VERSION.to_le_bytes());
        out.extend_from_slice(&(self.guid.len() as u32).to_le_bytes());
        out.extend_from_slice(self.guid.as_bytes());
        out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        out.extend_from_slice(&payload);
        let sum = fnv1a_64(&out);
        out.extend_from_slice(&sum.to_le_bytes());
        out
    }

    /// Parse bytes made by `to_bytes` for the model with `guid`; anything else is refused with
    /// the reason.
    pub fn from_bytes(bytes: &[u8], guid: &'static str) -> Result<Snapshot, String> {
        if bytes.len() < 8 + 8 {
            return Err(format!("{} bytes are too few for an FMU state", bytes.len()));
        }
        let (body, sum) = bytes.split_at(bytes.len() - 8);
        if fnv1a_64(body).to_le_bytes() != sum {
            return Err("checksum mismatch: the bytes are truncated or corrupted".into());
        }
        let mut r = Reader(body);
        if r.take(8)? != MAGIC {
            return Err("not an FMU state of fmu-core (bad magic)".into());
        }
        let version = r.u32()?;
        if version != VERSION {
            return Err(format!("FMU state format version {version}; this binary reads version {VERSION}"));
        }
        let n = r.u32()? as usize;
        let theirs = r.take(n)?;
        if theirs != guid.as_bytes() {
            return Err(format!("FMU state of another model ({}), this instance is {guid}", String::from_utf8_lossy(theirs)));
        }
        let len = r.u64()? as usize;
        if len != r.0.len() {
            return Err(format!("payload length {len} does not match the {} bytes present", r.0.len()));
        }
        let version = match r.u8()? {
            2 => Version::Fmi2,
            3 => Version::Fmi3,
            _ => return Err("invalid FMI version code".into()),
        };
        let interface = match r.u8()? {
            0 => Interface::CoSimulation,
            1 => Interface::ModelExchange,
            _ => return Err("invalid interface code".into()),
        };
        let state = state_from_code(r.u8()?).filter(|s| s.belongs_to(interface)).ok_or("invalid state code")?;
        let time = r.f64()?;
        let stop_defined = r.u8()?;
        let stop = r.f64()?;
        let earliest = r.f64()?;
        let since = match r.u8()? {
            0 => Since::StartTime,
            1 => Since::CompletedIntegratorStep,
            2 => Since::EnterEventMode,
            _ => return Err("invalid time bound code".into()),
        };
        let completed_defined = r.u8()?;
        let completed = r.f64()?;
        let clock_active = r.u8()?;
        let event_defined = r.u8()?;
        let next_event = r.f64()?;
        let terminate = r.u8()?;
        let values = r.f64s()?;
        let hidden = r.f64s()?;
        let bytes = r.byte_values()?;
        if !r.0.is_empty() || stop_defined > 1 || completed_defined > 1 || clock_active > 1 || event_defined > 1 || terminate > 1 {
            return Err("malformed payload".into());
        }
        // Values may be non-finite: an output overflows for absurd (finite) inputs, and a state
        // saved then must come back as it was. Corruption is the checksum's business.
        if !(time.is_finite() && earliest.is_finite() && completed.is_finite() && next_event.is_finite()) {
            return Err("non-finite time".into());
        }
        let floor = TimeFloor { earliest, since, last_completed: (completed_defined == 1).then_some(completed) };
        Ok(Snapshot { tag: Self::TAG, guid, version, interface, state, time, stop_time: (stop_defined == 1).then_some(stop), floor, clock_active: clock_active == 1, next_time_event: (event_defined == 1).then_some(next_event), terminate_requested: terminate == 1, values, hidden, bytes })
    }
}

struct Reader<'a>(&'a [u8]);

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        if n > self.0.len() {
            return Err("unexpected end of the FMU state bytes".into());
        }
        let (head, tail) = self.0.split_at(n);
        self.0 = tail;
        Ok(head)
    }
    fn u8(&mut self) -> Result<u8, String> {
        Ok(self.take(1)?[0])
    }
    fn u32(&mut self) -> Result<u32, String> {
        Ok(u32::from_le_bytes(self.take(4)?.try_into().unwrap()))
    }
    fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
    fn f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
    fn f64s(&mut self) -> Result<Vec<f64>, String> {
        let n = self.u32()? as usize;
        if n > self.0.len() / 8 {
            return Err("value count exceeds the bytes present".into());
        }
        (0..n).map(|_| self.f64()).collect()
    }
    fn byte_values(&mut self) -> Result<Vec<Vec<u8>>, String> {
        let n = self.u32()? as usize;
        if n > self.0.len() / 8 {
            return Err("byte value count exceeds the bytes present".into());
        }
        (0..n)
            .map(|_| {
                let len = usize::try_from(self.u64()?).map_err(|_| "byte value too long".to_string())?;
                Ok(self.take(len)?.to_vec())
            })
            .collect()
    }
}

fn state_code(s: State) -> u8 {
    (s as u32).trailing_zeros() as u8
}

fn state_from_code(c: u8) -> Option<State> {
    State::ALL.into_iter().find(|s| state_code(*s) == c)
}

fn fnv1a_64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf29ce484222325u64, |h, &b| (h ^ b as u64).wrapping_mul(0x100000001b3))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Snapshot {
        Snapshot { state: State::StepComplete, time: 1.25, stop_time: Some(50.0), values: vec![1.0, -2.5, 3.0], hidden: vec![1e-3], bytes: vec![b"Set me!".to_vec(), vec![], vec![0, 0xff]], ..Snapshot::new("{guid}") }
    }

    #[test]
    fn round_trip() {
        let s = sample();
        assert_eq!(Snapshot::from_bytes(&s.to_bytes(), "{guid}").unwrap(), s);
    }

    #[test]
    fn every_truncation_and_every_flipped_byte_is_refused() {
        let bytes = sample().to_bytes();
        for n in 0..bytes.len() {
            assert!(Snapshot::from_bytes(&bytes[..n], "{guid}").is_err(), "truncated to {n}");
        }
        for i in 0..bytes.len() {
            let mut b = bytes.clone();
            b[i] ^= 0x5a;
            assert!(Snapshot::from_bytes(&b, "{guid}").is_err(), "byte {i} corrupted");
        }
    }

    #[test]
    fn foreign_model_is_refused() {
        let err = Snapshot::from_bytes(&sample().to_bytes(), "{other}").unwrap_err();
        assert!(err.contains("another model"));
    }
}

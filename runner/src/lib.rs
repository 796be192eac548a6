//! aero-fmu-run: the paper's closed loop on the two packaged FMUs, natively. The FMUs are
//! loaded as any FMI 2.0 importer loads them ([`fmu`]: unzip, modelDescription.xml, dlopen, the
//! C ABI) and coupled in the main job's exchange order ([`closed_loop`]), so the results can be
//! compared bit for bit with the fmpy master of experiment/cosim.py.
//!
//! ```no_run
//! use aero_fmu_run::closed_loop::{ClosedLoop, Options};
//! let options = Options { stop_time: 2.0, params: vec![("phi2_printed".into(), "true".into())], ..Options::default() };
//! let closed_loop = ClosedLoop::load(&options)?; // unzips and dlopens once
//! let run = closed_loop.run(1.0)?;                // any number of runs, any l
//! println!("z_track = {:?}", run.table.last("z_track"));
//! # Ok::<(), aero_fmu_run::Error>(())
//! ```

pub mod batch;
pub mod closed_loop;
pub mod fmu;

pub use closed_loop::{ClosedLoop, Options, Run, Table, run};

/// Every failure of the runner, as the message a user needs: the importer's error type, so that
/// its failures (unpacking, loading, a missing function) pass through unchanged.
pub use fmu_import::Error;

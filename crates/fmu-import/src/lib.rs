//! The workspace's one FMI importer, shared by the native runner (`runner/`), the bench
//! (`bench/`) and the Rust integration tests (`tests/*.rs` through `tests/common`). It sees the
//! FMUs as a third-party tool does: a shared library opened by path ([`Library`]: dlopen/dlsym,
//! LoadLibraryA/GetProcAddress on Windows) and the standard's C functions called through their
//! addresses.
//!
//! - [`fmi2`] and [`fmi3`]: the C ABI (types, status codes, callback structs, one function-pointer
//!   type per function) transcribed from the standard's headers, and [`fmi2::Functions`] /
//!   [`fmi3::Functions`], every function of the standard looked up by name once. Nothing is taken
//!   from `fmu-core`: were the exporter's layout of a struct or a signature wrong, the two sides
//!   would disagree and a call would fail, instead of both sharing the mistake.
//! - [`functions!`]: declares a table of a chosen subset, for importers of libraries that export
//!   only some functions (the runner's stand-in DAQ FMU) or that are filled by hand (the bench's
//!   plain C baselines, linked in rather than looked up).
//! - `archive` (feature `archive`): unpack an .fmu for this platform and read its FMI 2.0
//!   modelDescription.xml.
//!
//! The tables are plain `Copy` structs of `unsafe extern "C" fn` pointers: a call is one
//! indirect call, with no lookup, boxing or formatting, so the bench measures through them. The
//! raw tables stay public because the tests make illegal calls on purpose (NULL pointers, calls
//! out of sequence); the safe-ish wrappers are the users' own (the runner's `Instance`, the
//! tests' helpers), since each applies its own policy to a failed call.
//!
//! Deliberately NOT built on this crate, so that a mistake here cannot hide a mistake in the
//! exporter: `tests/fmi-rs` (the third-party `fmi` crate's own bindings and loader),
//! `tests/platforms/loader.c` (a C importer, run under wine and qemu) and the
//! Python checks of `experiment/` (fmpy). They are independent checks of the same C ABI.

pub mod fmi2;
pub mod fmi3;
mod library;

#[cfg(feature = "archive")]
pub mod archive;
#[cfg(feature = "archive")]
pub mod summary;

pub use library::{Error, Library};

/// `names[status]`, the enumerators of a status enum in order, or the number of a value outside it.
fn status_name(names: &[&'static str], status: std::ffi::c_int) -> std::borrow::Cow<'static, str> {
    match usize::try_from(status).ok().and_then(|i| names.get(i)) {
        Some(name) => (*name).into(),
        None => format!("the undefined status {status}").into(),
    }
}

/// A table of C functions looked up by name: a `Copy` struct with one public field per
/// function and `load(&Library)`, which fails naming the first symbol the library lacks.
///
/// ```
/// fmu_import::functions! {
///     /// What a stepping loop calls.
///     pub struct Stepping {
///         set_real: fmu_import::fmi2::SetReal = "fmi2SetReal",
///         do_step: fmu_import::fmi2::DoStep = "fmi2DoStep",
///     }
/// }
/// ```
///
/// Every field type must be the C type of its symbol (`load` transmutes the addresses).
#[macro_export]
macro_rules! functions {
    ($(#[$meta:meta])* $vis:vis struct $name:ident { $($(#[$field_meta:meta])* $field:ident: $ty:ty = $symbol:literal),* $(,)? }) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug)]
        $vis struct $name {
            $($(#[$field_meta])* pub $field: $ty,)*
        }

        impl $name {
            /// The symbols of the fields, in their order.
            pub const SYMBOLS: &'static [&'static str] = &[$($symbol),*];

            /// Every function of the table looked up by name in `library`. The addresses stay
            /// valid while `library` is open.
            pub fn load(library: &$crate::Library) -> ::std::result::Result<$name, $crate::Error> {
                // SAFETY: each field's type is the C type the standard gives its symbol.
                unsafe { Ok($name { $($field: library.function::<$ty>($symbol)?,)* }) }
            }
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The sizes the standard's structs have with the C compiler's layout on 64-bit targets.
    #[cfg(target_pointer_width = "64")]
    #[test]
    fn struct_layouts_are_cs() {
        assert_eq!(size_of::<fmi2::CallbackFunctions>(), 5 * 8);
        assert_eq!(size_of::<fmi2::EventInfo>(), 5 * 4 + 4 + 8);
        assert_eq!(std::mem::offset_of!(fmi2::EventInfo, next_event_time), 24);
    }

    #[test]
    fn the_tables_name_every_function_once() {
        assert_eq!((fmi2::FUNCTIONS.len(), fmi3::FUNCTIONS.len()), (44, 75));
        for list in [fmi2::FUNCTIONS, fmi3::FUNCTIONS] {
            let mut sorted = list.to_vec();
            sorted.sort_unstable();
            sorted.dedup();
            assert_eq!(sorted.len(), list.len());
        }
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn a_missing_symbol_is_an_error_naming_it() {
        let libc = Library::open("libc.so.6").unwrap();
        assert!(libc.symbol("malloc").is_some());
        let e = fmi2::Functions::load(&libc).unwrap_err();
        assert!(e.0.ends_with("does not export fmi2GetTypesPlatform"), "{e}");
        let e = Library::open("/nonexistent/lib.so").unwrap_err();
        assert!(e.0.starts_with("dlopen /nonexistent/lib.so: "), "{e}");
    }
}
